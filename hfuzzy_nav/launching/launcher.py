"""`hfuzzy-nav launch`: the node graph as separate processes, without
ros2 launch. Starts the nodes, publishes the scenario's path, watches the
run, stops every process by its PID, and reports the metrics."""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from hfuzzy_nav.core.config import load_yaml
from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.core.scenarios import MAX_DURATION_S
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.graph import OVERLOAD_RATIO, PARENT_PID_ENV

RECORD_BEFORE_START = ('joint_states', 'ground_truth/odom', 'odom', 'cmd_vel', 'wheel_voltages')
STARTUP_TIMEOUT_S = 60.0
# Before it starts anything, the launcher looks for nodes of the same names on
# its domain (another run). Measured from a fresh process under a loaded
# machine: a running graph's topics show in 0.0-0.9 s, its node names in
# 0.0-2.9 s (NOTES: one discovery in three waits 2-2.5 s for the peer's
# periodic announcement; a 1 s look missed a running graph in 3 of 11
# runs of test_shared_graph here). So it looks CLASH_CHECK_S, and up to CLASH_CONFIRM_S
# when one of this run's topics is already there.
CLASH_CHECK_S = 3.0
CLASH_CONFIRM_S = 5.0
ANSWER_TIMEOUT_S = 3.0      # a loaded node's parameter service, per clashing name
STOP_TIMEOUT_S = 5.0


def write_run_params(path, launched):
    """The per-run parameter file: each node's plan parameters in its own section."""
    doc = {f'/**/{n.name}': {'ros__parameters': dict(n.parameters)} for n in launched}
    Path(path).write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def command_line(launched, run_params):
    """`python -m MODULE --ros-args ...` for one LaunchedNode: its params files,
    then the run's file with its plan parameters, then its remaps."""
    cmd = [sys.executable, '-m', launched.module, '--ros-args']
    if launched.namespace:
        cmd += ['-r', f'__ns:={launched.namespace}']
    for f in launched.params_files:
        cmd += ['--params-file', str(f)]
    cmd += ['--params-file', str(run_params)]
    for src, dst in launched.remaps:
        cmd += ['-r', f'{src}:={dst}']
    return cmd


class NodeProcess:
    def __init__(self, name, cmd, log_path, env):
        self.name, self.cmd, self.log_path = name, cmd, Path(log_path)
        self.log = open(self.log_path, 'wb')
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, env=env,
                                     stdin=subprocess.DEVNULL)
        self.pid = self.proc.pid
        self.stopping = False

    def died(self):
        """The exit code if it ended without being asked to, else None."""
        code = self.proc.poll()
        return None if code is None or self.stopping else code

    def tail(self, lines=8):
        self.log.flush()
        try:
            text = self.log_path.read_text(errors='replace').strip().splitlines()
        except OSError:
            return ''
        return '\n'.join(text[-lines:])


def pid_alive(pid):
    """Whether process `pid` runs (a zombie, not yet reaped, counts as gone)."""
    try:
        state = Path(f'/proc/{pid}/stat').read_text().split()[2]
    except OSError:
        return False
    return state != 'Z'


def check_stopped(codes, log_dir, progress, exempt=()):
    """Raise for a node (other than those in `exempt`) that did not end
    cleanly when stopped; one whose DDS teardown hung after its cleanup is
    reported through `progress` only (its stop commands had gone out)."""
    for name, code in codes.items():
        if name in exempt or code in (0, -signal.SIGINT):
            continue
        log = Path(log_dir) / f'{name}.log'
        if code == graph.TEARDOWN_HUNG_EXIT:
            progress(f'warning: node {name} hung tearing DDS down after its cleanup, and exited '
                     f'without it (stacks in {log})')
            continue
        raise HfuzzyError(f'node {name} exited with status {code} when stopped (log: {log})')


def stop_processes(procs, timeout_s=STOP_TIMEOUT_S):
    """SIGINT every process, then SIGTERM, then SIGKILL; returns {name: exit code}.
    Before the SIGKILL, SIGUSR1: a node prints its threads' stacks to its log."""
    for p in procs:
        p.stopping = True
        if p.proc.poll() is None:
            p.proc.send_signal(signal.SIGINT)
    for sig, wait_s in ((signal.SIGTERM, timeout_s), (signal.SIGKILL, 2.0), (None, 5.0)):
        deadline = time.monotonic() + wait_s
        for p in procs:
            try:
                p.proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        alive = [p for p in procs if p.proc.poll() is None]
        if not alive or sig is None:
            break
        if sig == signal.SIGKILL:
            for p in alive:
                p.proc.send_signal(signal.SIGUSR1)
            time.sleep(0.5)
        for p in alive:
            p.proc.send_signal(sig)
    for p in procs:
        p.log.close()
    return {p.name: p.proc.returncode for p in procs}


