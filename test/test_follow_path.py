"""A stand-in for Nav2: FollowPath goals with RViz-style untimed paths (every
stamp zero) to fuzzy_steering in the graph with the simulated base, each
node a process: the robot reaches the end, feedback comes at >= 5 Hz, a
new goal preempts, a cancel brings the wheels to 0 V within 0.2 s, and bad
paths get INVALID_PATH."""
import math
import time

import pytest
from action_msgs.msg import GoalStatus
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray

from ros_harness import ROOT, NodeProc
from untimed_paths import cross_track_m, s_curve_points, untimed_path

FollowPath = pytest.importorskip('nav2_msgs.action').FollowPath
PARAMS = ROOT / 'config' / 'hfuzzy_nav.params.yaml'
STEERING = ('-p', 'controller:=enhanced', '-p', 'max_speed_mps:=0.5', '-p', 'cruise_speed_mps:=0.5',
            '-p', 'max_accel_mps2:=0.5', '-p', 'max_lateral_accel_mps2:=0.5',
            '-p', 'max_rate_radps:=2.0', '-p', 'max_angular_accel_radps2:=10.0')


@pytest.fixture
def graph(probe, procs):
    sim = ('-p', 'use_sim_time:=true')
    procs.append(NodeProc('hfuzzy_nav.ros.diff_drive_sim', params_files=[PARAMS]))
    procs.append(NodeProc('hfuzzy_nav.ros.odometry', *sim, params_files=[PARAMS]))
    procs.append(NodeProc('hfuzzy_nav.ros.velocity_controller', *sim, params_files=[PARAMS]))
    procs.append(NodeProc('hfuzzy_nav.ros.fuzzy_steering', *sim, *STEERING, params_files=[PARAMS]))
    from rclpy.action import ActionClient
    client = ActionClient(probe.node, FollowPath, 'follow_path')
    truth = probe.subscribe(Odometry, 'ground_truth/odom')
    volts = []     # (arrival time, [left_V, right_V])
    probe.node.create_subscription(Float64MultiArray, 'wheel_voltages',
                                   lambda m: volts.append((time.monotonic(), list(m.data))), 10)
    # An untimed goal needs the robot's pose: without odometry fuzzy_steering
    # refuses it ("no odometry yet"). The probe having odom does not mean the
    # steering has (discovery is per pair, seen on a loaded box): wait until
    # the steering's own /diagnostics says it has had some.
    from diagnostic_msgs.msg import DiagnosticArray
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')

    def steering_has_odom():
        return any(s.hardware_id == 'fuzzy_steering' and any(
            kv.key == 'odom wall age s' and kv.value != 'never' for kv in s.values)
            for d in diagnostics for s in d.status)
    probe.spin_until(lambda: client.server_is_ready() and truth and volts and steering_has_odom(),
                     60.0, 'the graph, the steering\'s odometry and the follow_path server')
    yield client, truth, volts
    client.destroy()


def send(probe, client, path, feedback=None):
    goal = FollowPath.Goal(path=path, controller_id='FollowPath')
    future = client.send_goal_async(goal, feedback_callback=feedback)
    probe.spin_until(future.done, 10.0, 'the goal to be accepted')
    handle = future.result()
    assert handle.accepted
    return handle


def result_of(probe, handle, timeout):
    future = handle.get_result_async()
    probe.spin_until(future.done, timeout, 'the goal result')
    return future.result()


