"""odometry: wheel encoders (joint_states) to nav_msgs/Odometry on `odom` by
dead reckoning (eqs 21-23), and the same pose as odom -> base_link on /tf.
The integration (`odometry.integration`) is the preset's.

A `pose_correction` (the paper's environmental sensors) never makes odom
jump (REP-105): it is a pose in `map_frame_id`, and moves the map -> odom
transform, broadcast with every odom message from the first fix on.

After a gap in the readings (a stalled driver, or this node stopped) the
travel across it is integrated as one exact arc from the absolute encoder
angles, and the gap is reported on /diagnostics (EncoderGate)."""
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from hfuzzy_nav.core.clock_watch import BACK, FORWARD, ClockWatch
from hfuzzy_nav.core.dead_reckoning import DeadReckoning, EncoderGate
from hfuzzy_nav.core.frames import IDENTITY, corrected_map_to_odom
from hfuzzy_nav.ros.common import CLOCK_STALL_S, HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import MAX_COORDINATE_M, odometry_msg, planar_pose, stamp_to_s
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import StartupError, accept, check_updates, declare_robot
from hfuzzy_nav.ros.preset_parameters import PresetParameters
from hfuzzy_nav.ros.qos import CONTROL_QOS, ENCODER_INTEGRATION_QOS, TF_QOS
from hfuzzy_nav.ros.transforms import TFMessage, transform_stamped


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
        self.gate = self.new_gate()
        self.clock_watch = ClockWatch(CLOCK_STALL_S)
        self.map_to_odom = None          # (x, y, theta) once a fix came
        self.last_stamp_s = None
        self.received_s = None           # steady clock
        self.gaps = []                   # lengths of the gaps bridged since the last report
        self.published = 0
        self.pub = self.create_publisher(Odometry, 'odom', CONTROL_QOS)
        self.tf_pub = None
        if p['publish_tf']:
            if TFMessage is None:
                raise StartupError('publish_tf: tf2_msgs is not installed (scripts/setup-venv '
                                   'builds it; on ROS, install ros-jazzy-tf2-msgs)')
            self.tf_pub = self.create_publisher(TFMessage, '/tf', TF_QOS)
        self.watch_input(JointState, 'joint_states', self.on_joints, ENCODER_INTEGRATION_QOS,
                         stops=False)
        self.create_subscription(PoseWithCovarianceStamped, 'pose_correction', self.on_correction,
                                 CONTROL_QOS)
        self.add_on_set_parameters_callback(self.on_parameters)

    def new_gate(self):
        p = self.p
        return EncoderGate(p['max_wheel_speed_radps'], p['max_gap_s'], p['restart_after'])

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
        received = time.monotonic()
        event = self.clock_watch.sample(now, received)
        if event in (BACK, FORWARD):
            # Readings stamped on the old clock would be skipped as out of order,
            # one after the other: start again from the next, the pose kept.
            self.get_logger().warning(f'the clock jumped {event}: the integration goes on from '
                                      'the next reading')
            self.gate = self.new_gate()
        verdict, dt, reason = self.gate.check(stamp_to_s(msg.header.stamp), left, right,
                                              now if now > 0.0 else None)
        if verdict == EncoderGate.SKIP:
            self.drop('joint_states', reason)
            return
        self.received_s = received
        dr = self.dead_reckoning
        if verdict == EncoderGate.RESTART:
            if reason:
                self.get_logger().warning(f'encoders: restarting the integration ({reason})')
            dr.rates.reset()
        elif verdict == EncoderGate.BRIDGE:
            self.gaps.append(dt)
            self.get_logger().warning(f'encoders: {reason} (the travel across it as one arc)')
        v, w = dr.update(left, right, dt, True if self.gate.as_arc(verdict, dt) else None)
        stamp = msg.header.stamp
        self.last_stamp_s = stamp_to_s(stamp)
        self.published += 1
        odom_frame, base_frame = self.p['frame_id'], self.p['child_frame_id']
        self.pub.publish(odometry_msg(stamp, odom_frame, base_frame, dr.x_m, dr.y_m,
                                      dr.theta_rad, v, w, self.p['pose_variance'],
                                      self.p['twist_variance']))
        if self.tf_pub is not None:
            transforms = [transform_stamped(stamp, odom_frame, base_frame, dr.x_m, dr.y_m,
                                            dr.theta_rad)]
            if self.map_to_odom is not None:
                transforms.append(transform_stamped(stamp, self.p['map_frame_id'], odom_frame,
                                                    *self.map_to_odom))
            self.tf_pub.publish(TFMessage(transforms=transforms))

    def on_correction(self, msg):
        pose = planar_pose(msg.pose.pose)
        if pose is None or not within(MAX_COORDINATE_M, *pose[:2]):
            self.drop('pose_correction', 'not finite or beyond 1e6 m')
            return
        frame = msg.header.frame_id or self.p['map_frame_id']
        if frame != self.p['map_frame_id']:
            self.drop('pose_correction', f"frame {frame!r} is not map_frame_id "
                                         f"{self.p['map_frame_id']!r}")
            return
        dr = self.dead_reckoning
        self.map_to_odom = corrected_map_to_odom(self.map_to_odom or IDENTITY,
                                                 (dr.x_m, dr.y_m, dr.theta_rad), pose,
                                                 self.p['correction_gain'])
        self.get_logger().info('pose_correction: %s -> %s now (%.3f, %.3f, %.3f)'
                               % (self.p['map_frame_id'], self.p['frame_id'], *self.map_to_odom),
                               throttle_duration_sec=1.0)

    def diagnostic_values(self):
        now = self.get_clock().now().nanoseconds * 1e-9
        age = now - self.last_stamp_s if self.last_stamp_s is not None else None
        if age is not None and self.received_s is not None:   # a stopped ROS clock must not hide silence
            age = max(age, time.monotonic() - self.received_s)
        count, self.published = self.published, 0
        gaps, self.gaps = self.gaps, []
        values = {'odom rate Hz': count, 'joint_states age s':
                  'never' if age is None else f'{age:.3f}',
                  'map -> odom': 'none yet' if self.map_to_odom is None
                  else '%.3f %.3f %.3f' % self.map_to_odom}
        if gaps:
            values['gaps bridged s'] = ' '.join(f'{g:.3f}' for g in gaps)
        if age is None:
            return DiagnosticStatus.WARN, 'no joint_states yet', values
        if age > self.p['max_gap_s']:
            return DiagnosticStatus.ERROR, f'joint_states stale for {age:.1f} s', values
        if gaps:
            return DiagnosticStatus.WARN, (f'bridged a gap of {max(gaps):.1f} s in the '
                                           'encoder readings'), values
        return DiagnosticStatus.OK, 'running', values


def main(args=None):
    return run(OdometryNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
