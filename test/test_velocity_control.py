"""PFLC and PFAC (eqs 27-28) with the mixing and saturation."""
import math

import pytest

from hfuzzy_nav.core.presets import load_preset


def loop(name='paper', which='linear'):
    vc = load_preset(name).make_velocity_controller(24.0)
    return vc, (vc.linear if which == 'linear' else vc.angular)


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
    lin.reset()
    for _ in range(1000):
        vc.step(5.0, 0.0, 0.0, 0.0)  # unreachable: saturated for 10 s
    assert lin.integral_V < 24.0 + 1e-9
    assert math.isfinite(lin.integral_V)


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
    assert abs(vc.linear.integral_V) <= 24.0


def test_a_measured_interval_rescales_the_error_change_and_the_integral():
    from hfuzzy_nav.core.velocity_control import VelocityLoop

    class Echo:   # the fuzzy system's input, so the rescaling is visible
        def evaluate(self, theta, r):
            return (r * math.sin(theta),)

    def loop():
        return VelocityLoop(Echo(), 0.0, 1.0, 1.0, 1.0, integral_gain=1.0, sample_time_s=0.01)

    nominal, slow = loop(), loop()
    nominal.step(1.0, 0.0)
    slow.step(1.0, 0.0, 0.02)
    a = nominal.step(1.0, 0.5)            # De = -0.5 per 10 ms
    b = slow.step(1.0, 0.5, 0.02)         # the same change over 20 ms: half the rate
    assert a == pytest.approx(-0.5 + 0.01 * 1.0 + 0.01 * 0.5)
    assert b == pytest.approx(-0.25 + 0.02 * 1.0 + 0.02 * 0.5)
    assert loop().step(1.0, 0.0, None) == loop().step(1.0, 0.0, 0.01)
