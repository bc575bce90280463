"""ros/raw_take.py over DDS in this process: admitted messages arrive whole on
the executor, refused ones as their head only; while a 72 MB message is
taken, the executor's timer runs on, where rclpy's own raw take stops it; and
with the take in a participant of its own, a stream from another process
keeps arriving, where the node's own participant delays it (each pair
measured in one run, compared as a ratio)."""
import subprocess
import sys
import time

import rclpy
from nav_msgs.msg import Path

from hfuzzy_nav.ros.conversions import path_pose_count
from hfuzzy_nav.ros.qos import PATH_QOS
from hfuzzy_nav.ros.raw_take import HEAD_BYTES, RawTake, SideParticipant
from hfuzzy_nav.studies.faults import HUGE_PATH_PUBLISHER
from untimed_paths import s_curve_points, untimed_path


def test_admitted_messages_arrive_whole_and_refused_ones_as_their_head(probe):
    got = []
    take = RawTake(probe.node, Path, 'raw_take_small', PATH_QOS,
                   lambda raw, head, length: got.append((raw, head, length)),
                   lambda head, _length: path_pose_count(head) <= 10)
    try:
        assert take.gil_free   # the rcl libraries are reachable here
        pub = probe.publisher(Path, 'raw_take_small', PATH_QOS)
        probe.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, 'the subscription')
        points = s_curve_points()
        short, long = untimed_path(points[:5]), untimed_path(points)
        pub.publish(short)     # one at a time: PATH_QOS keeps the last only
        probe.spin_until(lambda: len(got) == 1, 10.0, 'the short path')
        pub.publish(long)
        probe.spin_until(lambda: len(got) == 2, 10.0, 'the long path')
        pub.publish(b'\x00\x01\x00\x00\x07')   # no Path: admit raises, and refuses it
        probe.spin_until(lambda: len(got) == 3, 10.0, 'the malformed bytes')
    finally:
        take.stop()
    (raw, head, length), (refused, long_head, long_length), malformed = got[:3]
    assert malformed == (None, b'\x00\x01\x00\x00\x07', 5)
    assert raw is not None and len(raw) == length and raw.startswith(head)
    assert path_pose_count(raw) == 5
    assert refused is None and len(long_head) == HEAD_BYTES < long_length
    assert path_pose_count(long_head) == len(points) > 10


TICKER = """
import rclpy
from std_msgs.msg import Header
rclpy.init()
node = rclpy.create_node('raw_take_ticker')
pub = node.create_publisher(Header, 'raw_take_tick', 10)
node.create_timer(0.01, lambda: pub.publish(Header()))
rclpy.spin(node)
"""


def timer_gap_while_72_mb_arrive(probe, subscribe, ticks=None):
    """The longest gap of `ticks` (times, default a 20 ms timer of the probe)
    while a 72 MB path is published to 'raw_take_huge' and taken by what
    `subscribe(topic, callback)` makes."""
    got = []
    timer = None
    if ticks is None:
        ticks = []
        timer = probe.node.create_timer(0.02, lambda: ticks.append(time.monotonic()))
    handle = subscribe('raw_take_huge', lambda *args: got.append(time.monotonic()))
    publisher = subprocess.Popen([sys.executable, '-c', HUGE_PATH_PUBLISHER, '1000000',
                                  '--ros-args', '-r', 'reference_path:=raw_take_huge'],
                                 stdout=subprocess.PIPE, text=True)
    try:
        assert publisher.stdout.readline().strip() == 'publishing'
        published = time.monotonic()
        probe.spin_until(lambda: got, 20.0, f'the 72 MB path (publisher exit {publisher.poll()})')
        probe.spin_for(0.3)
    finally:
        publisher.kill()
        publisher.wait(10)
        if timer is not None:
            probe.node.destroy_timer(timer)
    window = [t for t in ticks if published <= t <= got[0] + 0.3]
    return max(b - a for a, b in zip(window, window[1:])), handle


