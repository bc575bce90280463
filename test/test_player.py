"""`hfuzzy-nav play`: recorded timing, --clock from the bag time, --loop."""
import time

from geometry_msgs.msg import Twist
from rosgraph_msgs.msg import Clock

from hfuzzy_nav.ros.qos import CLOCK_QOS
from ros_harness import start_cli, wait_cli
from test_bag_format import write_bag


def test_play_keeps_the_recorded_timing_and_publishes_a_clock(tmp_path, probe):
    bag = tmp_path / 'b'
    write_bag(bag, n=100)   # /cmd_vel every 10 ms from t = 1 s, 1 s long
    cmds = probe.subscribe(Twist, '/cmd_vel')
    clocks = probe.subscribe(Clock, '/clock', CLOCK_QOS)
    arrivals = []
    probe.node.create_subscription(Twist, '/cmd_vel', lambda m: arrivals.append(time.monotonic()), 10)
    play = start_cli('play', bag, '--clock', '--topics', '/cmd_vel', '--delay', '10.0')
    assert wait_cli(probe, play) == 0, play.stderr.read().decode()
    assert len(cmds) == 100 and [m.linear.x for m in cmds][:3] == [0.0, 0.01, 0.02]
    assert 0.8 < arrivals[-1] - arrivals[0] < 1.5   # recorded span 0.99 s, played in real time
    stamps = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clocks]
    assert stamps and 0.99 <= min(stamps) and max(stamps) <= 2.2  # the bag's own time


def test_play_loops_and_scales_the_rate(tmp_path, probe):
    bag = tmp_path / 'b'
    write_bag(bag, n=50)
    cmds = probe.subscribe(Twist, '/cmd_vel')
    play = start_cli('play', bag, '--loop', '--rate', '5', '--topics', '/cmd_vel', '--delay', '10.0')
    try:
        probe.spin_until(lambda: len(cmds) >= 120, 60.0, 'two loops')
    finally:
        play.terminate()
        play.wait(10)
    xs = [m.linear.x for m in cmds]
    assert xs.count(0.0) >= 2  # the first message came again


def test_play_refuses_topics_a_live_node_publishes_unless_remapped_or_forced(tmp_path, probe):
    bag = tmp_path / 'b'
    write_bag(bag, n=20)
    live = probe.publisher(Twist, '/cmd_vel')     # a live graph's command publisher
    play = start_cli('play', bag, '--topics', '/cmd_vel', '--delay', '10.0')
    assert wait_cli(probe, play) == 2
    err = play.stderr.read().decode()
    assert err.startswith('hfuzzy-nav: error: refusing to publish onto a live graph: /cmd_vel '
                          '(published by /test_probe)'), err
    assert len(err.splitlines()) == 1
    cmds = probe.subscribe(Twist, '/replayed')
    play = start_cli('play', bag, '--topics', '/cmd_vel', '--remap', '/cmd_vel:=/replayed',
                     '--delay', '10.0')
    assert wait_cli(probe, play) == 0, play.stderr.read().decode()
    forced = start_cli('play', bag, '--topics', '/cmd_vel', '--force', '--delay', '1.0')
    assert wait_cli(probe, forced) == 0
    assert len(cmds) == 20
    del live
