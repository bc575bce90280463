"""Fixtures over DDS, and the two tiers (test/README.md).

`--fast` runs what starts no process and no DDS: a guard turns any attempt to
start one into a skip of that test, the modules in PROCESS_MODULES are not run
at all (their module fixtures start processes), and the tests in SLOW (they
start nothing but take long) are deselected. Markers: `slow`, `processes`.
"""
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from ros_harness import TestNode, isolate_dds  # noqa: E402

isolate_dds()  # before anything initialises DDS, and inherited by every child process

# Modules every test of which starts a process or DDS (most in a module
# fixture): in fast mode they are not run. Every fast run checks the other way
# round: a module all of whose tests skip there for starting one must be listed
# (and test_test_tiers.py that each listed one does start one in every test).
PROCESS_MODULES = {
    'test_bad_parameters.py',
    'test_bag_cli_errors.py',
    'test_colcon_build.py',
    'test_diagnostics.py',
    'test_diff_drive_base.py',
    'test_diff_drive_sim.py',
    'test_excitation_node.py',
    'test_excite_identify_loop.py',
    'test_faults.py',
    'test_follow_path.py',
    'test_goal_storm.py',
    'test_fuzzy_steering_node.py',
    'test_fuzzy_steering_paths.py',
    'test_input_faults.py',
    'test_namespaces.py',
    'test_odometry_node.py',
    'test_player.py',
    'test_raw_take.py',
    'test_recorded_run.py',
    'test_shared_graph.py',
    'test_shutdown_race.py',
    'test_spin_thread.py',
    'test_surface.py',
    'test_velocity_controller_drivers.py',
    'test_velocity_controller_node.py',
}

# Tests (node ids, or a whole module) that start nothing but take long, with
# the reason, measured by `--durations` (setup + call, 2 cores shared).
SLOW = {
    'test_bag_fuzz.py::test_no_damage_is_read_as_data_and_repair_keeps_every_intact_chunk':
        '21 s: 100 random damages of a 3000-message bag, each read and repaired',
    'test_bag_fuzz.py::test_a_damaged_record_length_does_not_skip_the_chunks_after_it':
        '11 s: 3 bit flips in the length fields at each chunk, each copy read back',
    'test_nearest.py::test_nearest_equals_a_search_over_every_segment':
        '2.3-6 s a scenario, 15-23 s for the 5: 12,000 points against a search over every segment',
}

# Modules whose tests time a live node graph (rates, latencies, tracking,
# reaction times). scripts/test runs the suite on two pytest-xdist workers, a
# module to a worker; these all go to one (the group `graph`), so that no two
# timed graphs ever share the two cores: the other worker runs the rest (and
# test_shutdown_race's untimed launches, niced). This group is the suite's
# critical path: 636 s of tests against the other worker's 598 s (measured,
# --durations=0, one fresh-clone run).
TIMED_GRAPH_MODULES = {
    'test_bag_repair.py', 'test_diagnostics.py', 'test_diff_drive_base.py',
    'test_diff_drive_sim.py', 'test_excitation_node.py', 'test_excite_identify_loop.py',
    'test_faults.py', 'test_follow_path.py', 'test_fuzzy_steering_node.py',
    'test_fuzzy_steering_paths.py', 'test_graph_end_to_end.py', 'test_namespaces.py',
    'test_odometry_node.py', 'test_player.py', 'test_recorded_run.py', 'test_robot_launch_file.py',
    'test_shared_graph.py', 'test_velocity_controller_drivers.py',
    'test_velocity_controller_node.py',
}

# The other worker's longest modules, seconds measured by --durations in one
# process: sent first (scripts/test keeps this order, --no-loadscope-reorder),
# so that the graph group's worker finds only short ones left when it is done.
LONG_MODULES = {
    'test_bag_fuzz.py': 53, 'test_batch_sim.py': 43, 'test_identification.py': 36,
    'test_goal_storm.py': 23, 'test_metrics_regression.py': 25, 'test_bad_parameters.py': 19,
    'test_tuning.py': 18, 'test_calibration.py': 17, 'test_nearest.py': 15, 'test_bench.py': 12,
    'test_identify_command.py': 12, 'test_bag_cli_errors.py': 10, 'test_shutdown_race.py': 30,
    'test_baselines.py': 16,
    'test_colcon_build.py': 87,   # with scripts/ros2-tools from scratch: setup + call, two workers
}

GUARD = 'fast tier: starts '  # every skip reason of the guard begins so


def pytest_addoption(parser):
    group = parser.getgroup('hfuzzy_nav tiers')
    group.addoption('--fast', action='store_true',
                    help='only the tests that start no process and no DDS and are not slow '
                         '(test/README.md)')
    group.addoption('--fast-audit', action='store_true',
                    help='with --fast: run the PROCESS_MODULES too, and fail if one of them has a '
                         'test that starts nothing (test_test_tiers.py)')


def pytest_configure(config):
    config.addinivalue_line('markers', 'slow: starts nothing but takes long (SLOW in conftest.py)')
    config.addinivalue_line('markers', 'processes: in PROCESS_MODULES: every test starts a '
                                       'process or DDS')
    if config.getoption('fast'):
        _Tiers(config)


def _module(nodeid):
    return nodeid.split('::', 1)[0].rsplit('/', 1)[-1]


def _slow_reason(item):
    name = _module(item.nodeid)
    test = item.nodeid.split('::', 1)[-1]
    for key in (f'{name}::{test}', f'{name}::{test.split("[", 1)[0]}', name):
        if key in SLOW:
            return SLOW[key]
    return None


