"""velocity_controller: the PFLC and PFAC (or, with a baseline preset's
`velocity_loops.type: pi`, PI wheel loops). cmd_vel (Twist, or TwistStamped
by parameter) and the wheel speeds of joint_states to wheel voltages, one
output per encoder reading, over the measured interval between readings.

Output `volts`: std_msgs/Float64MultiArray [left_V, right_V] on
wheel_voltages. Output `duty`: [left, right] in [-1, 1] on wheel_commands,
the volts divided by the bus voltage of battery_state (supply_voltage_V
without one): what a ros2_control forward command controller takes on
<controller>/commands. 0 V when cmd_vel is stale, when it is exactly zero
(stop_on_zero_command), when the encoders stop, and on deactivation.

Safe among other nodes and clocks: a second publisher on cmd_vel or
joint_states stops the wheels (ros.common watch_input); commands age by the
steady clock while the node's clock is stopped (sim time with its source
dead), and a jump of the clock drops the command (core.clock_watch)."""
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hfuzzy_nav.core.clock_watch import OK, STALLED, ClockWatch, InputAge
from hfuzzy_nav.core.dead_reckoning import WheelRates, body_velocity
from hfuzzy_nav.ros.common import CLOCK_STALL_S, HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import stamp_to_s
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import accept, declare_robot
from hfuzzy_nav.ros.preset_parameters import PresetParameters
from hfuzzy_nav.ros.qos import CONTROL_QOS, SENSOR_QOS

MAX_BUS_VOLTAGE_V = 1000.0
RATE_CHECK_READINGS = 50       # readings averaged before the encoder rate is judged
RATE_TOLERANCE = 0.2           # warn when the encoder period is 20 % off sample_time_s
RATE_CHECK_MAX_GAP_S = 1.0     # longer gaps are outages, left out of the rate check


