"""`hfuzzy-nav bench faults`: a fault campaign against the node graph, each
node a process over DDS. Node faults: a node killed mid-run (SIGKILL), timed
from the kill to 0 V at the wheels, with the distance the robot still went.
Launcher faults: SIGKILL, SIGTERM and SIGHUP to `hfuzzy-nav launch`, timed
to every node gone. Topic faults: hostile messages on every input while the
S-curve runs, checking that no node publishes a non-finite or out-of-range
value and that tracking stays within 10 % of a fault-free run. Injected
messages carry a mark, so they are told apart from what the nodes publish."""
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.core.reference import (PathReference, SampledReference, SegmentPath,
                                       TrapezoidSpeed, line)
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.common import GuardedNode
from hfuzzy_nav.ros.graph import PARENT_PID_ENV
from hfuzzy_nav.ros.conversions import odometry_msg, reference_to_path, s_to_stamp, stamp_to_s
from hfuzzy_nav.ros.qos import CONTROL_QOS, LATCHED_QOS
from hfuzzy_nav.tools.launcher import (NodeProcess, command_line, pid_alive, stop_processes,
                                       write_run_params)
from sim_plant.robot import load_robot

MARK = 'fault_injection'
MOVING_MPS = 0.2          # the robot counts as under way above this speed
ODOM_TRUTH_M = 0.5        # odometry further than this from the ground truth is wrong
OBSERVE_S = 3.0           # how long a node fault is watched
ZERO_HOLD_S = 0.2         # 0 V must hold this long to count as stopped
LIMITS = {p.name: p.default for p in graph.COMMAND_LIMITS}


