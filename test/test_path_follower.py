"""The path follower without ROS: untimed paths timed from the robot, timed
ones followed as stamped, the command the steering law's for the reference
at the tick's time, and every end a path can have (goal reached, patience
exceeded, done, no progress), with its reason."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.command_limits import CommandLimiter
from hfuzzy_nav.core.path_follower import (DONE, FAILED, FAILED_TO_MAKE_PROGRESS, PARAMETERS,
                                           PATIENCE_EXCEEDED, RUNNING, SUCCEEDED, PathFollower)
from hfuzzy_nav.core.path_timing import SpeedLimits, timed_reference
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.reference import PathReference, SampledReference, SegmentPath, TrapezoidSpeed, line
from untimed_paths import cross_track_m, s_curve_points

# fuzzy_steering's defaults, but for the time law's limits (test_fuzzy_steering_paths' own)
PARAMS = {'goal_tolerance_m': 0.1, 'done_after_s': 2.0, 'progress_timeout_s': 10.0,
          'min_progress_m': 0.05, 'cruise_speed_mps': 0.5, 'max_speed_mps': 0.5,
          'max_rate_radps': 1.0, 'max_accel_mps2': 1.0, 'max_lateral_accel_mps2': 0.5}
LIMITS = SpeedLimits(0.5, 1.0, 0.5, 1.0)


class RecordingSteering:
    """A steering law that records what it is given and answers `output`."""

    def __init__(self, output=(0.3, 0.1)):
        self.output, self.references, self.calls = output, [], []

    def set_reference(self, sampled):
        self.references.append(sampled)

    def command(self, *args):
        self.calls.append(args)
        return self.output


def straight_points(length_m=2.95, step_m=0.05):
    n = int(round(length_m / step_m)) + 1
    return [step_m * k for k in range(n)], [0.0] * n


def timed_line(length_m=2.0):
    """A timed straight reference along +x at 0.5 m/s (t from 0)."""
    ref = PathReference(SegmentPath([line(length_m)]), TrapezoidSpeed(length_m, 0.5, 0.5))
    return SampledReference.from_reference(ref, 0.05)


def follower(steering=None, **params):
    return PathFollower(dict(PARAMS, **params), steering or RecordingSteering())


def test_the_follower_needs_its_parameters_and_ignores_others():
    with pytest.raises(ValueError, match='goal_tolerance_m'):
        PathFollower({k: v for k, v in PARAMS.items() if k != 'goal_tolerance_m'},
                     RecordingSteering())
    f = PathFollower(dict(PARAMS, frame_id='odom'), RecordingSteering())
    assert set(f.parameters) == set(PARAMETERS)


def test_untimed_path_is_retimed_from_the_robot_position():
    steering = RecordingSteering()
    f = follower(steering)
    xs, ys = straight_points()
    f.set_untimed_path(xs, ys, (1.0, 0.05, 0.0), 0.3, 100.0)
    assert f.following and f.untimed and f.start_s == 100.0
    assert f.reference.x[0] == pytest.approx(1.0, abs=0.02)     # from the nearest point on
    assert f.reference.v[0] == pytest.approx(0.3)                # at the robot's speed
    expected = timed_reference(xs, ys, LIMITS, (1.0, 0.05), 0.3)
    assert np.array_equal(f.reference.t, expected.t) and np.array_equal(f.reference.x, expected.x)
    assert steering.references == [f.reference]


def test_a_robot_backing_up_starts_the_time_law_from_rest():
    f = follower()
    f.set_untimed_path(*straight_points(), (0.0, 0.0, 0.0), -0.4, 0.0)
    assert f.reference.v[0] == 0.0


def test_an_untimed_path_is_timed_at_the_limits():
    f = follower()
    f.set_untimed_path(*straight_points(), (0.0, 0.0, 0.0), 0.0, 0.0)
    # 2.95 m from rest: ramps of 0.5 s (1 m/s^2 to 0.5 m/s), 2.7 m at 0.5 m/s between
    assert f.reference.end_time_s == pytest.approx(0.5 + 5.4 + 0.5, abs=0.05)
    assert f.reference.v.max() == pytest.approx(0.5)
    assert f.reference.x[-1] == pytest.approx(2.95)


def test_an_untimed_path_without_odometry_is_refused_and_the_path_followed_stays():
    f = follower()
    ref = timed_line()
    f.set_timed_path(ref, 5.0)
    with pytest.raises(ValueError, match='no odometry yet'):
        f.set_untimed_path(*straight_points(), None, 0.0, None)
    assert f.reference is ref and f.start_s == 5.0 and not f.untimed


def test_a_timed_path_is_followed_at_its_own_times():
    steering = RecordingSteering()
    f = follower(steering)
    ref = timed_line()
    f.set_timed_path(ref, 50.0)
    assert not f.untimed and steering.references == [ref]
    v, w, outcome = f.compute_velocity_commands((0.1, -0.2, 0.3), 51.5)
    assert (v, w) == steering.output and outcome.status == RUNNING and not outcome.ended
    assert steering.calls[-1] == (0.1, -0.2, 0.3, *ref.at(1.5))    # the reference 1.5 s in


def test_a_path_that_is_no_goal_ends_done_after_s_after_its_reference():
    f = follower()
    ref = timed_line()
    f.set_timed_path(ref, 0.0)
    at_end = (float(ref.x[-1]), 0.0, 0.0)
    end = ref.end_time_s
    assert f.compute_velocity_commands(at_end, end + 0.5)[2].status == RUNNING   # no goal check
    assert f.compute_velocity_commands(at_end, end + 2.0)[2].status == RUNNING
    v, w, outcome = f.compute_velocity_commands(at_end, end + 2.01)
    assert (v, w, outcome.status, outcome.reason) == (0.0, 0.0, DONE, 'reference path done')
    assert not f.following


def test_goal_reached_within_tolerance_succeeds():
    f = follower()
    ref = timed_line()
    f.set_timed_path(ref, 0.0, goal=True)
    end_x = float(ref.x[-1])
    assert f.compute_velocity_commands((end_x, 0.0, 0.0), ref.end_time_s - 0.01)[2].status == RUNNING
    assert f.compute_velocity_commands((end_x - 0.15, 0.0, 0.0), ref.end_time_s)[2].status == RUNNING
    v, w, outcome = f.compute_velocity_commands((end_x - 0.054, 0.072, 0.0), ref.end_time_s + 0.3)
    assert (v, w, outcome.status) == (0.0, 0.0, SUCCEEDED)
    assert outcome.reason == 'goal reached (0.090 m from the last pose)'
    assert not f.following
    with pytest.raises(RuntimeError):
        f.compute_velocity_commands((end_x, 0.0, 0.0), ref.end_time_s + 0.4)


def test_goal_still_away_done_after_s_after_the_reference_fails_patience_exceeded():
    f = follower(done_after_s=1.5)
    ref = timed_line()
    f.set_timed_path(ref, 0.0, goal=True)
    away = (float(ref.x[-1]) - 0.5, 0.0, 0.0)
    assert f.compute_velocity_commands(away, ref.end_time_s + 1.5)[2].status == RUNNING
    v, w, outcome = f.compute_velocity_commands(away, ref.end_time_s + 1.51)
    assert (v, w, outcome.status, outcome.code) == (0.0, 0.0, FAILED, PATIENCE_EXCEEDED)
    assert outcome.reason == '0.50 m from the goal 1.5 s after the reference ended'
    assert not f.following


def test_a_preempted_goal_drives_on_as_a_path_that_is_no_goal():
    f = follower()
    ref = timed_line()
    f.set_timed_path(ref, 0.0, goal=True)
    f.drop_goal()
    at_end = (float(ref.x[-1]), 0.0, 0.0)
    assert f.compute_velocity_commands(at_end, ref.end_time_s)[2].status == RUNNING
    assert f.compute_velocity_commands(at_end, ref.end_time_s + 2.1)[2].status == DONE


def test_a_path_that_ends_at_the_robot_succeeds_at_once():
    f = follower()
    robot = (1.3, -0.4, 0.0)
    f.set_untimed_path([robot[0] - 0.01, robot[0]], [robot[1]] * 2, robot, 0.0, 20.0, goal=True)
    t, outcome = 20.0, None
    while t < 23.0:
        _, _, outcome = f.compute_velocity_commands(robot, t)
        if outcome.ended:
            break
        t += 0.02
    assert outcome.status == SUCCEEDED
    assert t - 20.0 <= 0.25      # a 1 cm path from rest to rest at 1 m/s^2 takes 0.2 s


def test_a_non_finite_steering_command_becomes_a_stop_with_a_reason():
    f = follower(RecordingSteering(output=(math.nan, 0.2)))
    f.set_timed_path(timed_line(), 0.0)
    v, w, outcome = f.compute_velocity_commands((0.0, 0.0, 0.0), 1.0)
    assert (v, w, outcome.status) == (0.0, 0.0, RUNNING)
    assert 'non-finite' in outcome.reason and f.following


def test_a_lower_speed_limit_retimes_the_rest_of_an_untimed_path():
    steering = RecordingSteering()
    f = follower(steering)
    xs, ys = straight_points()
    f.set_untimed_path(xs, ys, (0.0, 0.0, 0.0), 0.0, 0.0)
    first = f.reference
    assert f.set_parameters({'max_speed_mps': 0.2, 'frame_id': 'odom'})
    f.retime((1.0, 0.0, 0.0), 0.2, 3.0)
    assert f.start_s == 3.0 and f.reference.x[0] == pytest.approx(1.0, abs=0.02)
    assert f.reference.v.max() == pytest.approx(0.2)
    # the 1.95 m left at 0.2 m/s take longer than the whole path at 0.5 m/s
    assert f.reference.end_time_s > first.end_time_s
    assert steering.references == [first, f.reference]


def test_untimed_paths_are_driven_at_the_cruise_speed_bounded_by_the_limit():
    xs, ys = straight_points()
    slow = follower(cruise_speed_mps=0.25)
    slow.set_untimed_path(xs, ys, (0.0, 0.0, 0.0), 0.0, 0.0)
    assert slow.reference.v.max() == pytest.approx(0.25)
    capped = follower(cruise_speed_mps=2.0, max_speed_mps=0.4)
    capped.set_untimed_path(xs, ys, (0.0, 0.0, 0.0), 0.0, 0.0)
    assert capped.reference.v.max() == pytest.approx(0.4)
    assert slow.set_parameters({'cruise_speed_mps': 0.1})      # a time-law parameter: retimes


def test_only_the_time_laws_limits_retime_and_only_an_untimed_path():
    f = follower()
    f.set_untimed_path(*straight_points(), (0.0, 0.0, 0.0), 0.0, 0.0)
    assert not f.set_parameters({'goal_tolerance_m': 0.3, 'max_angular_accel_radps2': 1.0})
    assert f.parameters['goal_tolerance_m'] == 0.3
    f.set_timed_path(timed_line(), 0.0)
    assert not f.set_parameters({'max_speed_mps': 0.2})
    with pytest.raises(ValueError):
        f.retime((0.0, 0.0, 0.0), 0.0, 1.0)


def test_a_new_tolerance_applies_to_the_path_being_followed():
    f = follower()
    ref = timed_line()
    f.set_timed_path(ref, 0.0, goal=True)
    near = (float(ref.x[-1]) - 0.2, 0.0, 0.0)
    assert f.compute_velocity_commands(near, ref.end_time_s)[2].status == RUNNING
    f.set_parameters({'goal_tolerance_m': 0.25})
    assert f.compute_velocity_commands(near, ref.end_time_s)[2].status == SUCCEEDED


def test_a_new_steering_law_gets_the_path_being_followed():
    f = follower()
    idle = RecordingSteering()
    f.set_steering(idle)
    assert idle.references == []
    f.set_timed_path(timed_line(), 0.0)
    other = RecordingSteering(output=(0.05, -0.05))
    f.set_steering(other)
    assert other.references == [f.reference]
    assert f.compute_velocity_commands((0.0, 0.0, 0.0), 1.0)[:2] == (0.05, -0.05)


def test_distance_to_goal_is_the_arc_length_left_from_the_nearest_point():
    f = follower()
    xs = [0.0, 1.0, 2.0, 2.0, 2.0]
    ys = [0.0, 0.0, 0.0, 1.0, 2.0]                  # 2 m along x, then 2 m along y
    f.set_untimed_path(xs, ys, (0.0, 0.0, 0.0), 0.0, 0.0)
    assert f.distance_to_goal(0.0, 0.0) == pytest.approx(4.0, abs=0.02)
    assert f.distance_to_goal(2.3, 0.9) == pytest.approx(1.1, abs=0.02)   # beside the second leg
    assert f.distance_to_goal(5.0, 5.0) == pytest.approx(0.0, abs=0.02)


def test_no_progress_for_patience_fails():
    f = follower()
    f.set_timed_path(timed_line(), 0.0, goal=True)
    remaining, outcome = f.progress(0.0, 0.0, 100.0)
    assert remaining == pytest.approx(2.0, abs=0.01) and outcome.status == RUNNING
    assert f.progress(0.04, 0.0, 105.0)[1].status == RUNNING     # 4 cm: less than min_progress_m
    assert f.progress(0.04, 0.0, 110.0)[1].status == RUNNING
    remaining, outcome = f.progress(0.04, 0.0, 110.01)
    assert (outcome.status, outcome.code) == (FAILED, FAILED_TO_MAKE_PROGRESS)
    assert outcome.reason == '1.96 m to go and no 0.05 m of progress in 10 s'
    assert not f.following


def test_progress_of_min_progress_m_restarts_the_patience():
    f = follower()
    f.set_timed_path(timed_line(), 0.0, goal=True)
    f.progress(0.0, 0.0, 0.0)
    assert f.progress(0.06, 0.0, 9.0)[1].status == RUNNING       # 6 cm: progress
    assert f.progress(0.06, 0.0, 18.9)[1].status == RUNNING
    assert f.progress(0.06, 0.0, 19.1)[1].status == FAILED


def test_a_new_path_restarts_the_progress_check_and_retiming_does_not():
    f = follower()
    f.set_untimed_path(*straight_points(), (0.0, 0.0, 0.0), 0.0, 0.0, goal=True)
    f.progress(0.0, 0.0, 0.0)
    f.set_parameters({'max_speed_mps': 0.3})
    f.retime((0.0, 0.0, 0.0), 0.0, 5.0)
    assert f.progress(0.0, 0.0, 10.5)[1].status == FAILED         # a new limit is no progress
    f.set_untimed_path(*straight_points(), (0.0, 0.0, 0.0), 0.0, 0.0, goal=True)
    f.progress(0.0, 0.0, 20.0)
    assert f.progress(0.0, 0.0, 29.0)[1].status == RUNNING


@pytest.fixture(scope='module')
def enhanced():
    return load_preset('enhanced').make_steering()


def test_the_enhanced_steering_drives_a_robot_along_an_untimed_s_curve_to_its_goal(enhanced):
    """A unicycle driven by the follower's commands, limited as fuzzy_steering
    limits them, at 50 Hz: on the path within 5 cm, and the goal reached."""
    points = s_curve_points()
    f = follower(enhanced)
    limiter = CommandLimiter(0.5, 1.0, 1.0, 4.0)
    x, y, theta, t, dt = 0.0, 0.0, 0.0, 0.0, 0.02
    f.set_untimed_path(*zip(*points), (x, y, theta), 0.0, t, goal=True)
    xs, ys, outcome = [], [], None
    for _ in range(int(60.0 / dt)):
        v, w, outcome = f.compute_velocity_commands((x, y, theta), t)
        if outcome.ended:
            break
        v, w = limiter.limit(v, w, dt)
        x, y, theta, t = (x + v * dt * math.cos(theta), y + v * dt * math.sin(theta),
                          theta + w * dt, t + dt)
        xs.append(x)
        ys.append(y)
    assert outcome.status == SUCCEEDED, outcome
    assert cross_track_m(points, xs, ys).max() <= 0.05
    assert math.hypot(x - points[-1][0], y - points[-1][1]) <= PARAMS['goal_tolerance_m']
