"""excitation: drives a base with a bounded voltage profile (steps, chirp or
prbs from core.excitation_profiles) for identification. joint_states in;
wheel_voltages (std_msgs/Float64MultiArray [left_V, right_V], as
velocity_controller publishes them) out every sample_time_s, wall clock.

Safe by construction: 0 V until joint_states arrive and min_subscribers
listen; 0 V whenever joint_states are older than encoder_timeout_s (the
profile's clock runs on); 0 V, latched for the rest of the run, once a
measured |v| or |w| passes max_speed_mps or max_turn_radps; 0 V at the end
of the profile, after which the node exits by itself (status 0, or 3 when
the speed limit tripped); 0 V on SIGINT, SIGTERM or SIGHUP before exiting
(status 0: stopped as asked)."""
import signal
import time

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hfuzzy_nav.core.dead_reckoning import WheelRates, body_velocity
from hfuzzy_nav.core.excitation_profiles import Excitation
from hfuzzy_nav.ros.common import HfuzzyNode, finite, run
from hfuzzy_nav.ros.conversions import stamp_to_s
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import StartupError, declare_robot
from hfuzzy_nav.ros.qos import CONTROL_QOS, SENSOR_QOS

LAYOUT_LABEL = 'left_V,right_V'
END_ZEROS = 10              # ticks of 0 V sent at the end before stopping
FINAL_ZEROS = 3             # 0 V messages sent again while stopping
FINAL_ACK_TIMEOUT_S = 0.2   # how long stopping waits for reliable subscribers to acknowledge
EXIT_TRIPPED = 3