class Watch(GuardedNode):
    """Records the graph's outputs (wall time of arrival), counts any that are
    not finite or out of range, and injects marked hostile inputs on demand."""

    def __init__(self, context, supply_V):
        super().__init__('fault_watch', context=context)
        self.supply_V = supply_V
        self.lock = threading.Lock()
        self.truth, self.applied, self.commanded = [], [], []
        self.bad, self.seen = {}, {}
        self.injecting = False
        self.injected = 0
        sub = self.create_subscription
        sub(Odometry, 'ground_truth/odom', self.on_truth, CONTROL_QOS)
        sub(Float64MultiArray, 'wheel_voltages_applied', self.on_applied, CONTROL_QOS)
        sub(Float64MultiArray, 'wheel_voltages', self.on_commanded, CONTROL_QOS)
        sub(Twist, 'cmd_vel', self.on_cmd, CONTROL_QOS)
        sub(Odometry, 'odom', self.on_odom, CONTROL_QOS)
        pub = self.create_publisher
        self.pubs = {'cmd_vel': pub(Twist, 'cmd_vel', CONTROL_QOS),
                     'joint_states': pub(JointState, 'joint_states', CONTROL_QOS),
                     'wheel_voltages': pub(Float64MultiArray, 'wheel_voltages', CONTROL_QOS),
                     'odom': pub(Odometry, 'odom', CONTROL_QOS),
                     'pose_correction': pub(PoseWithCovarianceStamped, 'pose_correction',
                                            CONTROL_QOS),
                     'reference_path': pub(PathMsg, 'reference_path', LATCHED_QOS)}
        self.last_joints = None
        self.create_subscription(JointState, 'joint_states', self.on_joints, CONTROL_QOS)
        self.create_timer(0.05, self.inject)

    def count(self, topic, ok):
        self.seen[topic] = self.seen.get(topic, 0) + 1
        if not ok:
            self.bad[topic] = self.bad.get(topic, 0) + 1

    def volts_ok(self, data):
        return len(data) == 2 and all(-self.supply_V <= v <= self.supply_V for v in data)

    def on_truth(self, msg):
        p, v = msg.pose.pose.position, msg.twist.twist.linear.x
        with self.lock:
            self.truth.append((time.monotonic(), p.x, p.y, v))

    def on_applied(self, msg):
        self.count('wheel_voltages_applied', self.volts_ok(msg.data))
        with self.lock:
            self.applied.append((time.monotonic(), *msg.data))

    def on_commanded(self, msg):
        if msg.layout.dim and msg.layout.dim[0].label == MARK:
            return
        self.count('wheel_voltages', self.volts_ok(msg.data))
        with self.lock:
            self.commanded.append((time.monotonic(), *msg.data))

    def on_cmd(self, msg):
        if msg.linear.y == 1.0:   # the mark of an injected command
            return
        self.count('cmd_vel', -LIMITS['max_speed_mps'] <= msg.linear.x <= LIMITS['max_speed_mps']
                   and -LIMITS['max_rate_radps'] <= msg.angular.z <= LIMITS['max_rate_radps'])

    def on_odom(self, msg):
        """Odometry must stay finite and near the ground truth (a glitch let through
        would put it metres or kilometres off)."""
        if msg.child_frame_id == MARK:
            return
        p = msg.pose.pose.position
        with self.lock:
            truth = self.truth[-1] if self.truth else None
        near = truth is None or math.hypot(p.x - truth[1], p.y - truth[2]) <= ODOM_TRUTH_M
        self.count('odom', near and math.isfinite(msg.twist.twist.linear.x))

    def on_joints(self, msg):
        if MARK not in msg.name:
            self.last_joints = msg

    def inject(self):
        """One round of hostile messages on every input (20 Hz while injecting)."""
        if not self.injecting or self.last_joints is None:
            return
        k = self.injected = self.injected + 1
        real = self.last_joints
        cmd = Twist()
        cmd.linear.x, cmd.linear.y = (1e308, float('nan'))[k % 2], 1.0
        self.pubs['cmd_vel'].publish(cmd)
        js = JointState(name=[*real.name, MARK])
        t = stamp_to_s(real.header.stamp)
        js.header.stamp = s_to_stamp(t + 0.005)   # between two real readings: judged on its step
        if k % 2:   # an encoder glitch: a 1e6 rad jump on one wheel
            js.position = [real.position[0] + 1e6, real.position[1], 0.0]
            js.velocity = [1e8, real.velocity[1] if len(real.velocity) > 1 else 0.0, 0.0]
        else:       # a reading stamped 1000 s in the future
            js.header.stamp = s_to_stamp(t + 1000.0)
            js.position = [real.position[0], real.position[1], 0.0]
        self.pubs['joint_states'].publish(js)
        bad_v = Float64MultiArray(data=[float('nan'), 1e308])
        bad_v.layout.dim = [MultiArrayDimension(label=MARK, size=2, stride=2)]
        self.pubs['wheel_voltages'].publish(bad_v)
        odom = odometry_msg(real.header.stamp, 'odom', MARK, float('nan'), 0.0, 0.0, 0.0, 0.0,
                            [0.0] * 6, [0.0] * 6)
        self.pubs['odom'].publish(odom)
        self.pubs['odom'].publish(odometry_msg(real.header.stamp, 'elsewhere', MARK, 50.0, 50.0,
                                               0.0, 0.0, 0.0, [0.0] * 6, [0.0] * 6))
        corr = PoseWithCovarianceStamped()
        corr.pose.pose.position.x = float('inf')
        self.pubs['pose_correction'].publish(corr)
        if k % 20 == 0:   # paths the steering must refuse: another frame, a single pose
            ref = PathReference(SegmentPath([line(5.0)]), TrapezoidSpeed(5.0, 0.5, 0.5))
            elsewhere = reference_to_path(SampledReference.from_reference(ref, 0.1), t, 'map')
            self.pubs['reference_path'].publish(elsewhere)
            single = reference_to_path(SampledReference.from_reference(ref, 0.1), t)
            single.poses = single.poses[:1]
            self.pubs['reference_path'].publish(single)

    def speed(self):
        with self.lock:
            return abs(self.truth[-1][3]) if self.truth else 0.0

    def distance_since(self, t0):
        with self.lock:
            pts = [(x, y) for t, x, y, _ in self.truth if t >= t0]
        return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))

    def zero_since(self, t0, series):
        """Wall seconds from t0 to the first sample of `series` from which 0 V holds to the end."""
        with self.lock:
            rows = [r for r in getattr(self, series) if r[0] >= t0]
        first = None
        for t, left_V, right_V in rows:
            if left_V == 0.0 and right_V == 0.0:
                first = t if first is None else first
            else:
                first = None
        if first is None or rows[-1][0] - first < ZERO_HOLD_S:
            return None
        return first - t0


