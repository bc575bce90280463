"""velocity_controller: the PFLC and PFAC (or, with a baseline preset's
`velocity_loops.type: pi`, PI wheel loops). cmd_vel (Twist, or TwistStamped
by parameter) and the wheel speeds of joint_states to wheel_voltages
(std_msgs/Float64MultiArray [left_V, right_V]), one output per encoder
reading. 0 V when cmd_vel is stale or the encoders stop."""
import time

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..odometry import body_velocity
from ..params import ParamSpec
from ..ros_conversions import stamp_to_s
from .common import CONTROL_QOS, accept, declare, finite, run, warn_dropped
from .preset_params import PresetParams
from .robot_params import robot_specs

SPECS = [
    ParamSpec('cmd_vel_stamped', False, 'subscribe to geometry_msgs/TwistStamped instead of Twist',
              read_only=True),
    ParamSpec('cmd_vel_timeout_s', 0.5, 'older commands are stale: wheels get 0 V, s',
              low=0.01, high=60.0),
    ParamSpec('encoder_timeout_s', 0.1, 'no joint_states for this long (wall clock): 0 V, s',
              low=0.01, high=60.0),
    ParamSpec('left_joint', 'left_wheel_joint', 'JointState name of the left wheel', read_only=True),
    ParamSpec('right_joint', 'right_wheel_joint', 'JointState name of the right wheel',
              read_only=True),
]


class VelocityControllerNode(Node):
    node_name = 'velocity_controller'

    def __init__(self):
        super().__init__(self.node_name)
        robot = robot_specs('wheel_radius_m', 'half_track_m', 'supply_voltage_V')
        self.p = declare(self, SPECS + robot)
        self.preset_params = PresetParams(self, ('sample_time_s', 'velocity_loops'))
        self.specs = {s.name: s for s in SPECS + robot}
        self.specs.update(self.preset_params.by_name)
        self.controller = self.make_controller(self.preset_params.preset)
        self.command = (0.0, 0.0)
        self.command_time_s = None       # node clock (sim time when used)
        self.encoder_wall_s = None       # steady clock
        self.last_positions = None       # (t, left, right) for speeds without a velocity field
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
        return preset.make_velocity_controller(self.p['supply_voltage_V'], self.p['wheel_radius_m'],
                                               self.p['half_track_m'])

    def on_parameters(self, params):
        updates, preset, reason = self.preset_params.check_parameters(self.specs, params)
        if reason:
            return accept(False, reason)
        self.p.update({k: v for k, v in updates.items() if k in self.p})
        if preset is not None or 'supply_voltage_V' in updates:
            old = self.controller
            self.controller = self.make_controller(self.preset_params.preset)
            _carry_state(old, self.controller)
        return accept()

    def now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def on_cmd(self, twist):
        if not finite(twist.linear.x, twist.angular.z):
            warn_dropped(self, 'cmd_vel')
            return
        self.command = (twist.linear.x, twist.angular.z)
        self.command_time_s = self.now_s()

    def wheel_speeds(self, msg):
        i, j = msg.name.index(self.p['left_joint']), msg.name.index(self.p['right_joint'])
        if len(msg.velocity) > max(i, j):
            return msg.velocity[i], msg.velocity[j]
        t = stamp_to_s(msg.header.stamp)
        left, right = msg.position[i], msg.position[j]
        prev, self.last_positions = self.last_positions, (t, left, right)
        if prev is None or t <= prev[0]:
            return None
        return (left - prev[1]) / (t - prev[0]), (right - prev[2]) / (t - prev[0])

    def on_joints(self, msg):
        try:
            speeds = self.wheel_speeds(msg)
        except (ValueError, IndexError):
            self.get_logger().warning('joint_states without both wheels', throttle_duration_sec=1.0)
            return
        if speeds is None:
            return
        if not finite(*speeds):
            warn_dropped(self, 'joint_states')
            return
        self.encoder_wall_s = time.monotonic()
        stale = (self.command_time_s is None
                 or self.now_s() - self.command_time_s > self.p['cmd_vel_timeout_s'])
        if stale:
            self.publish_zero()
            return
        v, w = body_velocity(speeds[0], speeds[1], self.p['wheel_radius_m'], self.p['half_track_m'])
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


def _carry_state(old, new):
    """A retune keeps the loops' memory (error history, integrals): no bump."""
    if hasattr(old, 'linear') and hasattr(new, 'linear'):
        for new_loop, old_loop in ((new.linear, old.linear), (new.angular, old.angular)):
            new_loop.prev_error, new_loop.integral_V = old_loop.prev_error, old_loop.integral_V
    elif hasattr(old, 'integral_V') and hasattr(new, 'integral_V'):
        new.integral_V = list(old.integral_V)


def main(args=None):
    return run(VelocityControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