def test_an_untimed_s_curve_is_driven_to_its_end(probe, graph):
    client, truth, _ = graph
    points = s_curve_points()
    feedback = []
    handle = send(probe, client, untimed_path(points),
                  lambda fb: feedback.append((time.monotonic(), fb.feedback)))
    first = len(truth)
    outcome = result_of(probe, handle, 60.0)
    assert outcome.status == GoalStatus.STATUS_SUCCEEDED, outcome.result.error_msg
    assert outcome.result.error_code == FollowPath.Result.NONE
    xs = [m.pose.pose.position.x for m in truth[first:]]
    ys = [m.pose.pose.position.y for m in truth[first:]]
    errors = cross_track_m(points, xs, ys)
    assert errors.max() <= 0.05, f'cross-track error up to {errors.max():.3f} m'
    print(f'\nfollow_path s_curve: cross-track max {errors.max() * 1e3:.1f} mm, '
          f'{len(feedback)} feedback messages')
    assert math.hypot(xs[-1] - points[-1][0], ys[-1] - points[-1][1]) <= 0.1
    times = [t for t, _ in feedback]
    rate = (len(times) - 1) / (times[-1] - times[0])
    print(f'feedback at {rate:.1f} Hz')
    assert len(times) >= 10 and rate >= 5.0
    # No pause: gaps as this process received them, which a loaded machine
    # stretches (0.73 s measured beside the suite's other worker).
    assert max(abs(b - a) for a, b in zip(times, times[1:])) < 1.0
    distances = [fb.distance_to_goal for _, fb in feedback]
    assert distances[0] > 5.0 and distances[-1] < 0.2
    assert max(fb.speed for _, fb in feedback) == pytest.approx(0.5, abs=0.05)


def test_a_new_goal_preempts_and_a_cancel_stops_the_wheels(probe, graph):
    client, truth, volts = graph
    straight = untimed_path([(0.05 * k, 0.0) for k in range(200)])
    first = send(probe, client, straight)
    probe.spin_for(2.0)
    second = send(probe, client, straight)
    outcome = result_of(probe, first, 5.0)
    assert outcome.status == GoalStatus.STATUS_ABORTED and 'preempted' in outcome.result.error_msg
    probe.spin_until(lambda: truth[-1].twist.twist.linear.x > 0.2, 10.0, 'the robot driving')
    assert any(abs(v) > 1.0 for _, data in volts[-20:] for v in data)
    cancel = second.cancel_goal_async()
    sent = time.monotonic()
    probe.spin_until(cancel.done, 5.0, 'the cancel response')
    outcome = result_of(probe, second, 5.0)
    assert outcome.status == GoalStatus.STATUS_CANCELED
    probe.spin_for(0.5)
    after = [(t, data) for t, data in volts if t >= sent]
    assert after and all(data == [0.0, 0.0] for t, data in after if t >= sent + 0.2), \
        'the wheels were not at 0 V 0.2 s after the cancel'
    first_zero = next(t for t, data in after if data == [0.0, 0.0])
    assert first_zero - sent <= 0.2, f'0 V {first_zero - sent:.3f} s after the cancel'
    print(f'\ncancel to 0 V: {(first_zero - sent) * 1e3:.0f} ms')


@pytest.mark.parametrize('poses', [[(1.0, 0.0)], [(0.0, 0.0), (math.nan, 1.0)]],
                         ids=['one pose', 'NaN'])
def test_bad_paths_get_invalid_path(probe, graph, poses):
    client, _, _ = graph
    outcome = result_of(probe, send(probe, client, untimed_path(poses)), 5.0)
    assert outcome.status == GoalStatus.STATUS_ABORTED
    assert outcome.result.error_code == FollowPath.Result.INVALID_PATH


def test_a_refused_preempting_goal_stops_the_robot(probe, graph):
    client, truth, volts = graph
    first = send(probe, client, untimed_path([(0.05 * k, 0.0) for k in range(200)]))
    probe.spin_until(lambda: truth[-1].twist.twist.linear.x > 0.2, 15.0, 'the robot driving')
    second = send(probe, client, untimed_path([(1.0, 0.0)]))          # one pose: refused
    assert result_of(probe, first, 5.0).status == GoalStatus.STATUS_ABORTED
    outcome = result_of(probe, second, 5.0)
    assert outcome.result.error_code == FollowPath.Result.INVALID_PATH
    probe.spin_for(0.5)
    assert all(data == [0.0, 0.0] for t, data in volts[-10:])        # nothing drives on

