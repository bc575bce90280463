"""diff_drive_sim: the simulated robot as a node. wheel_voltages in;
joint_states (encoders) and ground_truth/odom out, every publish_period_s of
simulated time, optionally with /clock so the graph runs on sim time at a
chosen real-time factor.

Each tick first advances the plant over the last period with the newest
voltages (the reply to the previous tick's encoders), then publishes: with
a reply inside the tick, the loop has the in-process simulator's timing.
"""
import json
import time

from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from hfuzzy_nav.config import unflatten
from hfuzzy_nav.errors import HfuzzyError
from hfuzzy_nav.nodes.common import (CLOCK_QOS, CONTROL_QOS, StartupError, declare,
                                     finite, run, warn_dropped)
from hfuzzy_nav.params import ParamSpec, specs_from_tree
from hfuzzy_nav.ros_conversions import odometry_msg, s_to_stamp, stamp_to_s
from .dynamics import DiffDrivePlant, PlantState
from .encoders import Encoders
from .params import load_robot_dict, robot_from_dict

SPECS = [
    ParamSpec('publish_period_s', 0.01, 'encoder and ground-truth period, simulated s',
              low=1e-3, high=1.0, read_only=True),
    ParamSpec('real_time_factor', 1.0, 'simulated seconds per wall second (with publish_clock)',
              low=0.05, high=100.0, read_only=True),
    ParamSpec('publish_clock', True, 'publish /clock: the graph runs on simulated time',
              read_only=True),
    ParamSpec('frame_id', 'odom', 'frame of the ground-truth pose', read_only=True),
    ParamSpec('child_frame_id', 'base_link', 'robot body frame', read_only=True),
    ParamSpec('left_joint', 'left_wheel_joint', 'JointState name of the left wheel', read_only=True),
    ParamSpec('right_joint', 'right_wheel_joint', 'JointState name of the right wheel',
              read_only=True),
    ParamSpec('initial_x_m', 0.0, 'start pose x, m', read_only=True),
    ParamSpec('initial_y_m', 0.0, 'start pose y, m', read_only=True),
    ParamSpec('initial_theta_rad', 0.0, 'start heading, rad', read_only=True),
    ParamSpec('stats_file', '', 'write loop timing statistics (JSON) here at shutdown',
              read_only=True),
]


def _describe(path):
    return f'robot/plant key {path} (see config/robot.yaml)'


class DiffDriveSimNode(Node):
    node_name = 'diff_drive_sim'

    def __init__(self):
        super().__init__(self.node_name)
        self.p = declare(self, SPECS)
        try:
            robot_data, _ = load_robot_dict()
        except HfuzzyError as exc:
            raise StartupError(str(exc)) from None
        values = declare(self, specs_from_tree(robot_data, '', _describe, read_only=True))
        try:
            self.robot = robot_from_dict(unflatten(values), 'parameters')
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
        self.volts = (0.0, 0.0)
        self.sim_time_s = 0.0
        self.last_reading = None         # (t, left, right) of the previous encoder reading
        self.published_wall = None       # when the latest joint_states left, steady clock
        self.replied = True
        self.latencies_s = []
        self.late_replies = 0
        self.ticks = 0
        self.first_tick_wall = None
        self.js_pub = self.create_publisher(JointState, 'joint_states', CONTROL_QOS)
        self.gt_pub = self.create_publisher(Odometry, 'ground_truth/odom', CONTROL_QOS)
        self.clock_pub = (self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
                          if self.p['publish_clock'] else None)
        self.create_subscription(Float64MultiArray, 'wheel_voltages', self.on_volts, CONTROL_QOS)
        wall_period = period / self.p['real_time_factor']
        self.create_timer(wall_period, self.on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.publish_state()

    def on_volts(self, msg):
        if len(msg.data) != 2 or not finite(*msg.data):
            warn_dropped(self, 'wheel_voltages (need 2 finite values)')
            return
        self.volts = (msg.data[0], msg.data[1])
        if not self.replied and self.published_wall is not None:
            self.latencies_s.append(time.monotonic() - self.published_wall)
            self.replied = True

    def on_tick(self):
        if not self.replied:
            self.late_replies += 1
        for _ in range(self.substeps):
            self.plant.step(*self.volts)
        self.sim_time_s = (self.ticks + 1) * self.p['publish_period_s']
        self.ticks += 1
        self.publish_state()

    def stamp(self):
        if self.clock_pub is None:
            return self.get_clock().now().to_msg()
        return s_to_stamp(self.sim_time_s)

    def publish_state(self):
        stamp = self.stamp()
        if self.clock_pub is not None:
            clock = ClockMsg()
            clock.clock = stamp
            self.clock_pub.publish(clock)
        st = self.plant.state
        left, right = self.encoders.read(st.left_wheel_rad, st.right_wheel_rad)
        t = stamp_to_s(stamp)
        prev, self.last_reading = self.last_reading, (t, left, right)
        if prev is not None and t > prev[0]:
            vel = [(left - prev[1]) / (t - prev[0]), (right - prev[2]) / (t - prev[0])]
        else:
            vel = [0.0, 0.0]
        js = JointState()
        js.header.stamp = stamp
        js.name = [self.p['left_joint'], self.p['right_joint']]
        js.position = [left, right]
        js.velocity = vel
        gt = odometry_msg(stamp, self.p['frame_id'], self.p['child_frame_id'], st.x_m, st.y_m,
                          st.theta_rad, st.v_mps, st.w_radps, [0.0] * 6, [0.0] * 6)
        self.gt_pub.publish(gt)
        now = time.monotonic()
        if self.first_tick_wall is None:
            self.first_tick_wall = now
        self.published_wall = now
        self.replied = False
        self.js_pub.publish(js)

    def stats(self):
        lat = sorted(self.latencies_s)

        def pct(q):
            return lat[min(len(lat) - 1, int(q * len(lat)))] * 1e3 if lat else None

        wall = (time.monotonic() - self.first_tick_wall) if self.first_tick_wall else 0.0
        return {'ticks': self.ticks, 'sim_time_s': self.sim_time_s, 'wall_time_s': wall,
                'tick_rate_hz': self.ticks / wall if wall else None,
                'replies': len(lat), 'late_replies': self.late_replies,
                'latency_p50_ms': pct(0.50), 'latency_p99_ms': pct(0.99),
                'latency_max_ms': lat[-1] * 1e3 if lat else None}

    def on_shutdown(self):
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
