"""fuzzy_steering: reference_path + odom to cmd_vel (position mode), or
cmd_vel_in relayed to cmd_vel (velocity mode). `mode` switches live. The
steering law is the preset's `steering.algorithm`: the paper's fuzzy
steering, or a baseline (kanayama, pure_pursuit) for comparison.

A command is computed for each odometry message (at most one per
sample_time_s of its stamps), for the reference at the odometry's stamp: the
loop runs at the encoders' pace with no timer jitter, and stops commanding
when odometry stops (the velocity controller then times out to 0 V)."""
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry, Path

from hfuzzy_nav.ros.common import HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import MAX_COORDINATE_M, path_to_reference, planar_pose, stamp_to_s
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import accept
from hfuzzy_nav.ros.preset_parameters import PresetParameters
from hfuzzy_nav.ros.qos import CONTROL_QOS, LATCHED_QOS

IDLE_ZERO_COMMANDS = 5  # zero Twists sent when a path ends, before going silent


class FuzzySteeringNode(HfuzzyNode):
    entry = node('fuzzy_steering')

    def __init__(self):
        super().__init__()
        self.presets = PresetParameters(self, self.entry.preset_sections)
        self.steering = self.presets.preset.make_steering()
        self.reference = None      # SampledReference, times relative to start_s
        self.start_s = 0.0
        self.pose = None           # (x, y, theta) from odom
        self.zeros_left = 0
        self.last_command_s = None
        self.pub = self.create_publisher(Twist, 'cmd_vel', CONTROL_QOS)
        self.create_subscription(Path, 'reference_path', self.on_path, LATCHED_QOS)
        self.create_subscription(Odometry, 'odom', self.on_odom, CONTROL_QOS)
        self.create_subscription(Twist, 'cmd_vel_in', self.on_cmd_in, CONTROL_QOS)
        self.add_on_set_parameters_callback(self.on_parameters)

    @property
    def tracking(self):
        return self.reference is not None

    def on_parameters(self, params):
        updates, preset, reason = self.presets.check_parameters(self.entry.schema.by_name, params)
        if reason:
            return accept(False, reason)
        if preset is not None:
            self.steering = preset.make_steering()
            if self.reference is not None:
                self.steering.set_reference(self.reference)
        if updates.get('mode', self.p['mode']) != self.p['mode']:
            self.get_logger().info(f"mode: {self.p['mode']} -> {updates['mode']}")
            self.zeros_left = IDLE_ZERO_COMMANDS  # stop what the old mode commanded
        self.p.update({k: v for k, v in updates.items() if k in self.p})
        return accept()

    def on_path(self, msg):
        if not msg.poses:
            if self.tracking:
                self.get_logger().info('reference path cancelled')
                self.finish()
            return
        try:
            if msg.header.frame_id != self.p['frame_id']:
                raise ValueError(f"frame {msg.header.frame_id!r} is not the odometry frame "
                                 f"{self.p['frame_id']!r} (no transform is applied)")
            reference, start_s = path_to_reference(msg)
        except ValueError as exc:
            self.get_logger().error(f'reference path refused: {exc}')
            self.drop('reference_path', str(exc))
            return
        self.steering.set_reference(reference)
        self.reference, self.start_s = reference, start_s
        self.get_logger().info(f'tracking a path of {len(msg.poses)} poses over '
                               f'{self.reference.end_time_s:.1f} s')

    def on_odom(self, msg):
        pose = planar_pose(msg.pose.pose)
        if pose is None or not within(MAX_COORDINATE_M, *pose[:2]):
            self.drop('odom', 'pose not finite or beyond 1e6 m')
            return
        if msg.header.frame_id and msg.header.frame_id != self.p['frame_id']:
            self.drop('odom', f"frame {msg.header.frame_id!r} is not {self.p['frame_id']!r}")
            return
        self.pose = pose
        t = stamp_to_s(msg.header.stamp)
        min_gap = 0.5 * self.presets.preset.sample_time_s
        if self.last_command_s is not None and 0.0 <= t - self.last_command_s < min_gap:
            return
        self.last_command_s = t
        self.on_tick(t)

    def on_cmd_in(self, msg):
        if self.p['mode'] != 'velocity':
            return
        if not (within(self.p['max_speed_mps'], msg.linear.x)
                and within(self.p['max_rate_radps'], msg.angular.z)):
            self.drop('cmd_vel_in', 'not finite or beyond max_speed_mps/max_rate_radps')
            return
        self.pub.publish(msg)

    def finish(self):
        self.reference = None
        self.zeros_left = IDLE_ZERO_COMMANDS

    def on_tick(self, stamp_s):
        if self.zeros_left:
            self.zeros_left -= 1
            self.pub.publish(Twist())
            return
        if self.p['mode'] != 'position' or not self.tracking:
            return
        t = stamp_s - self.start_s
        if t > self.reference.end_time_s + self.p['done_after_s']:
            self.get_logger().info('reference path done')
            self.finish()
            return
        rx, ry, rth, rv, rw = self.reference.at(t)
        v, w = self.steering.command(*self.pose, rx, ry, rth, rv, rw)
        vmax, wmax = self.p['max_speed_mps'], self.p['max_rate_radps']
        cmd = Twist()
        cmd.linear.x = float(min(vmax, max(-vmax, v)))
        cmd.angular.z = float(min(wmax, max(-wmax, w)))
        self.pub.publish(cmd)


def main(args=None):
    return run(FuzzySteeringNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