@pytest.hookimpl(tryfirst=True)  # before -m and -k select by the markers
def pytest_collection_modifyitems(config, items):
    for item in items:
        reason = _slow_reason(item)
        if reason:
            item.add_marker(pytest.mark.slow(reason=reason))
        module = _module(item.nodeid)
        if module in PROCESS_MODULES:
            item.add_marker(pytest.mark.processes)
        item.add_marker(pytest.mark.xdist_group('graph' if module in TIMED_GRAPH_MODULES
                                                else module))

    def order(item):     # the graph group first, then the other modules longest first
        module = _module(item.nodeid)
        return module not in TIMED_GRAPH_MODULES, -LONG_MODULES.get(module, 0)
    items.sort(key=order)   # stable: a module's tests keep their order
    tiers = config.pluginmanager.get_plugin('hfuzzy_tiers')
    if tiers:
        tiers.select(config, items)


class _Tiers:
    """Fast mode: the guard, the deselection and the check of PROCESS_MODULES."""

    def __init__(self, config):
        self.audit = config.getoption('fast_audit')
        self.hit = None  # the guard's reason, if it refused something in the current test
        self.whole = Counter()  # module -> its fast-tier tests, as collected
        self.tests = Counter()  # module -> its tests that ran
        self.refused = Counter()  # module -> those the guard skipped
        self.problems = []
        self.guarded = []  # (owner, name, the original)
        config.pluginmanager.register(self, 'hfuzzy_tiers')
        self._install()

    # --- the guard
    def refuse(self, what):
        self.hit = GUARD + what + '; it runs without --fast'
        pytest.skip(self.hit, allow_module_level=True)

    def _install(self):
        import multiprocessing.process

        def guard(owner, name, what):
            def refused(*args, **kwargs):
                self.refuse(what)
            refused.__name__ = name
            refused.guarded = getattr(owner, name)
            setattr(owner, name, refused)
            self.guarded.append((owner, name, refused.guarded))

        guard(subprocess.Popen, '__init__', 'a process (subprocess)')
        guard(multiprocessing.process.BaseProcess, 'start', 'a process (multiprocessing)')
        for name in ('fork', 'forkpty', 'posix_spawn', 'posix_spawnp', 'system'):
            if hasattr(os, name):
                guard(os, name, f'a process (os.{name})')
        try:
            import rclpy
            import rclpy.context
        except ImportError:
            return
        guard(rclpy, 'init', 'DDS (rclpy.init)')
        guard(rclpy.context.Context, 'init', 'DDS (rclpy Context.init)')

    def pytest_unconfigure(self):
        for owner, name, original in reversed(self.guarded):
            setattr(owner, name, original)

    @pytest.hookimpl(tryfirst=True)
    def pytest_runtest_protocol(self, item):
        self.hit = None

    @pytest.hookimpl(wrapper=True)
    def pytest_runtest_makereport(self, item, call):
        report = yield
        if report.when == 'teardown':
            return report
        if self.hit and not report.skipped:
            # the guard's skip was caught (except BaseException, another thread): still a skip
            report.outcome = 'skipped'
            report.longrepr = (None, None, 'Skipped: ' + self.hit)
        if report.skipped and GUARD in str(report.longrepr):
            # at the test, not at the guard (-rs), also when a module fixture's skip is cached
            report.longrepr = (str(item.path), (item.location[1] or 0) + 1, report.longrepr[2])
        return report

    # --- what runs
    def select(self, config, items):
        keep, drop = [], []
        for item in items:
            name = _module(item.nodeid)
            if item.get_closest_marker('slow') or (name in PROCESS_MODULES and not self.audit):
                drop.append(item)
            else:
                keep.append(item)
                self.whole[name] += 1
        if drop:
            config.hook.pytest_deselected(items=drop)
            items[:] = keep

    def pytest_collection_finish(self, session):
        # modules of which only some tests run (-k, -m, --lf, node ids) are not checked
        selected = Counter(_module(item.nodeid) for item in session.items)
        by_id = any('::' in arg for arg in session.config.args)
        self.whole = Counter({m: n for m, n in self.whole.items()
                              if not by_id and selected[m] == n})

    def pytest_runtest_logreport(self, report):
        if report.when == 'setup' or (report.when == 'call' and report.skipped):
            name = _module(report.nodeid)
            if report.when == 'setup':
                self.tests[name] += 1
            if report.skipped and GUARD in str(report.longrepr):
                self.refused[name] += 1

    def pytest_sessionfinish(self, session):
        for name, n in sorted(self.whole.items()):
            if self.tests[name] != n:
                continue  # stopped early (-x)
            everything = self.refused[name] == n
            if everything and name not in PROCESS_MODULES:
                self.problems.append(f'{name}: every test starts a process or DDS: add it to '
                                     f'PROCESS_MODULES in test/conftest.py')
            elif name in PROCESS_MODULES and not everything:
                self.problems.append(f'{name}: {n - self.refused[name]} of its {n} tests start '
                                     f'nothing: remove it from PROCESS_MODULES in test/conftest.py')
        if self.problems and session.exitstatus == 0:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED

    def pytest_terminal_summary(self, terminalreporter):
        for line in self.problems:
            terminalreporter.write_line(f'tiers: {line}', red=True)


@pytest.fixture(scope='session')
def ros():
    import rclpy
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


@pytest.fixture
def probe(ros):
    node = TestNode()
    yield node
    node.destroy()


@pytest.fixture
def procs():
    """Node processes started by a test; all stopped by PID at its end."""
    started = []
    yield started
    for p in started:
        p.stop()
