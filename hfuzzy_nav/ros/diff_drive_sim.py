"""diff_drive_sim: the simulated robot as a node. wheel_voltages in;
joint_states (encoders), ground_truth/odom and wheel_voltages_applied (what
the motors got over the last period) out, every publish_period_s of
simulated time, optionally with /clock so the graph runs on sim time at a
chosen real-time factor.

Each tick first advances the plant over the last period with the newest
voltages (the reply to the previous tick's encoders), then publishes: with
a reply inside the tick, the loop has the in-process simulator's timing.
On wall time (no /clock) the plant keeps the wall clock's pace, as a real
base's physics does: a tick advances it by the whole periods the wall clock
has passed since the plant's start (none when the timer fires early, two
or more after a late one, the voltage held), and joint_states is stamped
with the start plus the simulated time, so stamps and physics agree on a
loaded machine too. A stall over MAX_CATCH_UP_S is skipped, not replayed.
Voltages older than command_timeout_s (simulated time) are replaced by 0 V,
as a motor driver's watchdog would: a dead controller cannot leave the
motors running. /diagnostics reports the achieved real-time factor and the
control cycle's latency, and warns when the graph falls behind.
"""
import json
import time

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from hfuzzy_nav.core.dead_reckoning import WheelRates
from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.ros.common import HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import odometry_msg, s_to_stamp
from hfuzzy_nav.ros.graph import OVERLOAD_RATIO, node
from hfuzzy_nav.ros.parameters import StartupError, declare_robot
from hfuzzy_nav.ros.qos import CLOCK_QOS, CONTROL_QOS
from sim_plant.dynamics import DiffDrivePlant, PlantState, wheel_torques_Nm
from sim_plant.encoders import Encoders
from hfuzzy_nav.core.robot import robot_from_flat


MAX_CATCH_UP_S = 1.0   # on wall time: a longer gap between ticks is a stall, skipped