class ExcitationNode(HfuzzyNode):
    entry = node('excitation')
    outcome = {}            # 'tripped': the reason, read by main() for the exit status

    def __init__(self):
        super().__init__()
        self.robot, _ = declare_robot(self, self.entry.robot_keys)
        p = self.p
        if p['amplitude_V'] > self.robot['supply_voltage_V']:
            raise StartupError(f"parameter amplitude_V: {p['amplitude_V']:g} V is above "
                               f"supply_voltage_V {self.robot['supply_voltage_V']:g} V")
        if p['left_joint'] == p['right_joint']:
            raise StartupError(f"parameter right_joint: {p['right_joint']!r} is also the left_joint")
        try:
            self.profile = Excitation(p['profile'], p['amplitude_V'], p['duration_s'],
                                      differential_share=p['differential_share'], hold_s=p['hold_s'],
                                      start_hz=p['chirp_start_hz'], end_hz=p['chirp_end_hz'],
                                      bit_s=p['bit_s'], seed=p['seed'])
        except ValueError as exc:
            raise StartupError(f'parameter {exc}') from None
        self.state = 'waiting'          # waiting, running, tripped, done
        self.start_wall_s = None        # steady clock
        self.encoder_wall_s = None
        self.trip_reason = None
        self.end_zeros_left = END_ZEROS
        self.stale_logged = False
        self.measured = (0.0, 0.0)
        self.rates = WheelRates()
        self.published = 0
        self.pub = self.create_publisher(Float64MultiArray, 'wheel_voltages', CONTROL_QOS)
        self.create_subscription(JointState, 'joint_states', self.on_joints, SENSOR_QOS)
        self.create_timer(p['sample_time_s'], self.on_tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._take_stop_signals()

    def _take_stop_signals(self):
        """SIGINT, SIGTERM and SIGHUP end the spin with the context still up, so
        finalise() can still publish 0 V: Python's handlers replace rclpy's
        (which would shut the context down first) and chain to run()'s. Only
        the first interrupts: a second must not break the 0 V of finalise()."""
        seen = []

        def stop(signum, frame, previous):
            seen.append(signum)
            if len(seen) > 1:
                return
            self.get_logger().info(f'signal {signum}: 0 V and stopping')
            if callable(previous):
                try:
                    previous(signum, frame)
                except KeyboardInterrupt:
                    pass
            raise KeyboardInterrupt
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            previous = signal.getsignal(sig)
            signal.signal(sig, lambda s, f, prev=previous: stop(s, f, prev))

    def wheel_speeds(self, msg):
        i, j = msg.name.index(self.p['left_joint']), msg.name.index(self.p['right_joint'])
        if len(msg.velocity) > max(i, j):
            return msg.velocity[i], msg.velocity[j]
        return self.rates.update_stamped(stamp_to_s(msg.header.stamp), msg.position[i], msg.position[j])

    def on_joints(self, msg):
        try:
            speeds = self.wheel_speeds(msg)
        except (ValueError, IndexError):
            self.drop('joint_states', 'without both wheels')
            return
        if speeds is None:
            return
        if not finite(*speeds):
            self.drop('joint_states')     # not fresh: the encoder timeout stops the wheels
            return
        self.encoder_wall_s = time.monotonic()
        v, w = body_velocity(speeds[0], speeds[1], self.robot['wheel_radius_m'],
                             self.robot['half_track_m'])
        self.measured = (v, w)
        if self.state in ('waiting', 'running'):
            if abs(v) > self.p['max_speed_mps']:
                self.trip(f"measured |v| {abs(v):.3f} m/s above max_speed_mps {self.p['max_speed_mps']:g}")
            elif abs(w) > self.p['max_turn_radps']:
                self.trip(f"measured |w| {abs(w):.3f} rad/s above max_turn_radps "
                          f"{self.p['max_turn_radps']:g}")

    def trip(self, reason):
        self.state = 'tripped'
        self.trip_reason = reason
        self.get_logger().error(f'{reason}: 0 V for the rest of the run')
        self.publish(0.0, 0.0)       # at once, not at the next tick

    def fresh(self):
        return (self.encoder_wall_s is not None
                and time.monotonic() - self.encoder_wall_s <= self.p['encoder_timeout_s'])

    def elapsed_s(self):
        return 0.0 if self.start_wall_s is None else time.monotonic() - self.start_wall_s

    def on_tick(self):
        if self.state == 'waiting':
            if self.fresh() and self.pub.get_subscription_count() >= self.p['min_subscribers']:
                self.state = 'running'
                self.start_wall_s = time.monotonic()
                self.get_logger().info(f"{self.p['profile']} profile: {self.p['amplitude_V']:g} V "
                                       f"for {self.p['duration_s']:g} s")
            else:
                self.publish(0.0, 0.0)
                return
        t = self.elapsed_s()
        if self.state in ('running', 'tripped') and t >= self.profile.duration_s:
            if self.state == 'running':
                self.get_logger().info('profile done: 0 V')
            else:     # ending by itself after a trip: main() exits EXIT_TRIPPED
                self.outcome['tripped'] = self.trip_reason
            self.state = 'done'
        if self.state == 'done':
            self.publish(0.0, 0.0)
            self.end_zeros_left -= 1
            if self.end_zeros_left <= 0:
                raise KeyboardInterrupt   # ends the spin as Ctrl-C does; finalise() sends 0 V again
            return
        if self.state == 'tripped':
            self.publish(0.0, 0.0)
            return
        if not self.fresh():
            if not self.stale_logged:
                self.get_logger().warning('joint_states stale: 0 V until they come back')
                self.stale_logged = True
            self.publish(0.0, 0.0)
            return
        self.stale_logged = False
        self.publish(*self.profile.at(t))

    def publish(self, left_V, right_V):
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=LAYOUT_LABEL, size=2, stride=2)]
        msg.data = [float(left_V), float(right_V)]
        self.pub.publish(msg)
        self.published += 1

    def finalise(self):
        """Stopping for any reason: 0 V a few times, and wait until reliable
        subscribers have them (the context is still up: see _take_stop_signals)."""
        try:
            for _ in range(FINAL_ZEROS):
                self.publish(0.0, 0.0)
                time.sleep(0.002)
            self.pub.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT_S))
        except Exception as exc:  # noqa: BLE001 - the context may be gone (the launcher died)
            self.get_logger().error(f'could not send the final 0 V: {type(exc).__name__}: {exc}')
        self.get_logger().info(f"stopped ({self.state}{': ' + self.trip_reason if self.trip_reason else ''}) "
                               f'after {self.elapsed_s():.2f} s of profile, {self.published} messages')

    def diagnostic_values(self):
        age = None if self.encoder_wall_s is None else time.monotonic() - self.encoder_wall_s
        values = {'state': self.state, 'profile': self.p['profile'],
                  'elapsed s': f'{self.elapsed_s():.2f}', 'duration s': self.p['duration_s'],
                  'joint_states age s': 'never' if age is None else f'{age:.3f}',
                  'measured v m/s': f'{self.measured[0]:.3f}',
                  'measured w rad/s': f'{self.measured[1]:.3f}'}
        if self.state == 'tripped':
            return DiagnosticStatus.ERROR, f'tripped: {self.trip_reason}', values
        if self.state == 'running' and not self.fresh():
            return DiagnosticStatus.ERROR, 'joint_states stale: 0 V', values
        if self.state == 'waiting':
            return DiagnosticStatus.OK, 'waiting for joint_states and subscribers: 0 V', values
        return DiagnosticStatus.OK, self.state, values


def main(args=None):
    code = run(ExcitationNode, args)
    if code == 0 and ExcitationNode.outcome.get('tripped'):
        return EXIT_TRIPPED
    return code


if __name__ == '__main__':
    raise SystemExit(main())
