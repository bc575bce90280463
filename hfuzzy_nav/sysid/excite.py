"""`hfuzzy-nav excite`: drive a base with the excitation node's voltage
profile and record what identification needs. With --sim the simulated base
(diff_drive_sim on wall time, no /clock) is started too; without it only the
excitation node (and the recorder) start, for a real base whose driver takes
wheel_voltages and publishes joint_states. The processes are the launcher's
(NodeProcess, a per-run params file, stopped by PID); the excitation node
ends by itself after its profile, having sent 0 V."""
import os
import signal
import tempfile
import time
from pathlib import Path

from hfuzzy_nav.core.config import load_yaml
from hfuzzy_nav.core.errors import ConfigError, HfuzzyError
from hfuzzy_nav.core.excitation_profiles import Excitation
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.graph import PARENT_PID_ENV, LaunchedNode
from hfuzzy_nav.launching.launcher import (NodeProcess, check_stopped, command_line, stop_processes,
                                          write_run_params)

RECORDED_TOPICS = ('wheel_voltages', 'wheel_voltages_applied', 'joint_states')
STARTUP_TIMEOUT_S = 60.0      # the node waits for joint_states and its subscribers this long at most
END_MARGIN_S = 10.0
EXIT_TRIPPED = 3              # ros.excitation's status when a speed limit stopped the profile


def plant_provenance(params_file, data, profile):
    """The recorder's provenance of an --sim excitation: the profile, and the
    robot the simulated base runs (config/robot.yaml under the params file's
    `/**` and diff_drive_sim sections, in file order), which identify then
    compares with what it fits."""
    from hfuzzy_nav.core import provenance
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA, load_robot_dict
    from hfuzzy_nav.core.schema import flatten
    robot = flatten(load_robot_dict()[0])
    for section, body in data.items():
        if str(section).rsplit('/', 1)[-1] in ('**', '*', 'diff_drive_sim'):
            robot.update({k: v for k, v in flatten(body['ros__parameters']).items() if k in robot})
    return provenance.make('excitation', profile or 'default',
                           ROBOT_SCHEMA.check_flat(robot, f'{params_file}: diff_drive_sim'))


def _interrupted(signum, _frame):
    raise KeyboardInterrupt(f'signal {signum}')   # unwinds into stop_processes


def excitation_parameters(profile, amplitude_V, duration_s):
    """The node's parameters for these options, checked against its schema and the profile."""
    schema = graph.node('excitation').schema.by_name
    values = {}
    for name, flag, value in (('profile', '--profile', profile),
                              ('amplitude_V', '--amplitude-V', amplitude_V),
                              ('duration_s', '--duration', duration_s)):
        if value is None:
            continue
        try:
            values[name] = schema[name].check(value, flag, name)
        except ConfigError as exc:
            raise HfuzzyError(f'{flag}: {exc.reason}') from None
    full = {k: values.get(k, schema[k].default) for k in schema}
    try:
        Excitation(full['profile'], full['amplitude_V'], full['duration_s'],
                   differential_share=full['differential_share'], hold_s=full['hold_s'],
                   start_hz=full['chirp_start_hz'], end_hz=full['chirp_end_hz'],
                   bit_s=full['bit_s'], seed=full['seed'])
    except ValueError as exc:
        raise HfuzzyError(f'excitation: {exc}') from None
    return values, full['duration_s']


