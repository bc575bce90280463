"""The time law for untimed paths: speed limits, curvature regulation,
acceleration both ways, the start at the nearest point."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.path_timing import (SpeedLimits, curvature_speed_limit, is_untimed,
                                         speed_profile, timed_reference)

LIMITS = SpeedLimits(max_speed_mps=0.5, max_accel_mps2=0.5, max_lateral_accel_mps2=0.2)


def straight(length_m=4.0, n=81):
    return np.linspace(0.0, length_m, n), np.zeros(n)


def circle(radius_m, angle_rad, n=400):
    a = np.linspace(0.0, angle_rad, n)
    return radius_m * np.sin(a), radius_m * (1.0 - np.cos(a))


def test_untimed_means_every_stamp_equal():
    assert is_untimed([0.0, 0.0, 0.0])
    assert is_untimed([12.5, 12.5])
    assert not is_untimed([0.0, 0.1])
    assert not is_untimed([])


def test_a_straight_path_ramps_cruises_and_stops_within_the_limits():
    ref = timed_reference(*straight(), LIMITS)
    assert ref.v[0] == 0.0 and ref.v[-1] == 0.0
    assert ref.v.max() == pytest.approx(0.5)
    accel = np.diff(ref.v) / np.diff(ref.t)
    assert np.all(np.abs(accel) <= 0.5 * 1.02)
    # ramps of 1 s and 0.25 m each, cruise (4 - 0.5) m / 0.5 m/s, to the grid's resolution
    assert ref.end_time_s == pytest.approx(1.0 + 7.0 + 1.0, abs=0.05)
    assert np.allclose(ref.theta, 0.0) and np.allclose(ref.w, 0.0)


def test_curves_are_taken_at_the_lateral_acceleration_limit():
    x, y = circle(0.4, math.pi)
    ref = timed_reference(x, y, LIMITS)
    v_curve = math.sqrt(0.2 / (1 / 0.4))
    middle = slice(len(ref.v) // 3, 2 * len(ref.v) // 3)
    assert ref.v[middle] == pytest.approx(v_curve, rel=0.03)
    assert ref.w[middle] == pytest.approx(v_curve / 0.4, rel=0.05)
    assert np.all(ref.v * np.abs(ref.w) <= 0.2 * 1.05)


def test_braking_starts_early_enough_for_a_sharp_corner():
    s = np.linspace(0.0, 3.0, 301)
    ceiling = np.full_like(s, 1.0)
    ceiling[200] = 0.1                  # a corner at 2 m
    v = speed_profile(s, ceiling, 0.0, 0.5)
    assert v[200] == pytest.approx(0.1)
    assert np.all(np.abs(np.diff(v ** 2)) <= 2 * 0.5 * 0.01 + 1e-9)   # v dv = a ds at most
    assert v[150] < 1.0                # braking already half a metre before


def test_the_start_is_the_point_nearest_the_robot_at_its_speed():
    x, y = straight()
    ref = timed_reference(x, y, LIMITS, robot_xy=(1.52, 0.3), robot_speed_mps=0.3)
    assert ref.x[0] == pytest.approx(1.52, abs=0.02)
    assert ref.v[0] == pytest.approx(0.3)
    # a robot faster than the limit starts at the limit
    assert timed_reference(x, y, LIMITS, (0.0, 0.0), 2.0).v[0] == pytest.approx(0.5)


def test_a_robot_at_the_end_gets_a_reference_that_stops():
    x, y = straight()
    ref = timed_reference(x, y, LIMITS, robot_xy=(10.0, 0.0), robot_speed_mps=0.0)
    assert len(ref.t) == 2 and ref.v[-1] == 0.0


def test_grid_paths_with_repeated_and_jagged_points_stay_bounded():
    # a planner's 8-connected staircase, with a repeated point
    x = np.repeat(np.arange(0, 40) * 0.05, 2)[1:]
    y = np.repeat(np.arange(0, 40) * 0.05, 2)[:-1]
    x, y = np.insert(x, 5, x[5]), np.insert(y, 5, y[5])
    ref = timed_reference(x, y, LIMITS)
    assert np.all(np.isfinite(ref.t)) and np.all(np.diff(ref.t) > 0)
    assert ref.v.max() > 0.3     # the window sees a diagonal, not 90-degree steps


def test_a_path_with_no_length_is_refused():
    with pytest.raises(ValueError, match='long'):
        timed_reference([1.0, 1.0, 1.0], [2.0, 2.0, 2.0], LIMITS)


@pytest.mark.parametrize('bad', [0.0, -1.0, math.nan, math.inf])
def test_limits_must_be_positive_and_finite(bad):
    with pytest.raises(ValueError, match='max_speed_mps'):
        SpeedLimits(bad, 1.0, 1.0)


def test_curvature_limit_is_the_speed_limit_on_straights():
    assert curvature_speed_limit([0.0, 2.0], LIMITS) == pytest.approx([0.5, math.sqrt(0.1)])


def test_a_step_from_rest_to_rest_takes_the_accelerate_brake_time():
    ref = timed_reference([0.0, 0.01], [0.0, 0.0], LIMITS)        # 1 cm, one resampled step
    assert ref.end_time_s == pytest.approx(2.0 * math.sqrt(0.01 / 0.5))
    x, y = straight()
    at_end = timed_reference(x, y, LIMITS, robot_xy=(3.99, 0.0), robot_speed_mps=0.0)
    assert at_end.end_time_s < 1.0                              # not 1e7 s: the goal is here


def test_curves_respect_the_turn_rate_limit_too():
    x, y = circle(0.1, math.pi)                                  # a 0.1 m U-turn
    limits = SpeedLimits(0.5, 0.5, 1.0, max_rate_radps=2.0)
    ref = timed_reference(x, y, limits)
    assert np.abs(ref.w).max() <= 2.0 + 1e-9
    assert np.abs(ref.w).max() > 1.8


def test_long_paths_are_sampled_coarser_and_bounded():
    from hfuzzy_nav.core.path_timing import MAX_SAMPLES
    x = np.linspace(0.0, 5000.0, 3)
    assert len(timed_reference(x, 0 * x, LIMITS).t) == MAX_SAMPLES + 1
    with pytest.raises(ValueError, match='at most'):
        timed_reference([0.0, 20000.0], [0.0, 0.0], LIMITS)
