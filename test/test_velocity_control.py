"""PFLC and PFAC (eqs 27-28) with the mixing and saturation."""
import math

import pytest

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.velocity_control import velocity_loop_step


class Loop:
    """One loop of a preset's controller, stepped alone through eqs 27-28."""

    def __init__(self, vc, which):
        self.gains = (vc.linear if which == 'linear' else vc.angular).gains
        self.k = self.gains[2]
        system = vc.linear.system
        self.rows, self.columns, self.centres, _, self.product = system.arguments
        self.mu_r = [0.0] * len(system.rows.abc)
        self.mu_c = [0.0] * len(system.columns.abc)
        self.out = [0.0]
        self.reset()

    def reset(self):
        self.prev, self.has_prev, self.integral_V = 0.0, False, 0.0

    def step(self, desired, measured, dt_s=0.01):
        u, self.prev, self.integral_V = velocity_loop_step(
            desired, measured, self.prev, self.has_prev, self.integral_V, dt_s, 0.01,
            self.gains, 24.0, self.rows, self.columns, self.centres, self.product,
            self.mu_r, self.mu_c, self.out)
        self.has_prev = True
        return u


def loop(name='paper', which='linear'):
    vc = load_preset(name).make_velocity_controller(24.0)
    return vc, Loop(vc, which)


def test_zero_error_gives_the_feed_forward_alone():
    _, lin = loop()
    assert lin.step(0.5, 0.5) == pytest.approx(lin.k * 0.5)


def test_positive_error_raises_and_negative_error_lowers_the_drive():
    _, lin = loop()
    up = lin.step(0.5, 0.3)
    lin.reset()
    down = lin.step(0.5, 0.7)
    assert up > lin.k * 0.5 > down


def test_theta_is_four_quadrant():
    # A negative error with no change (theta = pi: Table 1 row PB/NB) must give a
    # negative correction; arctan(De/e) would have said theta = 0 and pushed up.
    _, lin = loop()
    lin.step(0.0, 0.3)
    drive = lin.step(0.0, 0.3)
    assert drive < 0.0


def test_mixing_turns_by_the_angular_signal():
    vc, _ = loop()
    left, right = vc.step(0.0, 1.0, 0.0, 0.0)
    assert right > 0.0 > left and right == pytest.approx(-left)


def test_voltages_stay_within_the_supply():
    vc, _ = loop()
    for cmd in (10.0, -10.0):
        left, right = vc.step(cmd, cmd, 0.0, 0.0)
        assert abs(left) <= 24.0 and abs(right) <= 24.0
    assert vc.saturated


def test_integral_action_removes_a_steady_error_and_does_not_wind_up():
    vc, lin = loop('enhanced')
    first = lin.step(0.5, 0.45)
    for _ in range(100):
        later = lin.step(0.5, 0.45)
    assert later > first  # the integral grew with the persisting error
    for _ in range(1000):
        vc.step(5.0, 0.0, 0.0, 0.0)  # unreachable: saturated for 10 s
    assert vc.state[2] < 24.0 + 1e-9
    assert math.isfinite(vc.state[2])


def test_an_absurd_command_resets_the_loops_instead_of_poisoning_them():
    vc = load_preset('enhanced').make_velocity_controller(24.0)
    for _ in range(20):
        vc.step(0.5, 0.2, 0.4, 0.1)
    assert vc.step(1e308, 0.0, 0.4, 0.1) == (0.0, 0.0) and vc.resets == 1
    for _ in range(5):
        left, right = vc.step(0.5, 0.2, 0.4, 0.1)
    assert math.isfinite(left) and math.isfinite(right) and abs(left) <= 24.0


def test_the_integral_is_a_bounded_state():
    vc = load_preset('enhanced').make_velocity_controller(24.0)
    for _ in range(100000):   # 1000 s of a stalled wheel
        vc.step(1.0, 0.0, 0.0, 0.0)
    assert abs(vc.state[2]) <= 24.0


def test_a_measured_interval_rescales_the_error_change_and_the_integral():
    # e falls by 0.5 over 20 ms: the fuzzy term must see a change of 0.25 per
    # 10 ms sample, as a loop that fell by 0.25 in 10 ms does; the integral
    # grows by e * dt, so the two differ by exactly 0.5 V/s * 10 ms * K_i.
    _, slow = loop('enhanced')
    _, nominal = loop('enhanced')
    slow.step(1.0, 0.0, 0.02)
    nominal.step(1.0, 0.25, 0.01)
    slow.integral_V = nominal.integral_V = 0.0
    a = slow.step(1.0, 0.5, 0.02)
    b = nominal.step(1.0, 0.5, 0.01)
    assert slow.gains[4] > 0.0
    assert a - b == pytest.approx(slow.gains[4] * 0.5 * 0.01, abs=1e-12)
    _, c = loop('enhanced')
    _, d = loop('enhanced')
    assert c.step(1.0, 0.0, 0.01) == d.step(1.0, 0.0)
