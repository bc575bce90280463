"""fuzzy_steering over DDS with the paths and commands of a real stack:
untimed volatile paths (a planner's, RViz's), paths in map through /tf,
TwistStamped commands, and the speed and acceleration limits on every
command it sends."""
import math

import pytest
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Path

from hfuzzy_nav.ros.qos import PATH_QOS, TF_QOS
from hfuzzy_nav.ros.transforms import TFMessage, transform_stamped
from ros_harness import NodeProc
from test_fuzzy_steering_node import MODULE, OdomStream
from untimed_paths import untimed_path

LIMITS = ('-p', 'max_speed_mps:=0.5', '-p', 'cruise_speed_mps:=0.5', '-p', 'max_accel_mps2:=1.0', '-p', 'max_rate_radps:=1.0',
          '-p', 'max_angular_accel_radps2:=4.0')


def line(dx, dy, n=60, step=0.05):
    return [(k * step * dx, k * step * dy) for k in range(n)]


def start(probe, procs, *args, kind=Twist):
    procs.append(NodeProc(MODULE, '-p', 'controller:=enhanced', *LIMITS, *args))
    cmds = probe.subscribe(kind, 'cmd_vel')
    odom = OdomStream(probe)
    odom.pose = (0.0, 0.0, 0.0)
    path = probe.publisher(Path, 'reference_path', PATH_QOS)      # volatile, like RViz
    probe.spin_until(lambda: odom.get_subscription_count() > 0 and path.get_subscription_count() > 0,
                     30.0, 'fuzzy_steering to subscribe')
    probe.spin_for(0.5)
    return cmds, odom, path


def test_an_untimed_volatile_path_is_followed_within_the_limits(probe, procs):
    cmds, odom, path = start(probe, procs)
    try:
        path.publish(untimed_path(line(1.0, 0.0)))
        probe.spin_until(lambda: len(cmds) > 40, 10.0, 'commands')
    finally:
        odom.stop()
    v = [c.linear.x for c in cmds]
    assert max(v) > 0.2 and max(v) <= 0.5 + 1e-9
    # A command per odometry message (50 Hz here), timed by its stamp: 1 m/s^2
    # allows 1.0 * dt a step, dt the stamps' step (0.02 s, or more when a loaded
    # test process sends late).
    t = odom.stamps_s
    dt_s = max(0.02, max(b - a for a, b in zip(t, t[1:])))
    assert all(b - a <= 1.0 * dt_s * 1.5 + 1e-9 for a, b in zip(v, v[1:])), (dt_s, v)
    assert all(abs(c.angular.z) <= 1.0 + 1e-9 for c in cmds)


def test_commands_can_be_twist_stamped_in_base_link(probe, procs):
    cmds, odom, path = start(probe, procs, '-p', 'cmd_vel_stamped:=true', kind=TwistStamped)
    try:
        path.publish(untimed_path(line(1.0, 0.0)))
        probe.spin_until(lambda: len(cmds) > 5, 10.0, 'stamped commands')
    finally:
        odom.stop()
    assert all(c.header.frame_id == 'base_link' for c in cmds)
    assert cmds[-1].header.stamp.sec > 0 and cmds[-1].twist.linear.x > 0.0


def test_a_path_in_map_is_followed_through_map_to_odom(probe, procs):
    cmds, odom, path = start(probe, procs)
    tf = probe.publisher(TFMessage, '/tf', TF_QOS)
    try:
        path.publish(untimed_path(line(1.0, 0.0), frame='map'))   # no transform yet: refused
        probe.spin_for(0.5)
        assert not cmds
        probe.spin_until(lambda: tf.get_subscription_count() > 0, 10.0, '/tf subscriber')
        # odom is turned +90 degrees in map: the robot (odom heading 0) faces map +y,
        # so a path along map +x lies to its right
        for _ in range(5):
            tf.publish(TFMessage(transforms=[transform_stamped(probe.node.get_clock().now().to_msg(),
                                                               'map', 'odom', 0.0, 0.0, math.pi / 2)]))
            probe.spin_for(0.05)
        path.publish(untimed_path(line(1.0, 0.0), frame='map'))
        probe.spin_until(lambda: len(cmds) > 20, 10.0, 'commands for the map path')
    finally:
        odom.stop()
    assert sum(c.angular.z for c in cmds[-10:]) < -1.0     # turning right, hard


