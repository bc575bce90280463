"""Schema parameters on an rclpy node: descriptors with their ranges and
choices, declaration with one-line start-up errors, the checks of a live
update, and refusing a params-file key that no node declares."""
import sys

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.parameter import Parameter

from hfuzzy_nav.core.errors import ConfigError, HfuzzyError
from hfuzzy_nav.core.schema import FROM_FILE, name_matches, nearest
from hfuzzy_nav.ros.graph import every_parameter_name
from hfuzzy_nav.core.robot import ROBOT_SCHEMA, load_robot_dict

ALWAYS_ALLOWED_PREFIXES = ('qos_overrides.',)   # rclpy's own, read at publisher creation


class StartupError(HfuzzyError):
    """A node cannot start: bad parameters or config."""


def descriptor(param):
    """The ParameterDescriptor of a schema Param: description with unit, range, choices."""
    unit = f' [{param.unit}]' if param.unit else ''
    d = ParameterDescriptor(description=param.description + unit, read_only=param.read_only)
    bounded = param.low is not None or param.high is not None
    if param.kind == 'double' and bounded:
        d.floating_point_range = [FloatingPointRange(
            from_value=float(param.low if param.low is not None else -sys.float_info.max),
            to_value=float(param.high if param.high is not None else sys.float_info.max), step=0.0)]
    elif param.kind == 'integer' and bounded:
        d.integer_range = [IntegerRange(from_value=int(param.low if param.low is not None else -2 ** 62),
                                        to_value=int(param.high if param.high is not None else 2 ** 62),
                                        step=0)]
    if param.choices:
        d.additional_constraints = 'one of: ' + ', '.join(param.choices)
    return d


ARRAY_TYPES = {'string_array': Parameter.Type.STRING_ARRAY,
               'double_array': Parameter.Type.DOUBLE_ARRAY}


def declare(node, params, values=None):
    """Declare each (Param, name) pair, or Param, with its default (`values[name]`
    when a file gives it, else the schema's); return {name: checked value}. A bad
    value from a params file or the command line raises StartupError naming it."""
    values = values or {}
    out = {}
    for item in params:
        param, name = item if isinstance(item, tuple) else (item, item.name)
        default = values[name] if name in values else param.default
        if default is FROM_FILE:
            raise StartupError(f'parameter {name}: no value (the file that should give it lacks it)')
        try:
            default = param.check(default, 'default', name)
            if isinstance(default, list) and not default:
                # rclpy takes an empty list for a byte array: declared by its type
                # instead, and unset (None) means the empty default.
                declared = node.declare_parameter(name, ARRAY_TYPES[param.kind], descriptor(param))
            else:
                declared = node.declare_parameter(name, default, descriptor(param))
        except ConfigError as exc:
            raise StartupError(f'parameter {name}: {exc.reason}') from None
        except Exception as exc:  # rclpy raises several types for type and range errors
            raise StartupError(f'parameter {name}: {_reason(exc)}') from None
        try:
            value = default if declared.value is None else declared.value
            out[name] = param.check(value, 'parameter', name)
        except ConfigError as exc:
            raise StartupError(f'parameter {name}: {exc.reason}') from None
    return out


def _reason(exc):
    text = str(exc).strip().replace('\n', ' ')
    return text or type(exc).__name__


def refuse_unknown_overrides(node):
    """Stop at start-up when the params files or the command line give this node
    a parameter that no node of the graph declares (ROS would ignore it, and a
    typo would run the robot on a default)."""
    # rclpy keeps the overrides meant for this node (params files, -p) here.
    given = [n for n in sorted(node._parameter_overrides)
             if not node.has_parameter(n) and not n.startswith(ALWAYS_ALLOWED_PREFIXES)]
    if not given:
        return
    known = every_parameter_name()
    declared = list(node._parameters)
    mine = node.entry.preset_sections
    for name in given:
        if any(name == s or name.startswith(s + '.') for s in mine):
            # Only this node declares its preset sections: a key there it lacks
            # (a term the preset does not define, say) is wrong for every node.
            raise StartupError(f'parameter {name}: not a key of the preset'
                               f'{nearest(name, declared)}')
        if not any(name_matches(k, name) for k in known):
            raise StartupError(f'parameter {name}: no node declares it'
                               f'{nearest(name, list(known) + declared)}')


def check_updates(params_by_name, params):
    """({name: checked value}, None) or (None, reason) for a set-parameters request."""
    updates = {}
    for p in params:
        param = params_by_name.get(p.name)
        if param is None:
            if p.name == 'use_sim_time':
                continue
            return None, f'parameter {p.name}: not a parameter of this node'
        try:
            updates[p.name] = param.check(p.value, 'parameter', p.name)
        except ConfigError as exc:
            return None, f'parameter {p.name}: {exc.reason}'
    return updates, None


def accept(ok=True, reason=''):
    return SetParametersResult(successful=ok, reason=reason)


def declare_robot(node, names):
    """Declare robot-description keys (read-only) with config/robot.yaml's values."""
    try:
        data, source = load_robot_dict()
        flat = ROBOT_SCHEMA.check_tree(data, source)   # the whole file: a typo anywhere stops us
    except HfuzzyError as exc:
        raise StartupError(str(exc)) from None
    params = [ROBOT_SCHEMA.by_name[n] for n in (names if names != ('*',) else ROBOT_SCHEMA.names())]
    missing = [p.name for p in params if p.name not in flat]
    if missing:
        raise StartupError(f'{source}: {missing[0]}: missing')
    return declare(node, params, flat), {p.name: p for p in params}
