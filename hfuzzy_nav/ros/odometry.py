"""odometry: wheel encoders (joint_states) to nav_msgs/Odometry on `odom` by
dead reckoning (eqs 21-23), corrected by `pose_correction` when it comes.
The integration (`odometry.integration`) is the preset's."""
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from hfuzzy_nav.core.dead_reckoning import DeadReckoning, EncoderGate
from hfuzzy_nav.ros.common import HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import MAX_COORDINATE_M, odometry_msg, planar_pose, stamp_to_s
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import accept, check_updates, declare_robot
from hfuzzy_nav.ros.preset_parameters import PresetParameters
from hfuzzy_nav.ros.qos import CONTROL_QOS


class OdometryNode(HfuzzyNode):
    entry = node('odometry')

    def __init__(self):
        super().__init__()
        p = self.p
        robot, robot_params = declare_robot(self, self.entry.robot_keys)
        presets = PresetParameters(self, self.entry.preset_sections)
        preset = presets.preset
        self.params = dict(self.entry.schema.by_name, **robot_params, **presets.params)
        self.dead_reckoning = DeadReckoning(robot['wheel_radius_m'], robot['half_track_m'],
                                            preset.odometry_integration, p['initial_x_m'],
                                            p['initial_y_m'], p['initial_theta_rad'])
        self.gate = EncoderGate(p['max_wheel_speed_radps'], p['max_gap_s'], p['restart_after'])
        self.pub = self.create_publisher(Odometry, 'odom', CONTROL_QOS)
        self.create_subscription(JointState, 'joint_states', self.on_joints, CONTROL_QOS)
        self.create_subscription(PoseWithCovarianceStamped, 'pose_correction', self.on_correction,
                                 CONTROL_QOS)
        self.add_on_set_parameters_callback(self.on_parameters)

    def on_parameters(self, params):
        updates, reason = check_updates(self.params, params)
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
        now = self.get_clock().now().nanoseconds * 1e-9
        verdict, dt, reason = self.gate.check(stamp_to_s(msg.header.stamp), left, right,
                                              now if now > 0.0 else None)
        if verdict == EncoderGate.SKIP:
            self.drop('joint_states', reason)
            return
        dr = self.dead_reckoning
        if verdict == EncoderGate.RESTART:
            if reason:
                self.get_logger().warning(f'encoders: restarting the integration ({reason})')
            dr.rates.reset()
        v, w = dr.update(left, right, dt)
        self.pub.publish(odometry_msg(msg.header.stamp, self.p['frame_id'], self.p['child_frame_id'],
                                      dr.x_m, dr.y_m, dr.theta_rad, v, w,
                                      self.p['pose_variance'], self.p['twist_variance']))

    def on_correction(self, msg):
        pose = planar_pose(msg.pose.pose)
        if pose is None or not within(MAX_COORDINATE_M, *pose[:2]):
            self.drop('pose_correction', 'not finite or beyond 1e6 m')
            return
        self.dead_reckoning.correct(*pose, self.p['correction_gain'])


def main(args=None):
    return run(OdometryNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
