"""What every hfuzzy_nav node shares: parameter declaration from schemas,
QoS profiles, dropping non-finite inputs, and a clean main()."""
import math
import sys

import rclpy
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..errors import HfuzzyError

CONTROL_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# A path is a one-shot message: a late subscriber still gets the latest one.
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)


class StartupError(HfuzzyError):
    """A node cannot start: bad parameters or config."""


def descriptor(spec):
    d = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    if spec.kind == 'double' and (spec.low is not None or spec.high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low if spec.low is not None else -sys.float_info.max),
            to_value=float(spec.high if spec.high is not None else sys.float_info.max), step=0.0)]
    elif spec.kind == 'integer' and (spec.low is not None or spec.high is not None):
        d.integer_range = [IntegerRange(from_value=int(spec.low if spec.low is not None else -2 ** 62),
                                        to_value=int(spec.high if spec.high is not None else 2 ** 62),
                                        step=0)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def declare(node, specs):
    """Declare every spec; return {name: validated value}. A bad value from a
    parameter file or the command line raises StartupError naming the key."""
    values = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except Exception as exc:  # rclpy raises several types for type and range errors
            raise StartupError(f'parameter {spec.name}: {_reason(exc)}') from None
        try:
            values[spec.name] = spec.check(param.value)
        except ValueError as exc:
            raise StartupError(str(exc)) from None
    return values


def _reason(exc):
    text = str(exc).strip().replace('\n', ' ')
    return text or type(exc).__name__


def check_updates(specs_by_name, params):
    """(updates dict, None) or (None, reason) for a batch of parameter changes."""
    updates = {}
    for p in params:
        spec = specs_by_name.get(p.name)
        if spec is None:
            if p.name == 'use_sim_time':
                continue
            return None, f'parameter {p.name}: not a parameter of this node'
        if spec.read_only:
            return None, f'parameter {p.name}: read-only, set it at start-up'
        try:
            updates[p.name] = spec.check(p.value)
        except ValueError as exc:
            return None, str(exc)
    return updates, None


def message_class(msgtype):
    """The rclpy message class of 'pkg/msg/Name'."""
    pkg, kind, name = msgtype.split('/')
    module = __import__(f'{pkg}.{kind}', fromlist=[name])
    return getattr(module, name)


def accept(ok=True, reason=''):
    return SetParametersResult(successful=ok, reason=reason)


def finite(*values):
    return all(math.isfinite(v) for v in values)


def warn_dropped(node, what):
    node.get_logger().warning(f'dropped {what}: NaN or infinite value', throttle_duration_sec=1.0)


def run(node_factory, args=None):
    """Create the node, spin until Ctrl-C or SIGTERM, shut down cleanly.

    A StartupError prints one line and exits with status 2.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = node_factory()
        rclpy.spin(node)
    except StartupError as exc:
        name = getattr(node_factory, 'node_name', 'hfuzzy_nav')
        print(f'[{name}] error: {exc}', file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                node.on_shutdown()
            except AttributeError:
                pass
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return code
