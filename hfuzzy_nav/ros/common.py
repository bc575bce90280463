"""What every hfuzzy_nav node process shares: a base class (its parameters,
callbacks that cannot kill the spin, counted drops, /diagnostics at 1 Hz),
bounds on what arrives, and a main() that starts, spins and stops cleanly."""
import faulthandler
import functools
import math
import os
import signal
import sys
import threading
import traceback

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from hfuzzy_nav.core.config import load_yaml
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.input_sources import SourceLock
from hfuzzy_nav.ros.graph import PARENT_PID_ENV, TEARDOWN_HUNG_EXIT, domain_id_problem
from hfuzzy_nav.ros.parameters import StartupError, declare, refuse_unknown_overrides
from hfuzzy_nav.ros.qos import CONTROL_QOS

DIAGNOSTICS_PERIOD_S = 1.0
PARENT_CHECK_PERIOD_S = 0.5
SOURCE_CHECK_PERIOD_S = 0.1     # how often the publishers of each watched input are counted
SEQUENCE_UNSUPPORTED = 2 ** 63  # rmw gives UINT64_MAX where it has no sequence numbers
# The node's clock is stopped when it has not advanced for this long (steady
# time): above the /clock period of the slowest simulation (10 ms of sim time
# at real_time_factor 0.05 is 0.2 s), below the command timeouts' defaults.
CLOCK_STALL_S = 0.25
# Once a node's own cleanup (finalise: the stop commands, the files) is done,
# tearing DDS down may take this long before the node exits without it
# (graph.TEARDOWN_HUNG_EXIT, its stacks in the log); the launcher warns of it.
# A node has been seen to hang after SIGINT under load, until killed.
TEARDOWN_TIMEOUT_S = 3.0


def guarded(node, callback, what):
    """`callback` that logs (throttled) and counts an exception instead of
    raising it into the executor, which would end the spin and the node. It
    keeps the callback's signature: rclpy passes the MessageInfo only to
    callbacks that take two arguments."""
    @functools.wraps(callback)
    def call(*args):
        try:
            return callback(*args)
        except Exception as exc:  # noqa: BLE001 - one bad message must not stop the robot
            node.callback_errors += 1
            node.get_logger().error(f'{what} callback failed: {type(exc).__name__}: {exc} '
                                    f'({traceback.extract_tb(exc.__traceback__)[-1].name})',
                                    throttle_duration_sec=1.0)
    return call


class GuardedNode(LifecycleNode):
    """A node whose subscription and timer callbacks are guarded(). A lifecycle
    node underneath: only classes with `managed_capable` offer its services."""

    managed_capable = False

    def __init__(self, name, **kwargs):
        self.callback_errors = 0      # before Node.__init__, which subscribes /clock
        super().__init__(name, enable_communication_interface=self.managed_capable, **kwargs)

    def create_subscription(self, msg_type, topic, callback, qos_profile, **kwargs):
        return super().create_subscription(msg_type, topic, guarded(self, callback, topic),
                                           qos_profile, **kwargs)

    def create_timer(self, period_s, callback, **kwargs):
        return super().create_timer(period_s, guarded(self, callback, 'timer'), **kwargs)


