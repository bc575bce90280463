"""The simulated plant against eqs 13-18 written afresh here.

Nothing is taken from sim_plant for the reference: the parameters are read
from config/robot.yaml with yaml.safe_load, the equations below are derived
in this file (rigid body of Fierro-Lewis form with the m_c d terms, Mbar with
the wheels' inertias, the two DC motors through the gear, friction at each
wheel axle, gravity on a slope, a payload at the centre of mass), and scipy's
LSODA integrates them at rtol 1e-10. The plant is driven through its public
API (load_robot, DiffDrivePlant.step) by the same voltage profiles: equal,
unequal, held steps (reversals, clipping at the supply, shorted motors),
smooth sinusoids (a first-order hold, as DiffDrivePlant.step documents), on
a slope, with a payload, with more friction, with the printed Bbar.

The equations (SI units; l, r for the wheels, j either of them; eqs 13-16
of the body, 17-18 of the motors, 5-11 of the kinematics):

    m_c' = m_c + payload   (a point mass at the centre of mass)
    m    = m_c' + 2 m_w
    I    = m_c' d^2 + 2 m_w b^2 + I_c + 2 I_m
    Mbar = diag(m + 2 I_w / r^2,  I + 2 b^2 I_w / r^2)
    phi_l' = (v - b w) / r,  phi_r' = (v + b w) / r
    L_j i_j' = u_j - R_j i_j - K_e,j r_g phi_j'
    tau_j = r_g K_e,j i_j - c_v phi_j' - c_c tanh(phi_j' / eps)   (K_t = K_e; axle friction)
    [F, T] = Bbar tau,  Bbar = (1/r) [[1, 1], [-b, b]]   (twice that: eq 15 as printed)
    (m + 2 I_w/r^2) v' = F + m_c' d w^2 + m g sin(a) cos(psi - theta)
    (I + 2 b^2 I_w/r^2) w' = T - m_c' d w v + m_c' d g sin(a) sin(psi - theta)
    x' = v cos(theta), y' = v sin(theta), theta' = w

with u_j clipped to +-supply, a the slope and psi the world-frame direction
gravity pulls towards: every mass feels m g sin(a) along psi; the wheels'
pulls, at +-b across the axle, have no net moment about its midpoint, the
carried mass's lateral pull has the arm d.

Measured, the largest difference over all the profiles below, compared at
every plant step (2.5 ms): position 2.5e-5 m, heading 1.1e-5 rad, v 4.9e-5
m/s, w 6.2e-4 rad/s, currents 3.7e-3 A, wheel angles 4.7e-5 rad, the worst
just after a voltage step (reversal, shorting). TOLERANCES are 3-4 times
that. At a 0.5 ms plant step all of them shrink 20-50 times (position
4.7e-7 m, w 2.7e-5 rad/s): what remains is the step's discretisation, not a
difference of model. The oracle's own error (LSODA at rtol 1e-10, against
Radau at rtol 1e-12) is below 2e-8 in every column. Measured too: a plant
built from a config with I_c 1 % larger, or K_e 0.5 % larger, already fails
this check on every profile (test_oracles_catch_mutations.py changes them
more).
"""
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from sim_plant.dynamics import DiffDrivePlant
from hfuzzy_nav.core.robot import load_robot

CONFIG_DIR = Path(__file__).resolve().parent.parent / 'config'
ROBOT_YAML = CONFIG_DIR / 'robot.yaml'
STANDARD_GRAVITY = 9.80665   # m/s^2 (CGPM 1901)

# Columns compared: pose, velocities, currents, wheel angles.
COLUMNS = ('x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps', 'left_A', 'right_A',
           'left_wheel_rad', 'right_wheel_rad')
TOLERANCES = {
    'position_m': 1e-4,
    'theta_rad': 5e-5,
    'v_mps': 2e-4,
    'w_radps': 2e-3,
    'current_A': 1.5e-2,
    'wheel_rad': 2e-4,
}


def read_robot(path=ROBOT_YAML, overrides=None):
    data = yaml.safe_load(Path(path).read_text())
    for key, value in (overrides or {}).items():
        data[key] = value
    return data


