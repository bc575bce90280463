"""A storm of FollowPath goals, each preempting the last, cannot grow
fuzzy_steering's memory without bound: a finished goal and its path are kept
RESULT_RETENTION_S (10 s) for its client, so the memory levels off once the
storm is longer than that."""
import time
from pathlib import Path

import pytest
from nav_msgs.msg import Odometry

from ros_harness import NodeProc
from untimed_paths import untimed_path

FollowPath = pytest.importorskip('nav2_msgs.action').FollowPath
POSES = 2000          # a 100 m path at a planner's 5 cm spacing
GOALS_PER_S = 3.0


def rss_mb(pid):
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    raise AssertionError(f'no VmRSS for pid {pid}')


def test_a_goal_storm_levels_off(probe, procs):
    from rclpy.action import ActionClient
    from hfuzzy_nav.ros.follow_path import RESULT_RETENTION_S
    steering = NodeProc('hfuzzy_nav.ros.fuzzy_steering', '-p', 'cruise_speed_mps:=0.3')
    procs.append(steering)
    odom_pub = probe.publisher(Odometry, 'odom')
    client = ActionClient(probe.node, FollowPath, 'follow_path')

    def odometry():
        msg = Odometry()
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        msg.header.stamp = probe.node.get_clock().now().to_msg()
        msg.pose.pose.orientation.w = 1.0
        odom_pub.publish(msg)
    probe.spin_until(lambda: (odometry(), client.server_is_ready())[1], 60.0, 'the follow_path server')
    goal = FollowPath.Goal(path=untimed_path([(0.05 * k, 0.0) for k in range(POSES)]),
                           controller_id='FollowPath')
    samples = []      # (seconds into the storm, goals sent, RSS MB)
    start, sent = time.monotonic(), 0
    # GOALS_PER_S, not as fast as it can: the suite's other worker times a graph.
    while time.monotonic() - start < RESULT_RETENTION_S + 8.0:
        future = client.send_goal_async(goal)
        probe.spin_until(future.done, 10.0, 'a goal to be answered')
        assert future.result().accepted
        sent += 1
        due = start + sent / GOALS_PER_S
        while time.monotonic() < due:
            odometry()
            probe.spin_for(0.05)
        now = time.monotonic()
        if not samples or now - start - samples[-1][0] >= 1.0:
            samples.append((now - start, sent, rss_mb(steering.pid)))
    for t, n, mb in samples:
        print(f'{t:5.1f} s {n:6d} goals {mb:7.1f} MB')
    # Once past the retention, the first 10 s of goals have been let go: from
    # then on the memory holds steady while as many goals again came.
    level = [mb for t, _, mb in samples if t >= RESULT_RETENTION_S + 2.0]
    at_retention = next(n for t, n, _ in samples if t >= RESULT_RETENTION_S + 2.0)
    # Enough goals after it to show the level (a loaded machine sends fewer than GOALS_PER_S).
    assert sent >= at_retention + 5, f'only {sent - at_retention} goals after the retention'
    assert max(level) - level[0] <= max(20.0, 0.25 * level[0]), \
        f'memory grew {level[0]:.0f} -> {max(level):.0f} MB after {RESULT_RETENTION_S:g} s of storm'
    assert steering.proc.poll() is None, steering.output()