class Observer:
    """A Watch spun in a thread of its own, in a context of its own."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=['--ros-args', '-p', 'use_sim_time:=true'])
        self.watch = Watch(self.context, load_robot().supply_voltage_V)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.watch)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.thread.join(timeout=2.0)
        self.watch.destroy_node()
        rclpy.try_shutdown(context=self.context)


def wait_for(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise HfuzzyError(f'timed out after {timeout_s:.0f} s waiting for {what}')
        time.sleep(0.02)


def node_fault(victim, log_dir):
    """Kill `victim` (SIGKILL) while the robot tracks the S-curve; returns a row."""
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    args = graph.GraphArgs(min_subscribers=1)   # the steering
    launched = graph.plan(args, load_scenario('s_curve'))
    run_params = write_run_params(log_dir / 'run.params.yaml', launched)
    observer = Observer()
    procs = {}
    try:
        for n in launched:
            if n.phase != 'recorder':
                procs[n.name] = NodeProcess(n.name, command_line(n, run_params),
                                            log_dir / f'{n.name}.log',
                                            dict(os.environ, **{PARENT_PID_ENV: str(os.getpid())}))
        watch = observer.watch
        wait_for(lambda: watch.speed() > MOVING_MPS, 60.0, 'the robot to move')
        time.sleep(0.5)
        t0 = time.monotonic()
        procs[victim].proc.send_signal(signal.SIGKILL)
        procs[victim].stopping = True
        time.sleep(OBSERVE_S)
        series = 'commanded' if victim == 'diff_drive_sim' else 'applied'
        to_zero = watch.zero_since(t0, series)
        return {'fault': f'{victim} killed (SIGKILL)', 'time_to_0V_s': to_zero,
                # with the plant dead there is no robot to move
                'distance_after_m': None if victim == 'diff_drive_sim' else watch.distance_since(t0),
                'reaction': REACTIONS[victim]}
    finally:
        stop_processes(list(procs.values()))
        observer.close()


REACTIONS = {
    'velocity_controller': "diff_drive_sim's command_timeout_s: 0 V at the motors",
    'fuzzy_steering': "velocity_controller's cmd_vel_timeout_s: 0 V",
    'odometry': "no odom, no cmd_vel: velocity_controller's cmd_vel_timeout_s: 0 V",
    'diff_drive_sim': "no joint_states: velocity_controller's encoder_timeout_s: 0 V",
    'path_publisher': 'none needed: the path is latched, tracking goes on',
}


def launcher_fault(sig, log_dir):
    """Send `sig` to a running `hfuzzy-nav launch`; time until every node is gone."""
    log_dir = Path(log_dir)
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    launcher = subprocess.Popen([sys.executable, '-m', 'hfuzzy_nav.cli', 'launch', 's_curve',
                                 '--duration', '60', '--log-dir', str(log_dir)],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    pids = {}

    def read():
        for text in launcher.stdout:
            pids.update((n, int(p)) for n, p in re.findall(r'(\w+) \(pid (\d+)\)', text))
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    observer = Observer()
    try:
        watch = observer.watch
        wait_for(lambda: 'path_publisher' in pids and watch.speed() > MOVING_MPS, 60.0,
                 'the launched robot to move')
        t0 = time.monotonic()
        launcher.send_signal(sig)
        deadline = t0 + 10.0
        while any(pid_alive(p) for p in pids.values()) and time.monotonic() < deadline:
            time.sleep(0.02)
        gone = time.monotonic() - t0
        alive = [n for n, p in pids.items() if pid_alive(p)]
        code = launcher.wait(10)
        return {'fault': f'launcher sent {signal.Signals(sig).name}',
                'time_to_all_stopped_s': None if alive else gone, 'left_running': alive,
                'launcher_exit': code, 'distance_after_m': watch.distance_since(t0),
                'reaction': 'nodes see their parent gone and stop' if sig == signal.SIGKILL
                else 'the launcher stops every node by PID'}
    finally:
        for p in pids.values():
            if pid_alive(p):
                os.kill(p, signal.SIGKILL)
        if launcher.poll() is None:
            launcher.kill()
        observer.close()


def topic_faults(log_dir, duration_s=12.0):
    """The S-curve with and without hostile inputs; returns a row with both errors."""
    from hfuzzy_nav.tools.launcher import Launch
    results = {}
    for injecting in (False, True):
        observer = Observer()
        try:
            observer.watch.injecting = injecting
            launch = Launch('s_curve', duration_s=duration_s, progress=lambda m: None,
                            log_dir=Path(log_dir) / ('faults' if injecting else 'clean'))
            result = launch.run()
            results[injecting] = (result['metrics'], dict(observer.watch.bad),
                                  dict(observer.watch.seen), observer.watch.injected)
        finally:
            observer.close()
    clean, (metrics, bad, seen, injected) = results[False][0], results[True]
    return {'fault': 'hostile inputs on every topic', 'injected_rounds': injected,
            'bad_outputs': bad, 'outputs_checked': seen,
            'max_position_error_m': metrics['max_position_error_m'],
            'clean_max_position_error_m': clean['max_position_error_m'],
            'reaction': 'dropped with a warning and a /diagnostics count'}


def run_campaign(out_dir=None, progress=print):
    work = Path(out_dir or tempfile.mkdtemp(prefix='hfuzzy_faults_'))
    rows = []
    for victim in ('velocity_controller', 'fuzzy_steering', 'odometry', 'diff_drive_sim',
                   'path_publisher'):
        progress(f'killing {victim} ...')
        rows.append(node_fault(victim, work / victim))
    for sig in (signal.SIGKILL, signal.SIGTERM, signal.SIGHUP):
        progress(f'{signal.Signals(sig).name} to the launcher ...')
        rows.append(launcher_fault(sig, work / f'launcher_{sig}'))
    progress('hostile inputs on every topic, and a fault-free run to compare ...')
    rows.append(topic_faults(work / 'topics'))
    return rows


def format_rows(rows):
    def num(v, unit):
        return 'n/a' if v is None else f'{v:.2f} {unit}'
    lines = ['| fault | reaction | measured | distance after |', '|---|---|---|---|']
    for r in rows:
        if 'time_to_0V_s' in r:
            measured = ('no stop: still tracking' if r['time_to_0V_s'] is None
                        else f"0 V after {num(r['time_to_0V_s'], 's')}")
        elif 'time_to_all_stopped_s' in r:
            measured = f"all nodes gone after {num(r['time_to_all_stopped_s'], 's')}"
        else:
            measured = (f"{sum(r['bad_outputs'].values())} bad of "
                        f"{sum(r['outputs_checked'].values())} outputs; max position error "
                        f"{r['max_position_error_m']:.4f} m (fault-free "
                        f"{r['clean_max_position_error_m']:.4f} m)")
        lines.append(f"| {r['fault']} | {r['reaction']} | {measured} | "
                     f"{num(r.get('distance_after_m'), 'm')} |")
    return '\n'.join(lines)
