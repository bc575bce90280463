"""`hfuzzy-nav bench faults`: a fault campaign against the node graph, each node
a process over DDS. Node faults: a node killed mid-run (SIGKILL), timed from
the kill to 0 V at the wheels, with the distance the robot still went.
Launcher faults: SIGKILL, SIGTERM and SIGHUP to `hfuzzy-nav launch`, timed to
every node gone. Graph faults: odometry stalled (SIGSTOP), the plant restarted
(/clock back to 0), a second cmd_vel publisher, a second launch on the domain,
a 1,000,000-pose path, each timed or measured against ground truth. Topic
faults: hostile messages on every input while the S-curve runs, checking that
no node publishes a non-finite or out-of-range value and that tracking stays
within 10 % of a fault-free run. Injected messages carry a mark, so they are
told apart from what the nodes publish."""
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import rclpy

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.fault_watch import Watch
from hfuzzy_nav.ros.graph import PARENT_PID_ENV
from hfuzzy_nav.ros.spin_thread import SpinThread
from hfuzzy_nav.launching.launcher import (NodeProcess, command_line, pid_alive, stop_processes,
                                       write_run_params)
from hfuzzy_nav.core.robot import load_robot

MOVING_MPS = 0.2          # the robot counts as under way above this speed
OBSERVE_S = 3.0           # how long a node fault is watched


class Observer:
    """A Watch spun in a thread of its own, in a context of its own."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=['--ros-args', '-p', 'use_sim_time:=true'])
        self.watch = Watch(self.context, load_robot().supply_voltage_V)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.watch)
        self.spinner = SpinThread(self.executor, 'observer')

    def close(self):
        if self.spinner.stop():
            self.watch.destroy_node()
        rclpy.try_shutdown(context=self.context)


def wait_for(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise HfuzzyError(f'timed out after {timeout_s:.0f} s waiting for {what}')
        time.sleep(0.02)


@contextmanager
def tracking_graph(log_dir):
    """(the node processes by name, the watch) of the S-curve's graph, once the
    robot is under way; every process stopped at the end."""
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
        yield procs, watch
    finally:
        stop_processes(list(procs.values()))
        observer.close()


# A nav_msgs/Path of argv[1] poses, built as bytes (a PoseStamped with an empty
# frame is 72 bytes, a multiple of the CDR alignment, so the poses repeat byte
# for byte) and published once on reference_path from a process of its own,
# which waits for a kill.
HUGE_PATH_PUBLISHER = """
import struct, sys, time
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.serialization import serialize_message
poses = int(sys.argv[1])
one = Path()
one.header.frame_id = 'odom'
one.poses = [PoseStamped()]
raw = serialize_message(one)
at = 4 + 8 + 4 + 8          # encapsulation, stamp, 'odom' with its length and NUL, padded
assert struct.unpack_from('<I', raw, at)[0] == 1 and len(raw) - at - 4 == 72
huge = raw[:at] + struct.pack('<I', poses) + raw[at + 4:] * poses
rclpy.init()
node = rclpy.create_node('oversized_path')
# volatile: the steering's transient-local subscription does not match it (quietly)
pub = node.create_publisher(Path, 'reference_path', 1, event_callbacks=PublisherEventCallbacks(
    incompatible_qos=lambda _event: None))
