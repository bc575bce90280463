"""The two protocols the hierarchy's layers implement, so that the paper's
controllers and the baselines are interchangeable wherever one is used
(the in-process loop, the nodes, the benchmarks)."""
from typing import Protocol, runtime_checkable


@runtime_checkable
class SteeringLaw(Protocol):
    """Upper layer: where the robot is and where the reference is, to (v_d, w_d).
    Implemented by FuzzySteering, KanayamaSteering and PurePursuitSteering."""

    def set_reference(self, sampled):
        """Take the whole path (a SampledReference) before the first command.
        Laws that look only at the reference point ignore it."""

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps, ref_w_radps):
        """(v_d in m/s, w_d in rad/s) for the robot's pose and the reference's pose and speeds."""


@runtime_checkable
class WheelVoltageController(Protocol):
    """Lower layer: desired and measured body velocities to saturated wheel
    voltages. Implemented by VelocityController (PFLC + PFAC) and
    PIWheelController. `saturated` tells whether the last step clipped;
    `supply_V` is where it clips (a node may set it to the measured bus)."""

    saturated: bool
    supply_V: float

    def step(self, v_d, w_d, v, w, dt_s=None):
        """(left_V, right_V) for one sample; dt_s the measured interval since
        the last one (None: the nominal sample time)."""

    def reset(self):
        """Forget error history and integrals (after a stop)."""

    def memory(self):
        """What a retune carries over (error history, integrals), as a value."""

    def restore(self, memory):
        """Take over the memory() of a controller of the same class."""
