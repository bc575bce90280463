"""Speed and acceleration limits on every command."""
import math

import pytest

from hfuzzy_nav.core.command_limits import CommandLimiter


def limiter():
    return CommandLimiter(max_speed_mps=0.5, max_rate_radps=1.0, max_accel_mps2=1.0,
                          max_angular_accel_radps2=2.0)


def test_speeds_are_clamped():
    lim = limiter()
    lim.reset(0.5, 1.0)
    assert lim.limit(3.0, 5.0, 0.01) == (0.5, 1.0)
    assert lim.limited


def test_steps_are_rate_limited_both_ways():
    lim = limiter()
    v, w = lim.limit(0.5, -1.0, 0.1)
    assert (v, w) == pytest.approx((0.1, -0.2))
    for _ in range(10):
        v, w = lim.limit(0.5, -1.0, 0.1)
    assert (v, w) == pytest.approx((0.5, -1.0))
    assert lim.limit(0.0, 0.0, 0.1) == pytest.approx((0.4, -0.8))


def test_reset_ramps_from_the_measured_velocity():
    lim = limiter()
    lim.reset(0.3, 0.0)
    assert lim.limit(0.3, 0.0, 0.01) == pytest.approx((0.3, 0.0))
    assert not lim.limited


def test_within_limits_nothing_changes():
    lim = limiter()
    assert lim.limit(0.005, 0.01, 0.01) == (0.005, 0.01)
    assert not lim.limited


@pytest.mark.parametrize('dt', [-1.0, math.nan, 1e9])
def test_bad_intervals_are_bounded(dt):
    v, _ = limiter().limit(0.5, 0.0, dt)
    assert 0.0 <= v <= 0.5


def test_non_finite_commands_raise():
    with pytest.raises(ValueError):
        limiter().limit(math.nan, 0.0, 0.01)