class Equations:
    """Eqs 13-18 for the parameters of a robot.yaml mapping."""

    def __init__(self, p):
        f = {k: float(v) for k, v in p.items() if isinstance(v, (int, float))}
        for key in ('left_slip_ratio', 'right_slip_ratio', 'disturbance_force_N',
                    'disturbance_torque_Nm'):
            if f[key] != 0.0:
                raise NotImplementedError(f'{key} is not modelled by this oracle')
        self.r, self.b, d = f['wheel_radius_m'], f['half_track_m'], f['com_offset_m']
        carried = f['body_mass_kg'] + f['payload_kg']
        m = carried + 2.0 * f['wheel_mass_kg']
        inertia = (carried * d ** 2 + 2.0 * f['wheel_mass_kg'] * self.b ** 2
                   + f['body_inertia_kgm2'] + 2.0 * f['wheel_diameter_inertia_kgm2'])
        iw = f['wheel_axle_inertia_kgm2']
        self.m11 = m + 2.0 * iw / self.r ** 2
        self.m22 = inertia + 2.0 * self.b ** 2 * iw / self.r ** 2
        self.mcd = carried * d
        self.beta = {'physical': 1.0, 'paper_printed': 2.0}[p['bbar_convention']] / self.r
        self.rg = f['gear_ratio']
        self.motors = []
        for side in ('left_motor', 'right_motor'):
            mot = {k: float(v) for k, v in p[side].items()}
            self.motors.append((mot['armature_resistance_ohm'], mot['armature_inductance_H'],
                                mot['back_emf_constant_Vs_per_rad']))
        self.cv = f['viscous_friction_Nms_per_rad']
        self.cc = f['coulomb_friction_Nm']
        self.eps = f['coulomb_smoothing_radps']
        self.supply = f['supply_voltage_V']
        slope = f['slope_rad']
        self.downhill = f['slope_downhill_direction_rad']
        self.gravity_force = m * STANDARD_GRAVITY * math.sin(slope)
        self.gravity_torque = self.mcd * STANDARD_GRAVITY * math.sin(slope)

    def derivatives(self, t, s, volts):
        """s = [x, y, theta, v, w, i_l, i_r, phi_l, phi_r]."""
        _, _, th, v, w, il, ir, _, _ = s
        r, b, rg = self.r, self.b, self.rg
        ul, ur = (min(max(u, -self.supply), self.supply) for u in volts)
        (rl, ll, kl), (rr, lr, kr) = self.motors
        wl, wr = (v - b * w) / r, (v + b * w) / r
        tau_l = rg * kl * il - self.cv * wl - self.cc * math.tanh(wl / self.eps)
        tau_r = rg * kr * ir - self.cv * wr - self.cc * math.tanh(wr / self.eps)
        force = self.beta * (tau_l + tau_r)
        torque = self.beta * b * (tau_r - tau_l)
        rel = self.downhill - th
        dv = (force + self.mcd * w * w + self.gravity_force * math.cos(rel)) / self.m11
        dw = (torque - self.mcd * w * v + self.gravity_torque * math.sin(rel)) / self.m22
        dil = (ul - rl * il - kl * rg * wl) / ll
        dir_ = (ur - rr * ir - kr * rg * wr) / lr
        return [v * math.cos(th), v * math.sin(th), w, dv, dw, dil, dir_, wl, wr]


@dataclass(frozen=True)
class Profile:
    """Voltages for `duration_s`: `steps` [(t_s, left_V, right_V)] each held until
    the next (times on the plant's step grid), or `smooth` t -> (left_V, right_V)."""
    name: str
    duration_s: float
    steps: tuple = ()
    smooth: object = None
    overrides: dict = field(default_factory=dict)


def _sines(t):
    # Both signs: the wheels reverse, Coulomb friction switches.
    return (5.0 + 7.0 * math.sin(1.7 * t) + 3.0 * math.sin(5.3 * t),
            4.0 + 8.0 * math.sin(1.1 * t + 0.5) - 3.0 * math.sin(4.3 * t))


STEPS = ((0.0, 8.0, 8.0), (0.8, 16.0, 4.0), (1.6, -6.0, 10.0), (2.4, 30.0, 30.0),
         (3.2, 0.0, 0.0), (4.0, -12.0, -14.0))

PROFILES = [
    Profile('equal', 3.0, steps=((0.0, 12.0, 12.0),)),
    Profile('unequal', 3.0, steps=((0.0, 6.0, 15.0),)),
    Profile('steps', 4.8, steps=STEPS),
    Profile('sines', 4.0, smooth=_sines),
    Profile('slope-payload-sines', 4.0, smooth=_sines,
            overrides={'payload_kg': 60.0, 'slope_rad': 0.08, 'slope_downhill_direction_rad': 1.0}),
    Profile('slope-rolling', 3.0, steps=((0.0, 0.0, 0.0), (1.5, 3.0, -3.0)),
            overrides={'slope_rad': 0.12, 'slope_downhill_direction_rad': 2.5}),
    Profile('payload-friction-steps', 4.8, steps=STEPS,
            overrides={'payload_kg': 40.0, 'viscous_friction_Nms_per_rad': 0.2,
                       'coulomb_friction_Nm': 2.5, 'slope_rad': -0.05}),
    Profile('printed-bbar', 3.0, steps=((0.0, 10.0, 13.0), (1.5, -4.0, 6.0)),
            overrides={'bbar_convention': 'paper_printed'}),
]
PROFILE = {p.name: p for p in PROFILES}


def _step_grid(profile, h):
    n = int(round(profile.duration_s / h))
    breaks = [int(round(t / h)) for t, _, _ in profile.steps]
    for (t, _, _), k in zip(profile.steps, breaks):
        assert abs(k * h - t) < 1e-9, f'step at {t} s is off the {h} s grid'
    return n, breaks