class Launch:
    """One run of the graph; `run()` returns a result dict."""

    def __init__(self, scenario_name, controller='paper', namespace='', rate=1.0,
                 duration_s=None, params_file=None, log_dir=None, progress=print,
                 record_dir=None, robot_file=None):
        self.robot_file = str(robot_file) if robot_file else ''
        from hfuzzy_nav.core.presets import load_preset
        from hfuzzy_nav.core.scenarios import load_scenario
        self.scenario = load_scenario(scenario_name)
        self.controller = controller
        self.preset = load_preset(controller)
        try:
            self.namespace = graph.normalise_namespace(namespace)
        except ValueError as exc:
            raise HfuzzyError(f'--namespace: {exc}') from None
        self.rate = graph.node('diff_drive_sim').schema.by_name['real_time_factor'].check(
            rate, '--rate', 'real_time_factor')
        if duration_s is not None and not 0.0 < duration_s <= MAX_DURATION_S:
            raise HfuzzyError(f'--duration: must be in (0, {MAX_DURATION_S:g}] s, got {duration_s}')
        self.duration_s = duration_s or self.scenario.duration_s
        self.params_file = Path(params_file) if params_file else graph.default_params_file()
        if not self.params_file.is_file():
            raise HfuzzyError(f'{self.params_file}: params file not found')
        params = load_yaml(self.params_file)
        graph.check_params_file(params, self.params_file)
        # The frame fuzzy_steering follows paths in, as the params file sets it.
        self.path_frame = next((body['ros__parameters'].get('frame_id') for section, body
                                in params.items() if str(section).endswith('fuzzy_steering')
                                and 'frame_id' in body['ros__parameters']),
                               graph.node('fuzzy_steering').schema.by_name['frame_id'].default)
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix='hfuzzy_launch_'))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.progress = progress
        self.record_dir = Path(record_dir).resolve() if record_dir else None
        if self.record_dir and self.record_dir.exists() and any(self.record_dir.iterdir()):
            raise HfuzzyError(f'--record {self.record_dir}: already exists and is not empty')
        self.procs = []
        self.spinner = None           # the monitor's SpinThread, while run() runs

    def graph_args(self, stats_file):
        # The path waits for fuzzy_steering and the monitor (and the recorder).
        return graph.GraphArgs(scenario=self.scenario.source, controller=str(self.controller),
                               namespace=self.namespace, params_file=str(self.params_file),
                               real_time_factor=self.rate,
                               record=str(self.record_dir) if self.record_dir else '',
                               min_subscribers=3 if self.record_dir else 2,
                               stats_file=str(stats_file), robot_file=self.robot_file)

    def start(self, launched, run_params):
        # The nodes stop themselves should this process die without stopping them (SIGKILL).
        env = dict(os.environ, **{PARENT_PID_ENV: str(os.getpid())})
        proc = NodeProcess(launched.name, command_line(launched, run_params),
                           self.log_dir / f'{launched.name}.log', env)
        self.procs.append(proc)
        return proc

    def refuse_a_clash(self, monitor, launched):
        """An HfuzzyError if nodes of the names this run would start already run
        on the domain: two graphs on one domain talk to each other silently."""
        ours = {f"{n.namespace.rstrip('/')}/{n.name}" for n in launched}
        our_topics = {f"{self.namespace.rstrip('/')}/{t}" for t in RECORD_BEFORE_START}
        start = time.monotonic()
        end = start + CLASH_CHECK_S
        ghosts = set()
        while time.monotonic() < end:
            if any(monitor.count_publishers(t) for t in our_topics):
                end = start + CLASH_CONFIRM_S    # someone publishes here: wait for its names
            present = {f"{ns.rstrip('/')}/{name}"
                       for name, ns in monitor.get_node_names_and_namespaces()}
            clash = sorted((ours & present) - ghosts)
            # A node killed outright stays in discovery until its lease ends (20 s):
            # only a node that answers is another run's.
            ghosts.update(n for n in clash if not self.answers(monitor, n))
            clash = [n for n in clash if n not in ghosts]
            if clash:
                domain = os.environ.get('ROS_DOMAIN_ID') or '0'
                raise HfuzzyError(f'ROS domain {domain} already runs {", ".join(clash)}: another '
                                  'graph? Set ROS_DOMAIN_ID to a free domain, or give this run '
                                  '--namespace')
            # No early end when only ghosts are seen: a live run of the same names
            # may not be discovered yet (a ghost's name hides its twin's answer).
            time.sleep(0.05)

    @staticmethod
    def answers(monitor, name, timeout_s=ANSWER_TIMEOUT_S):
        """Whether the node `name` answers a get_parameters call within timeout_s."""
        from rcl_interfaces.srv import GetParameters
        client = monitor.create_client(GetParameters, f'{name}/get_parameters')
        try:
            if not client.wait_for_service(timeout_sec=timeout_s):
                return False
            future = client.call_async(GetParameters.Request(names=['use_sim_time']))
            end = time.monotonic() + timeout_s
            while not future.done() and time.monotonic() < end:
                time.sleep(0.01)
            return future.done()
        finally:
            monitor.destroy_client(client)

    def check_alive(self):
        if self.spinner is not None:
            self.spinner.check()
        for p in self.procs:
            code = p.died()
            if code is not None:
                raise NodeDied(p, code)

    def run(self):
        import rclpy
        from hfuzzy_nav.ros.launch_monitor import RunMonitor
        from hfuzzy_nav.ros.spin_thread import SpinThread
        stats_file = self.log_dir / 'diff_drive_sim_stats.json'
        launched = graph.plan(self.graph_args(stats_file), self.scenario)
        run_params = write_run_params(self.log_dir / 'run.params.yaml', launched)
        phases = {phase: [n for n in launched if n.phase == phase]
                  for phase in ('graph', 'recorder', 'path')}
        context = rclpy.Context()
        rclpy.init(context=context, args=['--ros-args', '-p', 'use_sim_time:=true']
                   + (['-r', f'__ns:={self.namespace}', '-r', f'/clock:={self.namespace}/clock']
                      if self.namespace else []))
        monitor = RunMonitor(context, self.path_frame)
        handlers = {sig: signal.signal(sig, _interrupted) for sig in (signal.SIGTERM, signal.SIGHUP)}
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(monitor)
        spinner = self.spinner = SpinThread(executor, 'monitor')
        try:
            self.refuse_a_clash(monitor, phases['graph'] + phases['recorder'] + phases['path'])
            for n in phases['graph'] + phases['recorder']:
                self.start(n, run_params)
            self.progress(f'started {", ".join(f"{p.name} (pid {p.pid})" for p in self.procs)}')
            self.wait_until(lambda: monitor.graph_ready([n.name for n in phases['graph']]),
                            STARTUP_TIMEOUT_S, 'the nodes to come up')
            if self.record_dir:
                self.wait_until(lambda: monitor.subscribed('recorder', RECORD_BEFORE_START),
                                STARTUP_TIMEOUT_S, 'the recorder to subscribe')
            for n in phases['path']:
                path_proc = self.start(n, run_params)
                self.progress(f'started {path_proc.name} (pid {path_proc.pid})')
            self.wait_until(lambda: monitor.start_s is not None, STARTUP_TIMEOUT_S,
                            'the reference path')
            start = monitor.start_s
            end = start + self.duration_s
            self.progress(f'tracking {self.scenario.name} ({self.scenario.mode} mode) with the '
                          f'{self.preset.name} controller for {self.duration_s:.1f} s at rate {self.rate}')
            window_wall0 = None
            last_print = 0.0
            while True:
                self.check_alive()
                now = monitor.sim_now_s()
                if window_wall0 is None and now >= start:
                    window_wall0 = time.monotonic()
                    monitor.mark_window()
                if now >= end:
                    break
                if time.monotonic() - last_print >= 1.0 and now >= start:
                    last_print = time.monotonic()
                    self.progress(f'  t={now - start:5.1f}/{self.duration_s:.1f} s  '
                                  f'position error {monitor.current_error_m():.3f} m')
                time.sleep(0.02)
            wall = time.monotonic() - window_wall0
            counts = monitor.window_counts()
        finally:
            codes = stop_processes(self.procs)
            if spinner.stop():
                monitor.destroy_node()
            rclpy.try_shutdown(context=context)
            for sig, handler in handlers.items():
                signal.signal(sig, handler)
        check_stopped(codes, self.log_dir, self.progress)
        return self.result(monitor, start, end, wall, counts, stats_file)

    def wait_until(self, condition, timeout_s, what):
        deadline = time.monotonic() + timeout_s
        while not condition():
            self.check_alive()
            if time.monotonic() > deadline:
                raise HfuzzyError(f'timed out after {timeout_s:.0f} s waiting for {what} '
                                  f'(logs in {self.log_dir})')
            time.sleep(0.05)

    def result(self, monitor, start, end, wall, counts, stats_file):
        metrics = monitor.metrics(start, end, wall)
        rates = {topic: n / wall for topic, n in counts.items()}
        try:
            stats = json.loads(Path(stats_file).read_text())
        except (OSError, ValueError):
            stats = {}
        out = {'metrics': metrics, 'rates_hz': rates, 'plant': stats,
               'scenario': self.scenario.name, 'controller': self.preset.name,
               'namespace': self.namespace, 'log_dir': str(self.log_dir),
               'warnings': overload_warnings(metrics['sim_duration_s'] / wall, self.rate, stats,
                                             self.preset.sample_time_s)}
        if self.record_dir:
            from hfuzzy_nav.bags.bag import BagReader, warn_stderr
            out['bag'] = str(self.record_dir)
            out['bag_counts'] = BagReader(self.record_dir, warn=warn_stderr).counts()
        return out


