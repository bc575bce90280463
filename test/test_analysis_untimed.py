"""analyze on a run driven by an untimed path: it compares against
fuzzy_steering's followed_path (the path with its time law), reads
TwistStamped commands, and refuses a bag that has only the untimed path."""
import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import serialize_message

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.core.path_timing import SpeedLimits, timed_reference
from hfuzzy_nav.ros.conversions import odometry_msg, reference_to_path, s_to_stamp
from hfuzzy_nav.reports.analysis import analyze
from hfuzzy_nav.bags.bag import BagWriter
from untimed_paths import untimed_path

START_S = 100.0


def write_run(path, followed=True):
    points = [(0.05 * k, 0.02 * k * k * 0.05) for k in range(41)]
    reference = timed_reference(*np.array(points).T, SpeedLimits(0.5, 0.5, 0.5))
    w = BagWriter(path)
    topics = {name: w.add_topic(name, kind) for name, kind in (
        ('/reference_path', 'nav_msgs/msg/Path'), ('/followed_path', 'nav_msgs/msg/Path'),
        ('/ground_truth/odom', 'nav_msgs/msg/Odometry'), ('/cmd_vel', 'geometry_msgs/msg/TwistStamped'))}
    ns = int(START_S * 1e9)
    w.write(topics['/reference_path'], ns, serialize_message(untimed_path(points)))
    if followed:
        w.write(topics['/followed_path'], ns, serialize_message(reference_to_path(reference, START_S)))
    for t in np.arange(0.0, reference.end_time_s, 0.01):
        x, y, th, v, om = reference.at(t)
        stamp_ns = ns + int(round(t * 1e9))
        w.write(topics['/ground_truth/odom'], stamp_ns, serialize_message(
            odometry_msg(s_to_stamp(START_S + t), 'odom', 'base_link', x, y, th, v, om,
                         [0.0] * 6, [0.0] * 6)))
        cmd = TwistStamped()
        cmd.twist.linear.x, cmd.twist.angular.z = v, om
        w.write(topics['/cmd_vel'], stamp_ns, serialize_message(cmd))
    w.close()
    return reference


def test_a_run_on_an_untimed_path_is_compared_with_the_followed_path(tmp_path):
    reference = write_run(tmp_path / 'run')
    metrics, run = analyze(tmp_path / 'run')
    assert metrics['max_position_error_m'] < 1e-3      # the robot was exactly on it
    assert run.reference.end_time_s == pytest.approx(reference.end_time_s, abs=1e-6)
    assert run.cmd.shape[0] > 100 and run.cmd[:, 1].max() == pytest.approx(reference.v.max(), rel=1e-6)


def test_only_an_untimed_path_is_refused_with_the_reason(tmp_path):
    write_run(tmp_path / 'run', followed=False)
    with pytest.raises(HfuzzyError, match='untimed'):
        analyze(tmp_path / 'run')
