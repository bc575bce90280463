"""odometry over DDS: encoders to nav_msgs/Odometry and /tf, corrections as
map -> odom, NaN drops."""
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from hfuzzy_nav.core.frames import compose
from hfuzzy_nav.ros.conversions import quaternion_to_yaw, s_to_stamp, yaw_to_quaternion
from hfuzzy_nav.ros.qos import TF_QOS
from hfuzzy_nav.ros.transforms import TFMessage
from ros_harness import NodeProc


def joints(t, left, right):
    msg = JointState()
    msg.header.stamp = s_to_stamp(t)
    msg.name = ['left_wheel_joint', 'right_wheel_joint']
    msg.position = [left, right]
    return msg


@pytest.fixture
def odometry(probe, procs):
    procs.append(NodeProc('hfuzzy_nav.ros.odometry', '-p', 'odometry.integration:=exact_arc',
                          '-p', 'frame_id:=odom', '-p', 'child_frame_id:=base_link'))
    out = probe.subscribe(Odometry, 'odom')
    pub = probe.publisher(JointState, 'joint_states')
    corr = probe.publisher(PoseWithCovarianceStamped, 'pose_correction')
    probe.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'odometry to subscribe')
    probe.spin_until(lambda: probe.node.count_subscribers('joint_states') > 0, 10.0, 'both sides')
    probe.spin_for(0.5)   # joint_states is subscribed best effort: nothing resent if sent early
    return out, pub, corr


def test_dead_reckons_a_straight_run_with_frames_twist_and_covariance(probe, odometry):
    out, pub, _ = odometry
    r = 0.125
    while not out:  # the first reading sets the reference angles (repeats are ignored)
        pub.publish(joints(100.0, 0.0, 0.0))
        probe.spin_for(0.05)
    for k in range(1, 101):  # 1 s at 4 rad/s on both wheels: 0.5 m
        pub.publish(joints(100.0 + 0.01 * k, 0.04 * k, 0.04 * k))
        probe.spin_for(0.005)
    probe.spin_until(lambda: out and out[-1].header.stamp.sec == 101, 10.0, 'odometry')
    last = out[-1]
    assert last.header.frame_id == 'odom' and last.child_frame_id == 'base_link'
    assert last.pose.pose.position.x == pytest.approx(4.0 * r, rel=1e-6)
    assert last.twist.twist.linear.x == pytest.approx(0.5, rel=1e-6)
    assert last.pose.covariance[0] > 0.0 and last.twist.covariance[35] > 0.0
    assert last.header.stamp.sec == 101


def test_tf_carries_odom_to_base_link_equal_to_odom_at_its_rate(probe, odometry):
    out, pub, _ = odometry
    tf = probe.subscribe(TFMessage, '/tf', TF_QOS)
    probe.spin_until(lambda: probe.node.count_publishers('/tf') > 0, 10.0, 'a /tf publisher')
    probe.spin_for(0.5)                  # the /tf subscription matched too
    for k in range(60):   # a curve: both wheels, unequal
        pub.publish(joints(10.0 + 0.01 * k, 0.05 * k, 0.03 * k))
        probe.spin_for(0.01)
    probe.spin_until(lambda: len(out) >= 59 and len(tf) >= 59, 10.0, 'odom and /tf')
    assert len(tf) == len(out)           # one transform per odom message
    for odom, msg in zip(out, tf):
        (t,) = msg.transforms
        assert t.header.frame_id == 'odom' and t.child_frame_id == 'base_link'
        assert t.header.stamp == odom.header.stamp
        p, q = odom.pose.pose.position, odom.pose.pose.orientation
        assert abs(t.transform.translation.x - p.x) <= 1e-9
        assert abs(t.transform.translation.y - p.y) <= 1e-9
        assert abs(t.transform.rotation.z - q.z) <= 1e-9 and abs(t.transform.rotation.w - q.w) <= 1e-9
    assert out[-1].pose.pose.position.y < -0.01   # it did turn (right: the left wheel is faster)


def test_a_pose_correction_moves_map_to_odom_and_odom_stays_continuous(probe, odometry):
    out, pub, corr = odometry
    tf = probe.subscribe(TFMessage, '/tf', TF_QOS)
    pub.publish(joints(1.0, 0.0, 0.0))
    pub.publish(joints(1.01, 0.04, 0.04))
    probe.spin_until(lambda: len(out) >= 2, 10.0, 'odometry')
    before = out[-1].pose.pose.position.x
    fix = PoseWithCovarianceStamped()
    fix.header.frame_id = 'map'
    fix.pose.pose.position.x, fix.pose.pose.position.y = 3.0, -1.0
    fix.pose.pose.orientation = yaw_to_quaternion(0.5)
    probe.spin_until(lambda: corr.get_subscription_count() > 0, 10.0, 'pose_correction subscriber')
    corr.publish(fix)
    probe.spin_for(0.2)
    pub.publish(joints(1.02, 0.04, 0.04))          # standing still
    probe.spin_until(lambda: any(len(m.transforms) == 2 for m in tf), 10.0, 'map -> odom')
    assert out[-1].pose.pose.position.x == pytest.approx(before)   # odom did not jump
    map_odom = [t for m in tf for t in m.transforms if t.header.frame_id == 'map'][-1]
    assert map_odom.child_frame_id == 'odom'
    mo = (map_odom.transform.translation.x, map_odom.transform.translation.y,
          quaternion_to_yaw(map_odom.transform.rotation))
    odom = (before, 0.0, 0.0)
    assert compose(mo, odom) == pytest.approx((3.0, -1.0, 0.5))   # map pose = the fix
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    wrong = PoseWithCovarianceStamped()
    wrong.header.frame_id = 'odom'      # a fix in odom would make odom jump: refused
    corr.publish(wrong)
    probe.spin_until(lambda: any(v.key == 'dropped pose_correction' for d in diagnostics
                                 for st in d.status for v in st.values), 5.0, 'the drop reported')


def test_nan_encoder_readings_are_dropped(probe, odometry):
    out, pub, _ = odometry
    pub.publish(joints(1.0, 0.0, 0.0))
    pub.publish(joints(1.01, math.nan, 0.04))
    pub.publish(joints(1.02, 0.08, 0.08))
    probe.spin_until(lambda: len(out) >= 2, 10.0, 'odometry')
    probe.spin_for(0.2)
    assert all(math.isfinite(m.pose.pose.position.x) for m in out)
    assert len(out) == 2  # the NaN reading produced nothing


@pytest.mark.parametrize('preset, integration', [('paper', 'euler'), ('enhanced', 'exact_arc')])
def test_the_integration_is_the_presets(probe, procs, preset, integration):
    procs.append(NodeProc('hfuzzy_nav.ros.odometry', '-p', f'controller:={preset}'))
    got = probe.get_parameters('odometry', 'odometry.integration', 'wheel_radius_m')
    assert got == {'odometry.integration': integration, 'wheel_radius_m': 0.125}