def _interrupted(signum, _frame):
    raise KeyboardInterrupt(f'signal {signum}')   # unwinds into stop_processes


def overload_warnings(achieved_rate, requested_rate, loop_stats, sample_time_s):
    """What says the graph could not keep up: the real-time factor below 90 % of
    the one asked for, or the control cycle's p99 above half the sample time."""
    out = []
    if achieved_rate < OVERLOAD_RATIO * requested_rate:
        out.append(f'the graph fell behind: real-time factor {achieved_rate:.2f} of '
                   f'{requested_rate:g} requested')
    p99 = loop_stats.get('latency_p99_ms')
    if p99 is not None and p99 > 0.5e3 * sample_time_s:
        out.append(f'control cycle p99 {p99:.1f} ms is over half the {sample_time_s * 1e3:g} ms '
                   'sample time')
    return out


class NodeDied(HfuzzyError):
    def __init__(self, proc, code):
        tail = proc.tail()
        super().__init__(f'node {proc.name} (pid {proc.pid}) died with status {code}'
                         + (f': {tail.splitlines()[-1]}' if tail else ''))
        self.node_name, self.code = proc.name, code


def format_rates(result):
    lines = ['achieved rates (messages per wall second):']
    for topic, hz in sorted(result['rates_hz'].items()):
        lines.append(f'  {topic:<20} {hz:7.1f} Hz')
    st = result.get('plant') or {}
    if st.get('replies'):
        lines.append(f"joint_states -> wheel_voltages latency: p50 {st['latency_p50_ms']:.2f} ms, "
                     f"p99 {st['latency_p99_ms']:.2f} ms, max {st['latency_max_ms']:.2f} ms "
                     f"over {st['replies']} cycles; {st['late_replies']} late")
    return '\n'.join(lines)


def report_launch(result, json_path=None):
    """Print the metrics, rates, loop latency and recorded counts; write JSON."""
    from hfuzzy_nav.core.metrics import format_table
    from hfuzzy_nav.reports.result_files import write_json
    print(format_table(result['metrics'], f'{result["scenario"]} with the {result["controller"]} '
                                          'controller, node graph over DDS'))
    print(format_rates(result))
    for warning in result['warnings']:
        print(f'warning: {warning}')
    if result.get('bag'):
        print(f"recorded {result['bag']}:")
        for topic, n in sorted(result['bag_counts'].items()):
            print(f'  {topic:<32} {n:8d}')
    if json_path:
        write_json(json_path, dict(result['metrics'], scenario=result['scenario'],
                                   controller=result['controller'], rates_hz=result['rates_hz'],
                                   loop=result['plant'], warnings=result['warnings']))
        print(f'metrics: {json_path}')