def test_paths_in_other_frames_are_refused(probe, procs):
    cmds, odom, path = start(probe, procs)
    try:
        path.publish(untimed_path(line(1.0, 0.0), frame='base_link'))
        probe.spin_for(1.0)
    finally:
        odom.stop()
    assert not cmds


def test_velocity_mode_commands_are_limited_too(probe, procs):
    import time
    procs.append(NodeProc(MODULE, '-p', 'mode:=velocity', *LIMITS))
    cmds = []     # (arrival time, v, w)
    probe.node.create_subscription(Twist, 'cmd_vel', lambda m: cmds.append(
        (time.monotonic(), m.linear.x, m.angular.z)), 100)
    cmd_in = probe.publisher(Twist, 'cmd_vel_in')
    probe.spin_until(lambda: cmd_in.get_subscription_count() > 0, 30.0, 'fuzzy_steering')
    probe.spin_for(0.5)
    msg = Twist()
    msg.linear.x, msg.angular.z = 2.0, -3.0       # beyond both limits
    for _ in range(100):
        cmd_in.publish(msg)
        probe.spin_for(0.01)
    probe.spin_until(lambda: len(cmds) > 80, 5.0, 'relayed commands')
    t0, v0, _ = cmds[0]
    assert v0 == pytest.approx(0.01)             # the first: 1 m/s^2 over one 10 ms sample
    assert max(v for _, v, _ in cmds) == pytest.approx(0.5)
    assert min(w for _, _, w in cmds) == pytest.approx(-1.0)
    # the ramp follows the measured interval: never faster than 1 m/s^2 (10 ms of slack)
    assert all(v <= v0 + 1.0 * (t - t0 + 0.01) + 1e-9 for t, v, _ in cmds)
    assert any(v > 0.3 for _, v, _ in cmds)


def test_the_followed_path_is_published_timed(probe, procs):
    from hfuzzy_nav.core.path_timing import SpeedLimits, timed_reference
    from hfuzzy_nav.ros.conversions import stamp_to_s
    from hfuzzy_nav.ros.qos import LATCHED_QOS
    cmds, odom, path = start(probe, procs)
    followed = probe.subscribe(Path, 'followed_path', LATCHED_QOS)
    try:
        path.publish(untimed_path(line(1.0, 0.0)))
        probe.spin_until(lambda: followed, 10.0, 'followed_path')
    finally:
        odom.stop()
    stamps = [stamp_to_s(p.header.stamp) for p in followed[-1].poses]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))           # timed now
    # the time law of LIMITS from the robot at rest at the start (a straight
    # line: any lateral limit); test_path_follower checks its numbers
    law = timed_reference(*zip(*line(1.0, 0.0)), SpeedLimits(0.5, 1.0, 0.5, 1.0), (0.0, 0.0), 0.0)
    assert stamps[-1] - stamps[0] == pytest.approx(law.end_time_s, abs=1e-6)
    assert followed[-1].poses[-1].pose.position.x == pytest.approx(2.95, abs=1e-6)


def test_managed_steering_waits_for_activation_and_deactivating_sends_zero(probe, procs):
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    cmds, odom, path = start(probe, procs, '-p', 'managed:=true')
    change = probe.node.create_client(ChangeState, 'fuzzy_steering/change_state')

    def transition(tid):
        assert change.wait_for_service(timeout_sec=10.0)
        future = change.call_async(ChangeState.Request(transition=Transition(id=tid)))
        probe.spin_until(future.done, 10.0, 'the transition')
        assert future.result().success

    try:
        path.publish(untimed_path(line(1.0, 0.0)))
        probe.spin_for(0.5)
        assert not any(c.linear.x for c in cmds)                      # not active: nothing driven
        transition(Transition.TRANSITION_CONFIGURE)
        transition(Transition.TRANSITION_ACTIVATE)
        path.publish(untimed_path(line(1.0, 0.0)))   # a path sent while inactive is dropped
        probe.spin_until(lambda: cmds and cmds[-1].linear.x > 0.05, 10.0, 'commands once active')
        transition(Transition.TRANSITION_DEACTIVATE)
        probe.spin_for(0.3)
        assert cmds[-1].linear.x == 0.0 and cmds[-1].angular.z == 0.0
        count = len(cmds)
        probe.spin_for(0.5)
        assert len(cmds) <= count + 5           # the stop's few zeros, then silent
        assert all(c.linear.x == 0.0 for c in cmds[count:])
    finally:
        odom.stop()


