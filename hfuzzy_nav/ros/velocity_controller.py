"""velocity_controller: the PFLC and PFAC (or, with a baseline preset's
`velocity_loops.type: pi`, PI wheel loops). cmd_vel (Twist, or TwistStamped
by parameter) and the wheel speeds of joint_states to wheel_voltages
(std_msgs/Float64MultiArray [left_V, right_V]), one output per encoder
reading. 0 V when cmd_vel is stale or the encoders stop."""
import time

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hfuzzy_nav.core.dead_reckoning import WheelRates, body_velocity
from hfuzzy_nav.ros.common import HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import stamp_to_s
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import accept, declare_robot
from hfuzzy_nav.ros.preset_parameters import PresetParameters
from hfuzzy_nav.ros.qos import CONTROL_QOS


class VelocityControllerNode(HfuzzyNode):
    entry = node('velocity_controller')

    def __init__(self):
        super().__init__()
        self.robot, robot_params = declare_robot(self, self.entry.robot_keys)
        self.presets = PresetParameters(self, self.entry.preset_sections)
        self.params = dict(self.entry.schema.by_name, **robot_params)
        self.controller = self.make_controller(self.presets.preset)
        self.command = (0.0, 0.0)
        self.command_time_s = None       # node clock (sim time when used)
        self.encoder_wall_s = None       # steady clock
        self.rates = WheelRates()        # for joint_states without a velocity field
        self.zeroed = False
        self.pub = self.create_publisher(Float64MultiArray, 'wheel_voltages', CONTROL_QOS)
        if self.p['cmd_vel_stamped']:
            self.create_subscription(TwistStamped, 'cmd_vel', lambda m: self.on_cmd(m.twist), CONTROL_QOS)
        else:
            self.create_subscription(Twist, 'cmd_vel', self.on_cmd, CONTROL_QOS)
        self.create_subscription(JointState, 'joint_states', self.on_joints, CONTROL_QOS)
        self.create_timer(0.05, self.on_watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self.on_parameters)

    def make_controller(self, preset):
        r = self.robot
        return preset.make_velocity_controller(r['supply_voltage_V'], r['wheel_radius_m'],
                                               r['half_track_m'])

    def on_parameters(self, params):
        updates, preset, reason = self.presets.check_parameters(self.params, params)
        if reason:
            return accept(False, reason)
        self.p.update({k: v for k, v in updates.items() if k in self.p})
        if preset is not None:
            old, self.controller = self.controller, self.make_controller(preset)
            if type(old) is type(self.controller):  # a retune keeps the loops' memory: no bump
                self.controller.restore(old.memory())
        return accept()

    def now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def on_cmd(self, twist):
        if not (within(self.p['max_speed_mps'], twist.linear.x)
                and within(self.p['max_rate_radps'], twist.angular.z)):
            self.drop('cmd_vel', f'not finite or beyond max_speed_mps/max_rate_radps '
                                 f'({twist.linear.x:.3g} m/s, {twist.angular.z:.3g} rad/s)')
            return
        self.command = (twist.linear.x, twist.angular.z)
        self.command_time_s = self.now_s()

    def wheel_speeds(self, msg):
        i, j = msg.name.index(self.p['left_joint']), msg.name.index(self.p['right_joint'])
        if len(msg.velocity) > max(i, j):
            return msg.velocity[i], msg.velocity[j]
        return self.rates.update_stamped(stamp_to_s(msg.header.stamp), msg.position[i],
                                         msg.position[j])

    def on_joints(self, msg):
        try:
            speeds = self.wheel_speeds(msg)
        except (ValueError, IndexError):
            self.get_logger().warning('joint_states without both wheels', throttle_duration_sec=1.0)
            return
        if speeds is None:
            return
        if not within(self.p['max_wheel_speed_radps'], *speeds):
            self.drop('joint_states', 'wheel speed not finite or beyond max_wheel_speed_radps')
            return
        self.encoder_wall_s = time.monotonic()
        stale = (self.command_time_s is None
                 or self.now_s() - self.command_time_s > self.p['cmd_vel_timeout_s'])
        if stale:
            self.publish_zero()
            return
        v, w = body_velocity(speeds[0], speeds[1], self.robot['wheel_radius_m'],
                             self.robot['half_track_m'])
        left_V, right_V = self.controller.step(self.command[0], self.command[1], v, w)
        self.zeroed = False
        self.publish(left_V, right_V)

    def on_watchdog(self):
        if self.encoder_wall_s is None or time.monotonic() - self.encoder_wall_s > self.p['encoder_timeout_s']:
            if self.encoder_wall_s is not None and not self.zeroed:
                self.get_logger().warning('encoders stale: wheels at 0 V')
            self.publish_zero()

    def publish_zero(self):
        if not self.zeroed:
            self.controller.reset()  # no integral or error history across a stop
        self.zeroed = True
        self.publish(0.0, 0.0)

    def publish(self, left_V, right_V):
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label='left_V,right_V', size=2, stride=2)]
        msg.data = [float(left_V), float(right_V)]
        self.pub.publish(msg)


def main(args=None):
    return run(VelocityControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