class DiffDriveSimNode(HfuzzyNode):
    entry = node('diff_drive_sim')

    def __init__(self, **node_options):
        super().__init__(**node_options)
        values, _ = declare_robot(self, self.entry.robot_keys)
        try:
            self.robot = robot_from_flat(values, 'parameters')
        except HfuzzyError as exc:
            raise StartupError(str(exc)) from None
        period = self.p['publish_period_s']
        self.substeps = max(1, round(period / self.robot.plant_step_s))
        if abs(self.substeps * self.robot.plant_step_s - period) > 1e-9:
            raise StartupError(f'parameter plant_step_s: {self.robot.plant_step_s} must divide '
                               f'publish_period_s {period}')
        if not self.p['publish_clock'] and self.p['real_time_factor'] != 1.0:
            raise StartupError('parameter real_time_factor: needs publish_clock true')
        self.plant = DiffDrivePlant(self.robot, PlantState(
            x_m=self.p['initial_x_m'], y_m=self.p['initial_y_m'], theta_rad=self.p['initial_theta_rad']))
        self.encoders = Encoders(self.robot)
        self.rates = WheelRates()
        self.volts = (0.0, 0.0)
        self.volts_sim_s = 0.0           # simulated time of the newest wheel_voltages
        self.stale = False
        self.command_timeouts = 0
        self.sim_time_s = 0.0
        # Wall pacing (no /clock of ours, none from elsewhere): the plant's start
        # on the steady clock and on the node's clock (set again at the first
        # tick), and the stalls skipped.
        self.wall_paced = (not self.p['publish_clock']
                           and not self.get_parameter('use_sim_time').value)
        self.start_steady_s = time.monotonic()
        self.start_stamp_ns = self.get_clock().now().nanoseconds
        self.skipped_s = 0.0
        self.stalls = 0
        self._window = (time.monotonic(), 0.0, 0, 0)   # wall, sim time, latencies, ticks: last report
        self.published_wall = None       # when the latest joint_states left, steady clock
        self.replied = True
        self.latencies_s = []
        self.late_replies = 0
        self.ticks = 0                   # joint_states published after the first
        self.periods = 0                 # plant periods advanced (more than ticks after late ones)
        self.first_tick_wall = None
        self.js_pub = self.create_publisher(JointState, 'joint_states', CONTROL_QOS)
        self.applied_pub = self.create_publisher(Float64MultiArray, 'wheel_voltages_applied',
                                                 CONTROL_QOS)
        self.gt_pub = self.create_publisher(Odometry, 'ground_truth/odom', CONTROL_QOS)
        self.clock_pub = (self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
                          if self.p['publish_clock'] else None)
        self.watch_input(Float64MultiArray, 'wheel_voltages', self.on_volts, CONTROL_QOS,
                         stops=True)
        wall_period = period / self.p['real_time_factor']
        self.create_timer(wall_period, self.on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.publish_state()

    def on_source_fault(self, topic):
        self.volts = (0.0, 0.0)     # a second driver: the motors get nothing

    def on_volts(self, msg):
        if len(msg.data) != 2 or not within(self.robot.supply_voltage_V, *msg.data):
            self.drop('wheel_voltages', 'need 2 finite values within the supply')
            return
        self.volts = (msg.data[0], msg.data[1])
        self.volts_sim_s = self.sim_time_s
        if not self.replied and self.published_wall is not None:
            self.latencies_s.append(time.monotonic() - self.published_wall)
            self.replied = True

    def periods_due(self):
        """Plant periods this tick advances: one on sim time (the graph follows
        our /clock); on wall time those the steady clock has passed."""
        if not self.wall_paced:
            return 1
        period = self.p['publish_period_s']
        now = time.monotonic()
        if self.ticks == 0:
            # Paced from the first tick, not the constructor: the wait for the
            # first spin (at rest, 0 V) is start-up, not a stall to catch up.
            self.start_steady_s = now - period
            self.start_stamp_ns = self.get_clock().now().nanoseconds - round(period * 1e9)
            return 1
        elapsed = now - self.start_steady_s - self.skipped_s
        due = int(elapsed / period + 1e-9) - self.periods
        cap = max(1, round(MAX_CATCH_UP_S / period))
        if due > cap:
            self.skipped_s += (due - cap) * period
            self.stalls += 1
            self.get_logger().warning(f'no tick for {due * period:.2f} s: the plant skips '
                                      f'{(due - cap) * period:.2f} s of it', throttle_duration_sec=5.0)
            due = cap
        return max(0, due)

    def on_tick(self):
        periods = self.periods_due()
        if periods == 0:                 # the timer fired before the wall clock passed a period
            return
        if not self.replied:
            self.late_replies += 1
        stale = self.sim_time_s - self.volts_sim_s > self.p['command_timeout_s']
        if stale and not self.stale:
            self.command_timeouts += 1
            self.get_logger().warning('wheel_voltages stale: motors at 0 V')
        self.stale = stale
        volts = (0.0, 0.0) if stale else self.volts   # what a motor driver's watchdog does
        for _ in range(self.substeps * periods):
            self.plant.step(*volts)
        self.applied_pub.publish(Float64MultiArray(data=[float(volts[0]), float(volts[1])]))
        self.periods += periods
        self.ticks += 1
        self.sim_time_s = self.periods * self.p['publish_period_s']
        self.publish_state()

    def stamp(self):
        if self.clock_pub is not None:
            return s_to_stamp(self.sim_time_s)
        if self.wall_paced:              # the plant's own time, on the wall clock's scale
            return Time(nanoseconds=self.start_stamp_ns
                        + round((self.sim_time_s + self.skipped_s) * 1e9)).to_msg()
        return self.get_clock().now().to_msg()

    def publish_state(self):
        stamp = self.stamp()
        if self.clock_pub is not None:
            clock = ClockMsg()
            clock.clock = stamp
            self.clock_pub.publish(clock)
        st = self.plant.state
        left, right = self.encoders.read(st.left_wheel_rad, st.right_wheel_rad)
        # Over the simulated period the plant advanced, not the stamps: on wall
        # time (no /clock) the timer's jitter would turn one period's encoder
        # change over a short gap into a speed several times the real one.
        vel = list(self.rates.update_stamped(self.sim_time_s, left, right) or (0.0, 0.0))
        js = JointState()
        js.header.stamp = stamp
        js.name = [self.p['left_joint'], self.p['right_joint']]
        js.position = [left, right]
        js.velocity = vel
        js.effort = [float(e) for e in wheel_torques_Nm(self.robot, st)]   # N m at the wheels
        gt = odometry_msg(stamp, self.p['frame_id'], self.p['child_frame_id'], st.x_m, st.y_m,
                          st.theta_rad, st.v_mps, st.w_radps, [0.0] * 6, [0.0] * 6)
        self.gt_pub.publish(gt)
        now = time.monotonic()
        if self.first_tick_wall is None:
            self.first_tick_wall = now
        self.published_wall = now
        self.replied = False
        self.js_pub.publish(js)

    def diagnostic_values(self):
        """Real-time factor, tick rate and loop latency over the last report
        period. On wall time the plant keeps pace by itself (the real-time
        factor stays 1), so falling behind shows as ticks that carry several
        periods: a tick rate below the publish rate."""
        wall0, sim0, n0, ticks0 = self._window
        wall = time.monotonic()
        self._window = (wall, self.sim_time_s, len(self.latencies_s), self.ticks)
        rtf = (self.sim_time_s - sim0) / (wall - wall0) if wall > wall0 else 0.0
        tick_hz = (self.ticks - ticks0) / (wall - wall0) if wall > wall0 else 0.0
        wanted_hz = self.p['real_time_factor'] / self.p['publish_period_s']
        recent = sorted(self.latencies_s[n0:])
        p99_ms = recent[min(len(recent) - 1, int(0.99 * len(recent)))] * 1e3 if recent else None
        values = {'real_time_factor': f'{rtf:.3f}', 'requested_real_time_factor':
                  self.p['real_time_factor'], 'latency_p99_ms': 'n/a' if p99_ms is None else
                  f'{p99_ms:.2f}', 'command_timeouts': self.command_timeouts,
                  'stalls_skipped': self.stalls, 'tick_rate_hz': f'{tick_hz:.1f}'}
        problems = []
        if self.stale:
            problems.append('wheel_voltages stale: motors at 0 V')
        if self.ticks and rtf < OVERLOAD_RATIO * self.p['real_time_factor']:
            problems.append(f"falling behind: real-time factor {rtf:.2f} of "
                            f"{self.p['real_time_factor']:g} requested")
        elif self.ticks and tick_hz < OVERLOAD_RATIO * wanted_hz:
            problems.append(f'falling behind: {tick_hz:.0f} ticks/s of {wanted_hz:.0f}, '
                            'the plant catching up over several periods a tick')
        if p99_ms is not None and p99_ms > 0.5e3 * self.p['publish_period_s']:
            problems.append(f'control cycle p99 {p99_ms:.1f} ms: over half the period')
        if problems:
            return DiagnosticStatus.WARN, '; '.join(problems), values
        return DiagnosticStatus.OK, 'running', values

    def stats(self):
        lat = sorted(self.latencies_s)

        def pct(q):
            return lat[min(len(lat) - 1, int(q * len(lat)))] * 1e3 if lat else None

        wall = (time.monotonic() - self.first_tick_wall) if self.first_tick_wall else 0.0
        return {'ticks': self.ticks, 'periods': self.periods, 'sim_time_s': self.sim_time_s,
                'wall_time_s': wall,
                'tick_rate_hz': self.ticks / wall if wall else None,
                'replies': len(lat), 'late_replies': self.late_replies,
                'stalls_skipped': self.stalls, 'skipped_s': self.skipped_s,
                'latency_p50_ms': pct(0.50), 'latency_p99_ms': pct(0.99),
                'latency_max_ms': lat[-1] * 1e3 if lat else None}

    def finalise(self):
        s = self.stats()
        if s['replies']:
            self.get_logger().info(
                f"{s['ticks']} ticks at {s['tick_rate_hz']:.1f} Hz; joint_states -> wheel_voltages "
                f"p50 {s['latency_p50_ms']:.2f} ms, p99 {s['latency_p99_ms']:.2f} ms; "
                f"{s['late_replies']} late")
        if self.p['stats_file']:
            with open(self.p['stats_file'], 'w') as fh:
                json.dump(s, fh)


def main(args=None):
    return run(DiffDriveSimNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