class VelocityControllerNode(HfuzzyNode):
    entry = node('velocity_controller')
    managed_capable = True

    def __init__(self):
        super().__init__()
        self.robot, robot_params = declare_robot(self, self.entry.robot_keys)
        self.presets = PresetParameters(self, self.entry.preset_sections)
        self.params = dict(self.entry.schema.by_name, **robot_params)
        self.controller = self.make_controller(self.presets.preset)
        self.command = (0.0, 0.0)
        self.command_age = InputAge()
        self.clock_watch = ClockWatch(CLOCK_STALL_S)
        self.encoder_wall_s = None       # steady clock
        self.last_encoder_stamp_s = None
        self.periods = []                # the first readings' intervals, for the rate check
        self.rate_checked = False
        self.bus_V = None                # (volts, steady time) of the last battery_state
        self.rates = WheelRates()        # for joint_states without a velocity field
        self.zeroed = False
        self.stats = {'outputs': 0, 'saturated': 0, 'latency_s': 0.0}
        duty = self.p['output'] == 'duty'
        self.pub = self.create_publisher(Float64MultiArray,
                                         'wheel_commands' if duty else 'wheel_voltages', CONTROL_QOS)
        if duty:
            self.watch_input(BatteryState, 'battery_state', self.on_battery, SENSOR_QOS, stops=False)
        if self.p['cmd_vel_stamped']:
            self.watch_input(TwistStamped, 'cmd_vel', lambda m: self.on_cmd(m.twist, m.header.stamp),
                             CONTROL_QOS, stops=True)
        else:
            self.watch_input(Twist, 'cmd_vel', self.on_cmd, CONTROL_QOS, stops=True)
        self.watch_input(JointState, 'joint_states', self.on_joints, SENSOR_QOS, stops=True)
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

    def watch_clock(self):
        """Sample the clock watch; on a jump, stop and drop the command (it was
        timed on the old clock). Returns (ROS time, steady time)."""
        now, steady = self.now_s(), time.monotonic()
        event = self.clock_watch.sample(now, steady)
        if event not in (OK, STALLED):
            self.get_logger().warning(f'the clock jumped {event}: wheels at 0 V, the command '
                                      'dropped until a new one comes')
            self.command_age.forget()
            self.last_encoder_stamp_s = None
            self.rates.reset()
            if self.active:
                self.publish_zero()
        return now, steady

    def command_stale(self, now, steady):
        age = self.command_age.age_s(now, steady, self.clock_watch.stalled)
        return age is None or age > self.p['cmd_vel_timeout_s']

    def on_source_fault(self, topic):
        self.publish_zero()

    def on_cmd(self, twist, stamp=None):
        if not (within(self.p['max_speed_mps'], twist.linear.x)
                and within(self.p['max_rate_radps'], twist.angular.z)):
            self.drop('cmd_vel', f'not finite or beyond max_speed_mps/max_rate_radps '
                                 f'({twist.linear.x:.3g} m/s, {twist.angular.z:.3g} rad/s)')
            return
        self.command = (twist.linear.x, twist.angular.z)
        now, steady = self.watch_clock()
        stamped = stamp_to_s(stamp) if stamp is not None else 0.0
        # A stamped command is as old as its stamp (as diff_drive_controller times
        # it out); an unstamped one, or a stamp from the future, counts from now.
        sent = stamped if 0.0 < stamped <= now else now
        self.command_age.arrived(sent, steady - (now - sent))
        if self.active and self.command == (0.0, 0.0) and self.p['stop_on_zero_command']:
            self.publish_zero()     # at once, not at the next encoder reading

    def on_battery(self, msg):
        if not (1.0 <= msg.voltage <= MAX_BUS_VOLTAGE_V):   # NaN (unknown) fails too
            self.drop('battery_state', f'voltage {msg.voltage!r} not in [1, {MAX_BUS_VOLTAGE_V:g}] V')
            return
        self.bus_V = (msg.voltage, time.monotonic())

    def bus_voltage(self):
        if self.bus_V is not None and time.monotonic() - self.bus_V[1] <= self.p['battery_timeout_s']:
            return self.bus_V[0]
        return self.robot['supply_voltage_V']

    def wheel_speeds(self, msg, stamp_s):
        i, j = msg.name.index(self.p['left_joint']), msg.name.index(self.p['right_joint'])
        if len(msg.velocity) > max(i, j):
            return msg.velocity[i], msg.velocity[j]
        return self.rates.update_stamped(stamp_s, msg.position[i], msg.position[j])

    def interval(self, stamp_s):
        """The measured interval since the last reading (None for the first or
        an implausible one); warns once when the encoder rate is off."""
        last, self.last_encoder_stamp_s = self.last_encoder_stamp_s, stamp_s
        ts = self.presets.preset.sample_time_s
        if last is None or not 0.0 < stamp_s - last <= RATE_CHECK_MAX_GAP_S:
            return None
        dt = stamp_s - last
        if not self.rate_checked:
            self.periods.append(dt)
            if len(self.periods) >= RATE_CHECK_READINGS:
                self.rate_checked = True
                mean = sum(self.periods) / len(self.periods)
                if abs(mean - ts) > RATE_TOLERANCE * ts:
                    self.get_logger().warning(
                        f'encoders arrive every {mean * 1e3:.1f} ms, more than '
                        f'{RATE_TOLERANCE:.0%} off sample_time_s {ts * 1e3:.1f} ms: the loops use '
                        'the measured interval, but their gains were tuned for sample_time_s')
        return dt if dt <= 10.0 * ts else None   # a gap, not a rate: the step takes the nominal interval

    def on_joints(self, msg):
        if not self.active:
            return
        stamp_s = stamp_to_s(msg.header.stamp)
        try:
            speeds = self.wheel_speeds(msg, stamp_s)
        except (ValueError, IndexError):
            self.get_logger().warning('joint_states without both wheels', throttle_duration_sec=1.0)
            return
        if speeds is None:
            return
        if not within(self.p['max_wheel_speed_radps'], *speeds):
            self.drop('joint_states', 'wheel speed not finite or beyond max_wheel_speed_radps')
            return
        now, steady = self.watch_clock()
        self.encoder_wall_s = steady
        dt = self.interval(stamp_s)
        if (self.command_stale(now, steady) or self.source_faults(stopping_only=True)
                or (self.command == (0.0, 0.0) and self.p['stop_on_zero_command'])):
            self.publish_zero()
            return
        v, w = body_velocity(speeds[0], speeds[1], self.robot['wheel_radius_m'],
                             self.robot['half_track_m'])
        self.controller.supply_V = self.bus_voltage()    # saturation at what the bus gives
        left_V, right_V = self.controller.step(self.command[0], self.command[1], v, w, dt)
        self.zeroed = False
        self.stats['saturated'] += bool(self.controller.saturated)
        latency = self.now_s() - stamp_s
        if 0.0 <= latency < 10.0:
            self.stats['latency_s'] = max(self.stats['latency_s'], latency)
        self.publish(left_V, right_V)

    def on_watchdog(self):
        if not self.active:
            return
        now, steady = self.watch_clock()
        if self.clock_watch.stalled and self.command_stale(now, steady) and not self.zeroed:
            self.get_logger().warning('the clock stopped and cmd_vel is stale by the steady '
                                      'clock: wheels at 0 V')
            self.publish_zero()
        if self.encoder_wall_s is None or time.monotonic() - self.encoder_wall_s > self.p['encoder_timeout_s']:
            if self.encoder_wall_s is not None and not self.zeroed:
                self.get_logger().warning('encoders stale: wheels at 0 V')
            self.publish_zero()

    def on_inactive(self):
        self.zeroed = False
        self.publish_zero()

    def publish_zero(self):
        if not self.zeroed:
            self.controller.reset()  # no integral or error history across a stop
        self.zeroed = True
        self.publish(0.0, 0.0)

    def publish(self, left_V, right_V):
        msg = Float64MultiArray()
        self.stats['outputs'] += 1
        if self.p['output'] == 'duty':
            bus = self.bus_voltage()
            left, right = (min(1.0, max(-1.0, u / bus)) for u in (left_V, right_V))
            msg.layout.dim = [MultiArrayDimension(label='left_duty,right_duty', size=2, stride=2)]
            msg.data = [float(left), float(right)]
        else:
            msg.layout.dim = [MultiArrayDimension(label='left_V,right_V', size=2, stride=2)]
            msg.data = [float(left_V), float(right_V)]
        self.pub.publish(msg)

    def diagnostic_values(self):
        stats, self.stats = self.stats, {'outputs': 0, 'saturated': 0, 'latency_s': 0.0}
        now_wall = time.monotonic()
        enc_age = None if self.encoder_wall_s is None else now_wall - self.encoder_wall_s
        cmd_age = self.command_age.age_s(self.now_s(), now_wall, self.clock_watch.stalled)
        share = stats['saturated'] / stats['outputs'] if stats['outputs'] else 0.0
        values = {'output rate Hz': stats['outputs'],
                  'joint_states age s': 'never' if enc_age is None else f'{enc_age:.3f}',
                  'cmd_vel age s': 'never' if cmd_age is None else f'{cmd_age:.3f}',
                  'saturated share': f'{share:.2f}',
                  'max latency s': f"{stats['latency_s']:.4f}",
                  'bus voltage V': f'{self.bus_voltage():.2f}', 'active': self.active,
                  'clock': 'stopped' if self.clock_watch.stalled else 'running',
                  'clock jumps': self.clock_watch.jumps}
        if not self.active:
            return DiagnosticStatus.OK, 'inactive', values
        if enc_age is None or enc_age > self.p['encoder_timeout_s']:
            return DiagnosticStatus.ERROR, 'no encoder readings: wheels at 0 V', values
        if share > 0.5:
            return DiagnosticStatus.WARN, f'saturated {share:.0%} of the last second', values
        return DiagnosticStatus.OK, 'running', values


def main(args=None):
    return run(VelocityControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
