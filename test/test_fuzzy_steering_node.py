"""fuzzy_steering over DDS: tracks a path in position mode, relays
cmd_vel_in in velocity mode, switches live, idles when done or cancelled."""
import math
import threading
import time

import pytest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry, Path

from hfuzzy_nav.ros.qos import LATCHED_QOS
from hfuzzy_nav.core.reference import PathReference, SampledReference, SegmentPath, TrapezoidSpeed, line
from hfuzzy_nav.ros.conversions import odometry_msg, reference_to_path
from ros_harness import NodeProc

MODULE = 'hfuzzy_nav.ros.fuzzy_steering'


def straight_path(start_s, length=20.0):
    ref = PathReference(SegmentPath([line(length)]), TrapezoidSpeed(length, 0.5, 0.5))
    return reference_to_path(SampledReference.from_reference(ref, 0.05), start_s)


class OdomStream:
    """Odometry at 50 Hz from a thread, at a pose the test can move."""

    def __init__(self, probe):
        self.pub = probe.publisher(Odometry, 'odom')
        self.clock = probe.node.get_clock()
        self.pose = None
        self.running = True
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()

    def loop(self):
        self.stamps_s = []   # of every message sent: a loaded test process sends late
        while self.running:
            if self.pose is not None:
                now = self.clock.now()
                self.stamps_s.append(now.nanoseconds * 1e-9)
                self.pub.publish(odometry_msg(now.to_msg(), 'odom', 'base_link',
                                              *self.pose, 0.0, 0.0, [0.0] * 6, [0.0] * 6))
            time.sleep(0.02)

    def get_subscription_count(self):
        return self.pub.get_subscription_count()

    def stop(self):
        self.running = False
        self.thread.join()


# The paper's steering, unlimited (the simulated graph's params file does the
# same); test_fuzzy_steering_limits.py covers the limits.
UNLIMITED = ('-p', 'max_speed_mps:=3.0', '-p', 'max_rate_radps:=6.0', '-p', 'max_accel_mps2:=1000.0',
             '-p', 'max_angular_accel_radps2:=10000.0')


@pytest.fixture
def steering(probe, procs):
    procs.append(NodeProc(MODULE, '-p', 'controller:=enhanced', *UNLIMITED))
    cmds = probe.subscribe(Twist, 'cmd_vel')
    odom = OdomStream(probe)
    path = probe.publisher(Path, 'reference_path', LATCHED_QOS)
    cmd_in = probe.publisher(Twist, 'cmd_vel_in')
    probe.spin_until(lambda: odom.get_subscription_count() > 0 and path.get_subscription_count() > 0,
                     30.0, 'fuzzy_steering to subscribe')
    yield cmds, odom, path, cmd_in
    odom.stop()


def publish_odom(probe, odom, x=0.0, y=0.0, theta=0.0):
    odom.pose = (x, y, theta)


def now_s(probe):
    return probe.node.get_clock().now().nanoseconds * 1e-9


def relay(probe, cmd_in, v, seconds=0.4):
    msg = Twist()
    msg.linear.x = v
    for _ in range(int(seconds / 0.02)):
        cmd_in.publish(msg)
        probe.spin_for(0.02)


def test_tracks_in_position_mode_and_switches_to_velocity_mode_live(probe, steering):
    cmds, odom, path, cmd_in = steering
    publish_odom(probe, odom)
    path.publish(straight_path(now_s(probe) - 2.0))  # started 2 s ago: the reference is ahead
    probe.spin_until(lambda: cmds and cmds[-1].linear.x > 0.3, 20.0, 'a tracking command')
    relay(probe, cmd_in, 0.123)                     # ignored in position mode
    assert all(abs(c.linear.x - 0.123) > 1e-9 for c in cmds)

    res = probe.set_parameters('fuzzy_steering', mode='velocity')
    assert res[0].successful, res[0].reason
    del cmds[:]
    relay(probe, cmd_in, 0.123)
    relayed = [c.linear.x for c in cmds if c.linear.x != 0.0]
    assert relayed and all(v == pytest.approx(0.123) for v in relayed)

    assert probe.set_parameters('fuzzy_steering', mode='position')[0].successful
    del cmds[:]
    publish_odom(probe, odom)
    probe.spin_until(lambda: cmds and cmds[-1].linear.x > 0.3, 20.0, 'tracking again')

    bad = probe.set_parameters('fuzzy_steering', mode='teleport')
    assert not bad[0].successful and 'mode' in bad[0].reason


def test_cancelled_path_sends_zeros_then_goes_silent(probe, steering):
    cmds, odom, path, _ = steering
    publish_odom(probe, odom)
    path.publish(straight_path(now_s(probe) - 2.0))
    probe.spin_until(lambda: cmds and cmds[-1].linear.x > 0.3, 20.0, 'a tracking command')
    path.publish(Path())  # an empty path cancels
    probe.spin_until(lambda: cmds[-1].linear.x == 0.0, 5.0, 'a zero command')
    probe.spin_for(0.3)
    count = len(cmds)
    probe.spin_for(0.5)
    assert len(cmds) == count  # silent
    assert cmds[-1].linear.x == 0.0 and cmds[-1].angular.z == 0.0


