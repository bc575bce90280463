"""odometry: wheel encoders (joint_states) to nav_msgs/Odometry on `odom` by
dead reckoning (eqs 21-23), corrected by `pose_correction` when it comes."""
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..odometry import INTEGRATIONS, DeadReckoning
from ..params import ParamSpec
from ..ros_conversions import odometry_msg, planar_pose, stamp_to_s
from .common import CONTROL_QOS, accept, check_updates, declare, finite, run, warn_dropped
from .robot_params import robot_specs

SPECS = [
    ParamSpec('frame_id', 'odom', 'frame of the odometry pose (REP-105)', read_only=True),
    ParamSpec('child_frame_id', 'base_link', 'frame of the robot body (REP-105)', read_only=True),
    ParamSpec('left_joint', 'left_wheel_joint', 'JointState name of the left wheel', read_only=True),
    ParamSpec('right_joint', 'right_wheel_joint', 'JointState name of the right wheel', read_only=True),
    ParamSpec('integration', 'euler', 'euler (eq 23) or exact_arc', choices=INTEGRATIONS,
              read_only=True),
    ParamSpec('initial_x_m', 0.0, 'start pose x in frame_id, m', read_only=True),
    ParamSpec('initial_y_m', 0.0, 'start pose y in frame_id, m', read_only=True),
    ParamSpec('initial_theta_rad', 0.0, 'start heading in frame_id, rad', read_only=True),
    ParamSpec('correction_gain', 1.0, 'weight of a pose_correction: 1 replaces the estimate',
              low=1e-3, high=1.0),
    ParamSpec('pose_variance', [1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-3],
              'diagonal of the pose covariance (x, y, z, roll, pitch, yaw)'),
    ParamSpec('twist_variance', [1e-3, 1e6, 1e6, 1e6, 1e6, 1e-3],
              'diagonal of the twist covariance (vx, vy, vz, wx, wy, wz)'),
]


class OdometryNode(Node):
    node_name = 'odometry'

    def __init__(self):
        super().__init__(self.node_name)
        specs = SPECS + robot_specs('wheel_radius_m', 'half_track_m')
        self.specs = {s.name: s for s in specs}
        p = self.p = declare(self, specs)
        self.dead_reckoning = DeadReckoning(p['wheel_radius_m'], p['half_track_m'], p['integration'],
                                            p['initial_x_m'], p['initial_y_m'], p['initial_theta_rad'])
        self.last_stamp_s = None
        self.pub = self.create_publisher(Odometry, 'odom', CONTROL_QOS)
        self.create_subscription(JointState, 'joint_states', self.on_joints, CONTROL_QOS)
        self.create_subscription(PoseWithCovarianceStamped, 'pose_correction', self.on_correction,
                                 CONTROL_QOS)
        self.add_on_set_parameters_callback(self.on_parameters)

    def on_parameters(self, params):
        updates, reason = check_updates(self.specs, params)
        if updates is None:
            return accept(False, reason)
        self.p.update(updates)
        return accept()

    def on_joints(self, msg):
        try:
            i, j = msg.name.index(self.p['left_joint']), msg.name.index(self.p['right_joint'])
            left, right = msg.position[i], msg.position[j]
        except (ValueError, IndexError):
            self.get_logger().warning('joint_states without both wheel positions',
                                      throttle_duration_sec=1.0)
            return
        if not finite(left, right):
            warn_dropped(self, 'joint_states')
            return
        t = stamp_to_s(msg.header.stamp)
        dt = 0.0 if self.last_stamp_s is None else t - self.last_stamp_s
        if self.last_stamp_s is not None and dt <= 0.0:
            return  # a repeated or out-of-order reading
        self.last_stamp_s = t
        dr = self.dead_reckoning
        v, w = dr.update(left, right, dt)
        self.pub.publish(odometry_msg(msg.header.stamp, self.p['frame_id'], self.p['child_frame_id'],
                                      dr.x_m, dr.y_m, dr.theta_rad, v, w,
                                      self.p['pose_variance'], self.p['twist_variance']))

    def on_correction(self, msg):
        pose = planar_pose(msg.pose.pose)
        if pose is None:
            warn_dropped(self, 'pose_correction')
            return
        self.dead_reckoning.correct(*pose, self.p['correction_gain'])


def main(args=None):
    return run(OdometryNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