class HfuzzyNode(GuardedNode):
    """A node of this package, described by `entry` (a ros.graph.NodeEntry):
    its name, and its own parameters, declared here into `self.p`. Inputs it
    drops are counted by reason and reported on /diagnostics with what
    `diagnostic_values()` adds.

    Lifecycle: everything is created in __init__; `active` gates what a node
    commands. A node with `managed_capable` and parameter `managed` true waits
    for configure and activate (Nav2's lifecycle manager); otherwise, and for
    every other node, it activates itself once built (activate_unless_managed).
    Deactivating calls `on_inactive()`, which sends the stop commands."""

    entry = None

    def __init__(self, **node_options):      # rclpy Node options, for a node built in-process
        super().__init__(self.entry.name, **node_options)
        self.active = False
        self.p = declare(self, self.entry.schema)
        self.dropped = {}           # what -> count
        self._reported = {}
        self.sources = {}           # watched input topic -> (SourceLock, subscription, stops)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', CONTROL_QOS)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self.publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        parent = os.environ.get(PARENT_PID_ENV)
        if parent and parent.isdigit():
            self.parent_pid = int(parent)
            self.create_timer(PARENT_CHECK_PERIOD_S, self.check_parent,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def watch_input(self, msg_type, topic, callback, qos_profile, stops):
        """Subscribe to an input this node acts on, with its publishers counted
        and one source locked onto (core.input_sources): callback(msg) gets only
        messages from that source while it is alone. A fault is an ERROR on
        /diagnostics and a log line naming the topic; with `stops` (commands,
        encoders) the node also stops the robot (`on_source_fault`) while it
        lasts. Topics in the parameter shared_inputs may have several publishers."""
        lock = SourceLock(topic, allow_several=topic in self.p.get('shared_inputs', ()))

        def on_message(msg, info):
            sequence = info.get('publication_sequence_number') if info else None
            if sequence is not None and sequence >= SEQUENCE_UNSUPPORTED:
                sequence = None
            if lock.arrived(sequence):
                callback(msg)
            else:
                self.drop(topic, lock.fault or 'not from the source locked on')
        subscription = self.create_subscription(msg_type, topic, on_message, qos_profile)
        lock.topic = subscription.topic_name    # resolved: namespace and remaps applied
        if not self.sources:
            self.create_timer(SOURCE_CHECK_PERIOD_S, self.check_sources,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.sources[topic] = (lock, subscription, stops)
        return lock

    def check_sources(self):
        for topic, (lock, subscription, stops) in self.sources.items():
            had = lock.fault
            lock.publishers(subscription.get_publisher_count())
            fault = lock.fault
            if fault:
                self.get_logger().error(f'{fault}' + (': robot stopped' if stops else ''),
                                        throttle_duration_sec=1.0)
                if stops and self.active:
                    self.on_source_fault(topic)
            elif had:
                self.get_logger().info(f'{subscription.topic_name}: one publisher again')

    def source_faults(self, stopping_only=False):
        """The faults of the watched inputs now (those that stop the robot, or all)."""
        return [lock.fault for lock, _, stops in self.sources.values()
                if lock.fault and (stops or not stopping_only)]

    def on_source_fault(self, topic):
        """A watched input that stops the robot is not trusted: send the stop."""

    def check_parent(self):
        """Stop when the launcher that started this node is gone (killed with SIGKILL)."""
        if os.getppid() != self.parent_pid:
            self.get_logger().error('the launcher is gone: stopping')
            self.context.try_shutdown()

    def drop(self, what, why='NaN or infinite value'):
        """Count a dropped input and warn (at most once a second)."""
        self.dropped[what] = self.dropped.get(what, 0) + 1
        self.get_logger().warning(f'dropped {what}: {why}', throttle_duration_sec=1.0)

    def diagnostic_values(self):
        """(level, message, {key: value}) this node adds; level a DiagnosticStatus constant."""
        return DiagnosticStatus.OK, 'running', {}

    def publish_diagnostics(self):
        level, message, values = self.diagnostic_values()
        counts = dict(self.dropped, callback_errors=self.callback_errors)
        fresh = {k: n - self._reported.get(k, 0) for k, n in counts.items() if n > self._reported.get(k, 0)}
        self._reported = counts
        if fresh and level < DiagnosticStatus.WARN:
            level = DiagnosticStatus.WARN
            message = 'dropped or failed in the last second: ' + ', '.join(
                f'{k} {n}' for k, n in sorted(fresh.items()))
        faults = self.source_faults()
        if faults:
            level, message = DiagnosticStatus.ERROR, '; '.join(faults)
        status = DiagnosticStatus(level=level, name=self.get_fully_qualified_name(),
                                  message=message, hardware_id=self.entry.name)
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in
                         {**values, **{f'dropped {k}': n for k, n in self.dropped.items()},
                          'callback_errors': self.callback_errors}.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(msg)

    def activate_unless_managed(self):
        if not self.p.get('managed', False):
            self.trigger_configure()
            self.trigger_activate()
        else:
            self.get_logger().info('managed: waiting for configure and activate')

    def on_activate(self, state):
        for lock, _, _ in self.sources.values():
            lock.reset()            # the operator's restart accepts a new source
        self.active = True
        self.get_logger().info('active')
        return super().on_activate(state)

    def on_deactivate(self, state):
        self.active = False
        self.on_inactive()
        self.get_logger().info('inactive: stop commands sent')
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """The lifecycle shutdown transition (from any state): stop commanding."""
        self._stop_commanding('shut down')
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self._stop_commanding('error')
        return TransitionCallbackReturn.SUCCESS

    def _stop_commanding(self, why):
        if self.active:
            self.active = False
            self.on_inactive()
        self.get_logger().info(f'{why}: no more commands')

    def on_inactive(self):
        """Deactivated: send what stops the robot (zero commands)."""

    def finalise(self):
        """Called once after spinning stops (finalise files, print summaries)."""


def message_class(msgtype):
    """The rclpy message class of 'pkg/msg/Name'."""
    pkg, kind, name = msgtype.split('/')
    module = __import__(f'{pkg}.{kind}', fromlist=[name])
    return getattr(module, name)


def finite(*values):
    return all(math.isfinite(v) for v in values)


def within(limit, *values):
    """Every value finite and no larger than `limit` in magnitude."""
    return all(-limit <= v <= limit for v in values)   # NaN fails both comparisons


def _catch_stop_signals():
    """A list that gets each SIGINT, SIGTERM or SIGHUP received. Installed before
    rclpy.init, so rclpy's own handlers (which shut the context down) chain to
    these: SIGINT and SIGHUP raise KeyboardInterrupt, SIGTERM is only noted.
    Only the first one interrupts: a Ctrl-C reaches the nodes both from the
    terminal and from `ros2 launch`, and the second must not break the cleanup."""
    seen = []

    def interrupt(signum, _frame):
        seen.append(signum)
        if len(seen) == 1:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGHUP, interrupt)   # a closed terminal: stop cleanly, bags finished
    signal.signal(signal.SIGTERM, lambda signum, _frame: seen.append(signum))
    return seen


def _bound_the_teardown(name):
    """Exit with TEARDOWN_HUNG_EXIT, stacks printed, if the process is still
    here TEARDOWN_TIMEOUT_S from now; faulthandler's own thread (which needs
    no GIL) ends it with status 1 if even that cannot run."""
    def hung():
        print(f'[{name}] tearing DDS down hung {TEARDOWN_TIMEOUT_S:g} s after the cleanup: '
              'exiting without it; the stacks:', file=sys.stderr, flush=True)
        faulthandler.dump_traceback(all_threads=True)
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(TEARDOWN_HUNG_EXIT)
    timer = threading.Timer(TEARDOWN_TIMEOUT_S, hung)
    timer.daemon = True
    timer.start()
    faulthandler.dump_traceback_later(TEARDOWN_TIMEOUT_S + 2.0, exit=True)


def _params_files(argv):
    """The files of --params-file arguments after --ros-args."""
    ros = argv[argv.index('--ros-args') + 1:] if '--ros-args' in argv else []
    return [ros[i + 1] for i, a in enumerate(ros[:-1]) if a == '--params-file']


def run(node_class, args=None):
    """Create the node, spin until Ctrl-C or SIGTERM, shut down cleanly.

    Once the node has declared everything, a parameter it was given that no
    node declares stops it. A StartupError (or a params file rcl cannot
    parse) prints one line and exits with status 2.
    """
    name = node_class.entry.name
    try:
        for path in _params_files(sys.argv if args is None else args):
            load_yaml(path)   # rcl would print its own multi-line parse errors
    except ConfigError as exc:
        print(f'[{name}] error: {exc}', file=sys.stderr)
        return 2
    problem = domain_id_problem(os.environ)
    if problem:
        print(f'[{name}] error: {problem}', file=sys.stderr)
        return 2
    stop_signals = _catch_stop_signals()
    # SIGUSR1 prints every thread's Python stack to the log: what a launcher
    # sends a node that did not stop, before it kills it.
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    try:
        rclpy.init(args=args)
    except Exception as exc:  # noqa: BLE001 - rcl's parse errors come as several types
        text = str(exc).strip().splitlines()
        print(f'[{name}] error: bad --ros-args: {text[0] if text else type(exc).__name__}',
              file=sys.stderr)
        return 2
    node = None
    code = 0
    try:
        node = node_class()
        refuse_unknown_overrides(node)
        node.activate_unless_managed()
        rclpy.spin(node)
    except StartupError as exc:
        print(f'[{name}] error: {exc}', file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError as exc:
        # A SIGINT that lands while rclpy converts a message surfaces as a
        # RuntimeError from pybind11 instead of KeyboardInterrupt.
        if rclpy.ok() and not stop_signals:
            raise
        print(f'[{name}] shutdown interrupted rclpy ({exc}); stopped cleanly', file=sys.stderr)
    finally:
        if node is not None:
            node.finalise()
        _bound_the_teardown(name)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
        # Nothing is left to stop: a late Ctrl-C must not kill the exit itself
        # (Python resets its own handlers to the default while it finalises).
        for sig in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    return code