def test_finished_path_goes_idle(probe, steering):
    cmds, odom, path, _ = steering
    publish_odom(probe, odom, x=2.0)
    path.publish(straight_path(now_s(probe) - 8.0, length=2.0))  # ended ~2.5 s ago
    probe.spin_for(1.5)
    count = len(cmds)
    probe.spin_for(0.5)
    assert len(cmds) == count and (not cmds or cmds[-1].linear.x == 0.0)


def test_live_retune_of_the_lookahead_changes_the_command(probe, steering):
    cmds, odom, path, _ = steering
    path.publish(straight_path(now_s(probe) + 1000.0))  # not started: reference at the start
    publish_odom(probe, odom, y=-0.1)                     # 0.1 m right of it
    probe.spin_until(lambda: len(cmds) > 3, 20.0, 'commands')
    w_before = cmds[-1].angular.z
    assert w_before > 0.0  # turns left towards the path
    assert probe.set_parameters('fuzzy_steering', steering__lookahead_m=0.6)[0].successful
    probe.spin_for(0.3)
    assert cmds[-1].angular.z < w_before  # a longer lookahead steers more gently
    bad = probe.set_parameters('fuzzy_steering', steering__inputs__d_e__terms__PS=[0.3, 0.2, 0.4])
    assert not bad[0].successful and 'steering.inputs.d_e.terms.PS' in bad[0].reason


def test_nan_odometry_is_dropped(probe, steering):
    cmds, odom, path, _ = steering
    publish_odom(probe, odom)
    path.publish(straight_path(now_s(probe) - 2.0))
    probe.spin_until(lambda: len(cmds) > 3, 20.0, 'commands')
    publish_odom(probe, odom, x=math.nan)
    probe.spin_for(0.3)
    count = len(cmds)
    probe.spin_for(0.3)
    assert len(cmds) == count  # NaN odometry drives no commands
    assert all(math.isfinite(c.linear.x) and math.isfinite(c.angular.z) for c in cmds)




def test_an_oversized_path_is_refused_from_its_length_and_the_commands_go_on(probe, procs,
                                                                            steering):
    """1,000,000 poses (72 MB, from a process of its own) while a path is followed:
    refused from its pose count without being deserialized (that took 15.6 s)
    or copied into Python (rclpy's take held the GIL for 0.14 s: the path is
    taken off the executor's thread and received by a DDS participant of its
    own, ros/raw_take.py), the path followed on. The longest gap between
    commands measured 0.024 s (0.07-0.13 s with the path in the node's own
    participant, 0.16-0.41 s with rclpy's take). The bound here is 0.25 s,
    for a loaded machine. The publisher: studies/faults.py's."""
    import subprocess
    import sys
    from hfuzzy_nav.studies.faults import HUGE_PATH_PUBLISHER
    cmds, odom, path, _ = steering
    arrivals = []
    probe.node.create_subscription(Twist, 'cmd_vel', lambda m: arrivals.append(
        (time.monotonic(), m.linear.x)), 10)
    publish_odom(probe, odom)
    path.publish(straight_path(now_s(probe) - 2.0))
    probe.spin_until(lambda: cmds and cmds[-1].linear.x > 0.3, 20.0, 'a tracking command')
    publisher = subprocess.Popen([sys.executable, '-c', HUGE_PATH_PUBLISHER, '1000000'],
                                 stdout=subprocess.PIPE, text=True)
    try:
        assert publisher.stdout.readline().strip() == 'publishing'
        t0 = time.monotonic()
        probe.spin_for(3.0)
    finally:
        publisher.kill()
        publisher.wait(10)
    during = [t for t, _ in arrivals if t >= t0]
    gaps = [b - a for a, b in zip(during, during[1:])]
    print(f'longest cmd_vel gap while refused: {max(gaps):.3f} s')
    assert during and max(gaps) < 0.25, f'longest cmd_vel gap {max(gaps):.3f} s'
    assert arrivals[-1][1] > 0.3, 'the path followed was stopped'
    assert 'refused: 1000000 poses, more than max_path_poses 100000' in procs[0].output()


def test_a_path_refused_right_after_a_good_one_does_not_replace_it(probe, procs, steering):
    """Two paths within a millisecond, the second invalid (one pose): the good
    one is still followed. (With a 1-deep queue the second one overwrote it
    before it was taken, seen in the fault campaign's hostile inputs.)"""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    cmds, odom, _, _ = steering
    publish_odom(probe, odom)
    burst = probe.publisher(Path, 'reference_path', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    probe.spin_until(lambda: burst.get_subscription_count() >= 2, 20.0, 'both path subscriptions')
    probe.spin_for(0.5)
    good = straight_path(now_s(probe) - 2.0)
    bad = straight_path(now_s(probe) - 2.0)
    bad.poses = bad.poses[:1]
    for _ in range(5):
        before = len(cmds)
        burst.publish(good)
        burst.publish(bad)
        probe.spin_for(1.0)
        assert len(cmds) > before and cmds[-1].linear.x > 0.3, 'the good path was lost'
        assert 'needs 2 to 100000 poses, got 1' in procs[0].output()