def run_plant(robot, profile):
    """The plant's state at every step: an (n + 1, len(COLUMNS)) array."""
    plant = DiffDrivePlant(robot)
    h = robot.plant_step_s
    n, breaks = _step_grid(profile, h)
    st = plant.state
    out = np.empty((n + 1, len(COLUMNS)))
    out[0] = [getattr(st, c) for c in COLUMNS]
    seg = 0
    for k in range(n):
        if profile.smooth is None:
            while seg + 1 < len(breaks) and breaks[seg + 1] <= k:
                seg += 1
            _, ul, ur = profile.steps[seg]
            plant.step(ul, ur)
        else:
            (ul, ur), (ul1, ur1) = profile.smooth(k * h), profile.smooth((k + 1) * h)
            plant.step(ul, ur, ul1, ur1)
        out[k + 1] = [getattr(st, c) for c in COLUMNS]
    return out


_SOLUTIONS = {}


def solve_equations(profile, h):
    """The equations' solution at t = k h, k = 0..n: an (n + 1, 9) array, the
    columns of COLUMNS. Held steps are integrated one segment at a time (no
    integrator step straddles a voltage jump). Cached: it reads the original
    config/robot.yaml only."""
    key = (profile.name, h)
    if key in _SOLUTIONS:
        return _SOLUTIONS[key]
    eq = Equations(read_robot(ROBOT_YAML, profile.overrides))
    n, breaks = _step_grid(profile, h)
    times = np.arange(n + 1) * h
    if profile.smooth is None:
        segments = [(k0, k1, profile.steps[i][1:]) for i, (k0, k1)
                    in enumerate(zip(breaks, breaks[1:] + [n]))]
    else:
        segments = [(0, n, None)]
    out = np.empty((n + 1, len(COLUMNS)))
    state = np.zeros(len(COLUMNS))
    for k0, k1, held in segments:
        if held is None:
            fun = lambda t, s: eq.derivatives(t, s, profile.smooth(t))  # noqa: E731
        else:
            fun = lambda t, s, u=held: eq.derivatives(t, s, u)  # noqa: E731
        sol = solve_ivp(fun, (times[k0], times[k1]), state, method='LSODA', rtol=1e-10,
                        atol=1e-11, t_eval=times[k0:k1 + 1])
        assert sol.success, sol.message
        out[k0:k1 + 1] = sol.y.T
        state = sol.y[:, -1]
    _SOLUTIONS[key] = out
    return out


def plant_differences(profile, robot_path=ROBOT_YAML):
    """Max differences between the plant, loaded through the project's loader
    from `robot_path` with the profile's overrides, and the equations, always
    from the original config/robot.yaml with the same overrides."""
    robot = load_robot(robot_path, dict(profile.overrides))
    got = run_plant(robot, profile)
    want = solve_equations(profile, robot.plant_step_s)
    d = np.abs(got - want)
    col = {c: d[:, i] for i, c in enumerate(COLUMNS)}
    return {
        'position_m': float(np.max(np.hypot(col['x_m'], col['y_m']))),
        'theta_rad': float(np.max(col['theta_rad'])),
        'v_mps': float(np.max(col['v_mps'])),
        'w_radps': float(np.max(col['w_radps'])),
        'current_A': float(np.max(np.maximum(col['left_A'], col['right_A']))),
        'wheel_rad': float(np.max(np.maximum(col['left_wheel_rad'], col['right_wheel_rad']))),
    }


def assert_plant_matches(profile, robot_path=ROBOT_YAML):
    """The check of this file (and of the mutation test): every difference
    within TOLERANCES. Returns the differences."""
    diffs = plant_differences(profile, robot_path)
    bad = {k: v for k, v in diffs.items() if not v <= TOLERANCES[k]}
    if bad:
        raise AssertionError(f'{profile.name}: plant and equations differ beyond '
                             f'{ {k: TOLERANCES[k] for k in bad} }: {bad}')
    return diffs


@pytest.mark.parametrize('profile', PROFILES, ids=[p.name for p in PROFILES])
def test_plant_follows_the_equations(profile):
    assert_plant_matches(profile)
    want = solve_equations(profile, load_robot().plant_step_s)
    assert np.max(np.hypot(want[:, 0], want[:, 1])) > 0.3     # it did move
    assert np.max(np.abs(want[:, 2])) > 0.05                   # and turn


def test_equal_voltages_curve_towards_the_weaker_motor():
    """The motors differ (Table 4): at equal voltages the left, weaker one
    lags and the robot curves left; the equations and the plant agree on it."""
    want = solve_equations(PROFILE['equal'], load_robot().plant_step_s)
    assert want[-1, 4] > 0.01 and want[-1, 2] > 0.0


def test_the_remaining_difference_is_the_plant_step():
    """Five times smaller plant steps: the differences shrink at least tenfold,
    so they are the step's discretisation error, not a different model."""
    profile = PROFILE['payload-friction-steps']
    fine = Profile(profile.name, profile.duration_s, profile.steps,
                   overrides={**profile.overrides, 'plant_step_s': load_robot().plant_step_s / 5})
    coarse, small = plant_differences(profile), plant_differences(fine)
    for key in TOLERANCES:
        assert small[key] < coarse[key] / 10, (key, coarse[key], small[key])