class Excite:
    """One excitation run; `run()` returns {'bag', 'bag_counts', 'log_dir', 'status'}."""

    def __init__(self, profile=None, amplitude_V=None, duration_s=None, record_dir=None, sim=False,
                 params_file=None, log_dir=None, progress=print):
        self.parameters, self.duration_s = excitation_parameters(profile, amplitude_V, duration_s)
        self.sim = sim
        self.params_file = Path(params_file) if params_file else graph.default_params_file()
        if not self.params_file.is_file():
            raise HfuzzyError(f'{self.params_file}: params file not found')
        params = load_yaml(self.params_file)
        graph.check_params_file(params, self.params_file)
        self.provenance = plant_provenance(self.params_file, params, profile) if sim else ''
        self.record_dir = Path(record_dir).resolve() if record_dir else None
        if self.record_dir and self.record_dir.exists() and any(self.record_dir.iterdir()):
            raise HfuzzyError(f'--record {self.record_dir}: already exists and is not empty')
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix='hfuzzy_excite_'))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.progress = progress
        self.procs = []

    def plan(self):
        """The LaunchedNodes of this run: [plant], [recorder], excitation."""
        files = (str(self.params_file),)

        def launched(name, parameters, phase='graph'):
            entry = graph.node(name)
            return LaunchedNode(entry.name, entry.module, entry.executable, '', files,
                                dict(parameters, use_sim_time=False), (), phase)
        out = []
        if self.sim:   # wall time: the excitation node's clock; the plant's own 0 V timeout applies
            out.append(launched('diff_drive_sim', {'publish_clock': False, 'real_time_factor': 1.0}))
        if self.record_dir:
            out.append(launched('recorder', {'output': str(self.record_dir),
                                             'topics': list(RECORDED_TOPICS),
                                             'provenance': self.provenance}, 'recorder'))
        # The profile starts once the base (and the recorder) listen to wheel_voltages.
        out.append(launched('excitation', dict(self.parameters,
                                               min_subscribers=1 + bool(self.record_dir))))
        return out

    def start(self, node, run_params):
        env = dict(os.environ, **{PARENT_PID_ENV: str(os.getpid())})
        proc = NodeProcess(node.name, command_line(node, run_params),
                           self.log_dir / f'{node.name}.log', env)
        self.procs.append(proc)
        return proc

    @staticmethod
    def check_alive(procs):
        """An HfuzzyError naming the first of `procs` that died."""
        for p in procs:
            code = p.died()
            if code is not None:
                raise HfuzzyError(f'node {p.name} (pid {p.pid}) died with status {code} '
                                  f'(log: {p.log_path})')

    def wait_for_the_recorder(self):
        """Until the recorder subscribes to the base's recorded topics (the
        plant's both; joint_states, and wheel_voltages_applied where some
        driver publishes it, on a real base), so that the bag holds the
        profile from its first step. wheel_voltages is the excitation node's
        own wait (min_subscribers)."""
        import rclpy
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node('excite_monitor', context=context)
        try:
            def missing():
                needed = ['/joint_states', '/wheel_voltages_applied']
                return [t for t in needed
                        if (self.sim or t == '/joint_states' or node.count_publishers(t))
                        and not any(i.node_name == 'recorder'
                                    for i in node.get_subscriptions_info_by_topic(t))]
            deadline = time.monotonic() + STARTUP_TIMEOUT_S
            while missing():
                self.check_alive(self.procs)
                if time.monotonic() > deadline:
                    raise HfuzzyError(f'the recorder did not subscribe to {", ".join(missing())} '
                                      f'within {STARTUP_TIMEOUT_S:g} s (no joint_states?); logs '
                                      f'in {self.log_dir}')
                time.sleep(0.05)
        finally:
            node.destroy_node()
            rclpy.shutdown(context=context)

    def run(self):
        nodes = self.plan()
        run_params = write_run_params(self.log_dir / 'run.params.yaml', nodes)
        handlers = {sig: signal.signal(sig, _interrupted) for sig in (signal.SIGTERM, signal.SIGHUP)}
        try:
            for n in nodes[:-1]:
                self.start(n, run_params)
            if self.record_dir:
                self.wait_for_the_recorder()
            self.start(nodes[-1], run_params)
            self.progress(f'started {", ".join(f"{p.name} (pid {p.pid})" for p in self.procs)}')
            self.progress(f"excitation: {self.parameters.get('profile', 'default')} profile for "
                          f'{self.duration_s:g} s once joint_states arrive')
            excitation = self.procs[-1]
            deadline = time.monotonic() + STARTUP_TIMEOUT_S + self.duration_s + END_MARGIN_S
            while excitation.proc.poll() is None:
                self.check_alive(self.procs[:-1])     # the excitation node ends by itself
                if time.monotonic() > deadline:
                    raise HfuzzyError('timed out waiting for the excitation to end (no joint_states '
                                      f'or no wheel_voltages subscriber?); logs in {self.log_dir}')
                time.sleep(0.05)
            status = excitation.proc.returncode
        finally:
            codes = stop_processes(self.procs)
            for sig, handler in handlers.items():
                signal.signal(sig, handler)
        check_stopped(codes, self.log_dir, self.progress, exempt=('excitation',))
        out = {'status': status, 'log_dir': str(self.log_dir), 'bag': None, 'bag_counts': {},
               'excitation_log': excitation.log_path.read_text(errors='replace').strip()}
        if self.record_dir:
            from hfuzzy_nav.bags.bag import BagReader, warn_stderr
            out['bag'] = str(self.record_dir)
            out['bag_counts'] = BagReader(self.record_dir, warn=warn_stderr).counts()
        return out


def report_excite(result):
    """Print what was recorded; an error when the excitation did not end cleanly."""
    if result['bag']:
        print(f"recorded {result['bag']}:")
        for topic, n in sorted(result['bag_counts'].items()):
            print(f'  {topic:<32} {n:8d}')
    print(f"logs: {result['log_dir']}")
    if result['status'] == EXIT_TRIPPED:
        raise HfuzzyError('the excitation stopped at a speed limit (0 V): '
                          + (result['excitation_log'].splitlines() or ['see its log'])[-1])
    if result['status'] != 0:
        raise HfuzzyError(f"the excitation node exited with status {result['status']} "
                          f"(log: {Path(result['log_dir']) / 'excitation.log'})")


def excite_command(profile, amplitude_V, duration_s, record_dir, sim, params_file=None, log_dir=None):
    report_excite(Excite(profile, amplitude_V, duration_s, record_dir, sim, params_file,
                         log_dir).run())