def test_a_stale_map_to_odom_stops_map_paths(probe, procs):
    cmds, odom, path = start(probe, procs, '-p', 'transform_timeout_s:=0.5')
    tf = probe.publisher(TFMessage, '/tf', TF_QOS)
    try:
        probe.spin_until(lambda: tf.get_subscription_count() > 0, 10.0, '/tf subscriber')
        now = probe.node.get_clock().now().nanoseconds * 1e-9
        from hfuzzy_nav.ros.conversions import s_to_stamp
        for _ in range(3):     # a transform 5 s old: stale against the odometry's stamps
            tf.publish(TFMessage(transforms=[transform_stamped(s_to_stamp(now - 5.0), 'map', 'odom',
                                                               0.0, 0.0, 0.0)]))
            probe.spin_for(0.05)
        path.publish(untimed_path(line(1.0, 0.0), frame='map'))
        probe.spin_for(0.8)
        assert not cmds                                              # refused
        for _ in range(10):    # fresh now: followed, then it goes stale and the robot stops
            tf.publish(TFMessage(transforms=[transform_stamped(probe.node.get_clock().now().to_msg(),
                                                               'map', 'odom', 0.0, 0.0, 0.0)]))
            probe.spin_for(0.02)
        path.publish(untimed_path(line(1.0, 0.0), frame='map'))
        probe.spin_until(lambda: any(c.linear.x > 0.05 for c in cmds), 10.0, 'commands')
        probe.spin_for(1.5)
        assert cmds[-1].linear.x == 0.0 and cmds[-1].angular.z == 0.0
    finally:
        odom.stop()


def test_a_timed_goal_without_odometry_fails_instead_of_hanging(probe, procs):
    from action_msgs.msg import GoalStatus
    from nav2_msgs.action import FollowPath
    from rclpy.action import ActionClient
    from test_fuzzy_steering_node import straight_path
    procs.append(NodeProc(MODULE, *LIMITS))
    client = ActionClient(probe.node, FollowPath, 'follow_path')
    probe.spin_until(client.server_is_ready, 30.0, 'the follow_path server')
    now = probe.node.get_clock().now().nanoseconds * 1e-9
    future = client.send_goal_async(FollowPath.Goal(path=straight_path(now + 1.0, length=2.0)))
    probe.spin_until(future.done, 10.0, 'the goal response')
    result = future.result().get_result_async()
    probe.spin_until(result.done, 10.0, 'a result')
    assert result.result().status == GoalStatus.STATUS_ABORTED
    assert result.result().result.error_code == FollowPath.Result.FAILED_TO_MAKE_PROGRESS
    client.destroy()


def test_a_lower_speed_limit_retimes_the_rest_of_an_untimed_path(probe, procs):
    from hfuzzy_nav.ros.conversions import stamp_to_s
    from hfuzzy_nav.ros.qos import LATCHED_QOS
    cmds, odom, path = start(probe, procs)
    followed = probe.subscribe(Path, 'followed_path', LATCHED_QOS)
    try:
        path.publish(untimed_path(line(1.0, 0.0)))
        probe.spin_until(lambda: followed, 10.0, 'followed_path')
        first = followed[-1]
        assert probe.set_parameters('fuzzy_steering', max_speed_mps=0.2)[0].successful
        probe.spin_until(lambda: len(followed) >= 2, 10.0, 'the path timed again')
    finally:
        odom.stop()

    def duration(p):
        return stamp_to_s(p.poses[-1].header.stamp) - stamp_to_s(p.poses[0].header.stamp)
    assert duration(followed[-1]) > 2.0 * duration(first)     # 2.95 m at 0.2 instead of 0.5 m/s