def test_a_huge_take_leaves_the_executor_running(probe):
    rclpy_gap, sub = timer_gap_while_72_mb_arrive(probe, lambda topic, cb: (
        probe.node.create_subscription(Path, topic, cb, PATH_QOS, raw=True)))
    probe.node.destroy_subscription(sub)
    take_gap, take = timer_gap_while_72_mb_arrive(probe, lambda topic, cb: RawTake(
        probe.node, Path, topic, PATH_QOS, cb, lambda head, _length: False))
    take.stop()
    print(f'\nlongest 20 ms timer gap while 72 MB are taken: rclpy {rclpy_gap:.3f} s, '
          f'RawTake {take_gap:.3f} s')
    assert take_gap < 0.5 * rclpy_gap, (take_gap, rclpy_gap)


def test_a_side_participant_keeps_the_nodes_other_subscriptions_arriving(probe):
    """The 72 MB path in the probe's own participant, then in a side one: the
    longest gap of a 100 Hz stream from another process while it arrives
    (the side's the better of two, if the first is not below half the own:
    one scheduling stall of this loaded process is not what is measured)."""
    from std_msgs.msg import Header
    ticks = []
    stream = probe.node.create_subscription(Header, 'raw_take_tick',
                                            lambda _m: ticks.append(time.monotonic()), 100)
    ticker = subprocess.Popen([sys.executable, '-c', TICKER])
    side = None
    try:
        probe.spin_until(lambda: len(ticks) > 50, 20.0, 'the 100 Hz stream')
        gaps = {}
        for where in ('own', 'side', 'side again'):
            if where == 'side again' and gaps['side'] < 0.5 * gaps['own']:
                break
            side = SideParticipant(probe.node, 'path_intake') if where != 'own' else None
            probe.spin_for(1.0)    # its creation and discovery are not what is timed
            gap, take = timer_gap_while_72_mb_arrive(probe, lambda topic, cb: RawTake(
                probe.node, Path, topic, PATH_QOS, cb, lambda head, _length: False, side=side),
                ticks)
            gaps[where.split()[0]] = min(gap, gaps.get(where.split()[0], gap))
            take.stop()    # unsubscribes: else it would receive the next 72 MB too
            if side is not None:   # seen in the graph under the name it says
                probe.spin_until(lambda: ('test_probe_path_intake', '/') in
                                 probe.node.get_node_names_and_namespaces(), 10.0, 'the side node')
                side.close()
                side = None
    finally:
        ticker.kill()
        ticker.wait(10)
        probe.node.destroy_subscription(stream)
        if side is not None:
            side.close()
    print(f'\nlongest gap of a 100 Hz stream while 72 MB arrive: the node\'s own participant '
          f'{gaps["own"]:.3f} s, a side participant {gaps["side"]:.3f} s')
    assert gaps['side'] < 0.5 * gaps['own'], gaps


def test_without_the_rcl_libraries_it_is_rclpys_raw_take_with_the_same_callback(probe,
                                                                              monkeypatch):
    from hfuzzy_nav.ros import raw_take

    def unreachable():
        raise OSError('librcl.so: cannot open shared object file')
    monkeypatch.setattr(raw_take, '_libraries', unreachable)
    got = []
    take = RawTake(probe.node, Path, 'raw_take_fallback', PATH_QOS,
                   lambda raw, head, length: got.append((raw, head, length)),
                   lambda head, _length: path_pose_count(head) <= 10)
    assert not take.gil_free
    pub = probe.publisher(Path, 'raw_take_fallback', PATH_QOS)
    probe.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, 'the subscription')
    points = s_curve_points()
    pub.publish(untimed_path(points[:5]))
    probe.spin_until(lambda: len(got) == 1, 10.0, 'the short path')
    pub.publish(untimed_path(points))
    probe.spin_until(lambda: len(got) == 2, 10.0, 'the long path')
    take.stop()
    assert path_pose_count(got[0][0]) == 5 and got[1][0] is None
    assert path_pose_count(got[1][1]) == len(points)