while pub.get_subscription_count() == 0:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(1.0)             # the reader's side of the match too, most times
print('publishing', flush=True)
pub.publish(huge)
time.sleep(30.0)            # reliable: a reader that matched late gets it resent; killed once seen
"""
HUGE_PATH_POSES = 1_000_000


def oversized_path(log_dir):
    """A 1,000,000-pose path (72 MB) on reference_path while the robot tracks
    the S-curve; returns a row with the longest gap between cmd_vel messages."""
    with tracking_graph(log_dir) as (procs, watch):
        quiet = time.monotonic()
        time.sleep(OBSERVE_S)
        usual = watch.longest_cmd_gap(quiet)     # the same graph without the fault
        publisher = subprocess.Popen([sys.executable, '-c', HUGE_PATH_PUBLISHER,
                                      str(HUGE_PATH_POSES)], stdout=subprocess.PIPE, text=True)
        try:
            if publisher.stdout.readline().strip() != 'publishing':
                raise HfuzzyError('the path publisher did not start')
            t0 = time.monotonic()
            time.sleep(OBSERVE_S)
        finally:
            publisher.kill()
            publisher.wait(10)
        refused = 'refused: 1000000 poses' in procs['fuzzy_steering'].log_path.read_text(
            errors='replace')
        return {'fault': f'a {HUGE_PATH_POSES:,}-pose reference_path (72 MB) while tracking',
                'longest_cmd_vel_gap_s': watch.longest_cmd_gap(t0), 'refused': refused,
                'longest_cmd_vel_gap_before_s': usual,
                'still_tracking': watch.speed() > MOVING_MPS, 'distance_after_m': None,
                'reaction': 'refused from its pose count, received in a participant of its own: '
                            'the path followed goes on'}


def odometry_stall(stall_s, log_dir):
    """Stop odometry (SIGSTOP) for stall_s while the robot tracks, then let it
    go on; its error against the ground truth before the stall and once it
    has caught up (1 s after)."""
    with tracking_graph(log_dir) as (procs, watch):
        odometry = procs['odometry']
        before = watch.odom_error_m(time.monotonic())
        os.kill(odometry.pid, signal.SIGSTOP)
        try:
            time.sleep(stall_s)
        finally:
            os.kill(odometry.pid, signal.SIGCONT)
        time.sleep(1.0)
        after = watch.odom_error_m(time.monotonic())
        log = odometry.log_path.read_text(errors='replace')
        bridged = re.search(r'a gap of \S+ s bridged', log) is not None
        return {'fault': f'odometry stalled {stall_s:g} s (SIGSTOP) while tracking',
                'odom_error_before_m': before, 'odom_error_after_m': after,
                'bridged': bridged, 'distance_after_m': None,
                'reaction': 'the travel across the gap integrated from the absolute encoder '
                            'angles: the queued readings, or one arc over a gap past max_gap_s'}


def plant_restart(log_dir):
    """Stop the simulated base (SIGINT) and start it again while the robot
    tracks: its /clock starts again from 0. How far the new robot goes in the
    3 s after it is up (the old timed path must not be driven again)."""
    with tracking_graph(log_dir) as (procs, watch):
        old = procs['diff_drive_sim']
        old.stopping = True
        stop_processes([old])
        restarted = NodeProcess(old.name, old.cmd, Path(log_dir) / 'diff_drive_sim.restarted.log',
                                dict(os.environ, **{PARENT_PID_ENV: str(os.getpid())}))
        procs['diff_drive_sim'] = restarted
        t0 = time.monotonic()
        wait_for(lambda: watch.truth and watch.truth[-1][0] > t0, 30.0, 'the restarted base')
        up = time.monotonic()
        time.sleep(OBSERVE_S)
        log = procs['fuzzy_steering'].log_path.read_text(errors='replace')
        return {'fault': 'the simulated base restarted (its /clock back to 0) while tracking',
                'distance_after_m': watch.distance_since(up),
                'path_dropped': 'the path timed on the old clock dropped' in log,
                'reaction': 'the clock jumped back: steering stops and drops the path timed on '
                            'the old clock, odometry restarts its encoder gate'}


def rogue_cmd_vel(log_dir):
    """A second publisher floods cmd_vel at up to 5 kHz while the robot tracks."""
    with tracking_graph(log_dir) as (procs, watch):
        t0 = time.monotonic()
        watch.start_rogue_cmd_vel()
        try:
            time.sleep(OBSERVE_S)
        finally:
            watch.stop_rogue()
        rate = watch.rogue_sent / OBSERVE_S
        log = procs['velocity_controller'].log_path.read_text(errors='replace')
        return {'fault': f'a second cmd_vel publisher at {rate:,.0f} Hz while tracking',
                'time_to_0V_s': watch.zero_since(t0, 'applied'),
                'distance_after_m': watch.distance_since(t0),
                'named_in_log': re.search(r'\d+ publishers on \S*cmd_vel', log) is not None,
                'reaction': 'two publishers on cmd_vel: velocity_controller stops (ERROR on '
                            '/diagnostics, a log line naming the topic)'}


def second_launch(log_dir):
    """`hfuzzy-nav launch` on the domain a graph of the same names runs on."""
    with tracking_graph(log_dir) as (_procs, watch):
        t0 = time.monotonic()
        second = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'launch', 's_curve',
                                 '--duration', '5', '--log-dir', str(Path(log_dir) / 'second')],
                                capture_output=True, text=True, timeout=120)
        took = time.monotonic() - t0
        lines = second.stderr.strip().splitlines()
        return {'fault': 'a second hfuzzy-nav launch on the same ROS_DOMAIN_ID',
                'refused': second.returncode == 2 and len(lines) == 1
                and 'already runs' in lines[0],
                'time_to_refusal_s': took, 'still_tracking': watch.speed() > MOVING_MPS,
                'distance_after_m': None,
                'reaction': 'refused before starting anything: one line naming the domain'}


def node_fault(victim, log_dir, twin=False):
    """Kill `victim` (SIGKILL) while the robot tracks the S-curve; returns a row.
    With `twin`, a second publisher republishes the last joint_states from 1 s
    before the kill on (a dead driver's twin)."""
    with tracking_graph(log_dir) as (procs, watch):
        if twin:
            watch.start_twin()
            time.sleep(1.0)
        t0 = time.monotonic()
        procs[victim].proc.send_signal(signal.SIGKILL)
        procs[victim].stopping = True
        time.sleep(OBSERVE_S)
        series = 'commanded' if victim == 'diff_drive_sim' else 'applied'
        to_zero = watch.zero_since(t0, series)
        fault = f'{victim} killed (SIGKILL)' + (', a twin republishing its joint_states'
                                                if twin else '')
        return {'fault': fault, 'time_to_0V_s': to_zero,
                # with the plant dead there is no robot to move
                'distance_after_m': None if victim == 'diff_drive_sim' else watch.distance_since(t0),
                'reaction': REACTIONS['twin' if twin else victim]}


REACTIONS = {
    'velocity_controller': "diff_drive_sim's command_timeout_s: 0 V at the motors",
    'fuzzy_steering': "velocity_controller's cmd_vel_timeout_s: 0 V",
    'odometry': "no odom, no cmd_vel: velocity_controller's cmd_vel_timeout_s: 0 V",
    'diff_drive_sim': "no joint_states: velocity_controller's encoder_timeout_s: 0 V",
    'path_publisher': 'none needed: the path is latched, tracking goes on',
    'twin': 'two publishers on joint_states: velocity_controller stops at once, and '
            'refuses the twin once alone',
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


# The hostile inputs come from a second publisher (the observer) on each topic:
# these runs declare those topics shared, so that what they test is what the
# nodes do with bad values (a second publisher on its own stops the robot, the
# campaign's `twin` case).
SHARED_FOR_INJECTION = {
    'velocity_controller': ['cmd_vel', 'joint_states'],
    'odometry': ['joint_states'],
    'fuzzy_steering': ['odom', 'cmd_vel_in'],
    'diff_drive_sim': ['wheel_voltages'],
}


def shared_inputs_params_file(path):
    """The default params file with SHARED_FOR_INJECTION added; returns path."""
    import yaml
    from hfuzzy_nav.core.config import load_yaml
    from hfuzzy_nav.ros import graph
    data = load_yaml(graph.default_params_file()) or {}
    for name, topics in SHARED_FOR_INJECTION.items():
        data.setdefault(f'/**/{name}', {'ros__parameters': {}})['ros__parameters'][
            'shared_inputs'] = topics
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(yaml.safe_dump(data))
    return path


def topic_faults(log_dir, duration_s=12.0):
    """The S-curve with and without hostile inputs; returns a row with both errors."""
    from hfuzzy_nav.launching.launcher import Launch
    params = shared_inputs_params_file(Path(log_dir) / 'shared_inputs.params.yaml')
    results = {}
    for injecting in (False, True):
        observer = Observer()
        try:
            observer.watch.injecting = injecting
            launch = Launch('s_curve', duration_s=duration_s, progress=lambda m: None,
                            params_file=params,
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
    progress('a twin on joint_states, then the plant killed ...')
    rows.append(node_fault('diff_drive_sim', work / 'twin', twin=True))
    for sig in (signal.SIGKILL, signal.SIGTERM, signal.SIGHUP):
        progress(f'{signal.Signals(sig).name} to the launcher ...')
        rows.append(launcher_fault(sig, work / f'launcher_{sig}'))
    for stall_s in (1.5, 10.0):
        progress(f'odometry stalled {stall_s:g} s ...')
        rows.append(odometry_stall(stall_s, work / f'stall_{stall_s:g}'))
    progress('the simulated base restarted ...')
    rows.append(plant_restart(work / 'restart'))
    progress('a rogue cmd_vel publisher ...')
    rows.append(rogue_cmd_vel(work / 'rogue'))
    progress('a second launch on the same domain ...')
    rows.append(second_launch(work / 'second_launch'))
    progress(f'a {HUGE_PATH_POSES:,}-pose path while tracking ...')
    rows.append(oversized_path(work / 'oversized_path'))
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
            if 'named_in_log' in r and not r['named_in_log']:
                measured += '; NOT named in the log'
        elif 'longest_cmd_vel_gap_s' in r:
            measured = (f"longest cmd_vel gap {num(r['longest_cmd_vel_gap_s'], 's')} "
                        f"({num(r['longest_cmd_vel_gap_before_s'], 's')} in the {OBSERVE_S:g} s before); "
                        f"{'refused' if r['refused'] else 'NOT refused'}, "
                        f"{'still tracking' if r['still_tracking'] else 'NOT tracking'}")
        elif 'odom_error_before_m' in r:
            def mm(v):
                return 'n/a' if v is None else f'{v * 1000:.1f} mm'
            measured = (f"odom off the truth {mm(r['odom_error_before_m'])} before, "
                        f"{mm(r['odom_error_after_m'])} 1 s after"
                        + ('; bridged a gap (WARN)' if r['bridged'] else ''))
        elif 'path_dropped' in r:
            measured = (f"{'path dropped' if r['path_dropped'] else 'path NOT dropped'}; the new "
                        f"robot went {num(r['distance_after_m'], 'm')} in {OBSERVE_S:g} s")
        elif 'time_to_refusal_s' in r:
            measured = (f"{'refused' if r['refused'] else 'NOT refused'} after "
                        f"{num(r['time_to_refusal_s'], 's')}; the running graph "
                        f"{'still tracking' if r['still_tracking'] else 'NOT tracking'}")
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
