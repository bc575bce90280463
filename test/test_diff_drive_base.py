"""fuzzy_steering alone on a stand-in for a Jazzy diff_drive_controller base
(TwistStamped in, best-effort odom out, a first-order lag between): it
follows a volatile, untimed path as a planner would publish it."""
import numpy as np
from nav_msgs.msg import Odometry, Path
from rclpy.qos import qos_profile_sensor_data

from hfuzzy_nav.ros.qos import PATH_QOS
from ros_harness import ROOT, NodeProc
from untimed_paths import cross_track_m, s_curve_points, untimed_path

BASE = str(ROOT / 'test' / 'stand_ins' / 'diff_drive_base.py')


def test_steering_alone_follows_an_untimed_volatile_path_on_a_twist_stamped_base(probe, procs):
    procs.append(NodeProc(BASE, '-p', 'lag_s:=0.1'))
    procs.append(NodeProc('hfuzzy_nav.ros.fuzzy_steering', '-p', 'controller:=enhanced',
                          '-p', 'cmd_vel_stamped:=true', '-p', 'max_speed_mps:=0.5',
                          '-p', 'max_accel_mps2:=0.5', '-p', 'max_lateral_accel_mps2:=0.5'))
    odom = probe.subscribe(Odometry, 'odom', qos_profile_sensor_data)
    path = probe.publisher(Path, 'reference_path', PATH_QOS)
    probe.spin_until(lambda: path.get_subscription_count() > 0 and odom, 30.0,
                     'the base and the steering')
    probe.spin_for(0.5)
    points = s_curve_points()
    path.publish(untimed_path(points))
    end = np.array(points[-1])

    def arrived():
        p = odom[-1].pose.pose.position
        return np.hypot(p.x - end[0], p.y - end[1]) < 0.1 and abs(odom[-1].twist.twist.linear.x) < 0.01

    probe.spin_until(arrived, 40.0, 'the robot at the end of the path, stopped')
    xs = [m.pose.pose.position.x for m in odom]
    ys = [m.pose.pose.position.y for m in odom]
    errors = cross_track_m(points, xs, ys)
    assert errors.max() <= 0.05, f'cross-track error up to {errors.max():.3f} m'
    print(f'\nstand-in base: cross-track max {errors.max() * 1e3:.1f} mm, '
          f'{np.hypot(xs[-1] - end[0], ys[-1] - end[1]) * 1e3:.0f} mm from the end')
    assert max(m.twist.twist.linear.x for m in odom) <= 0.5 + 1e-6
    assert np.hypot(xs[-1] - end[0], ys[-1] - end[1]) <= 0.1     # stopped at the end
