"""What several commands share, each written once: the controller option
(its help, the parameter `controller`'s description, lists the preset files
of config/controllers/), options that set a node parameter (their help is
that parameter's schema description, and the help screen adds its default
and range), --strict, --robot, and where the tuners run.

Light on purpose: hfuzzy_nav.ros.graph is plain data, so building the parser
imports no numpy, numba, scipy or rclpy."""
import argparse

from hfuzzy_nav.ros import graph

STRICT_HELP = 'stop at a damaged chunk instead of skipping it with a warning'
ROBOT_HELP = 'robot/plant .yaml (default config/robot.yaml)'


class HelpFormatter(argparse.HelpFormatter):
    """argparse's, with the schema's default (and range) after the help of an
    option that sets a parameter (see `parameter_option`)."""

    def _get_help_string(self, action):
        param = getattr(action, 'parameter', None)
        if param is None or not action.option_strings:
            return action.help
        return action.help.replace('%', '%%') + _schema_note(action, param).replace('%', '%%')


def _schema_note(action, param):
    unit = f' {param.unit}' if param.unit else ''
    if action.default is None:   # the node applies its own (or its params file's)
        default = f"default: the node's, {_value(param.default)}{unit}"
    else:
        default = f'default {_value(action.default)}{unit}'
    if param.range_text() and not action.choices:
        return f' ({default}; range {param.range_text()})'
    return f' ({default})'


def _value(value):
    return f'{value:g}' if isinstance(value, float) else str(value)


def parameter(node, name):
    """The Param `name` of the graph's node `node`."""
    return graph.node(node).schema.by_name[name]


def parameter_option(parser, flag, param, **kwargs):
    """parser.add_argument(flag, ...) for an option that sets `param`: its help
    is the parameter's description, its choices the parameter's."""
    if param.choices:
        kwargs.setdefault('choices', param.choices)
    action = parser.add_argument(flag, help=param.description, **kwargs)
    action.parameter = param
    return action


def add_controller(parser):
    """--controller: a built-in preset (the files of config/controllers/) or a preset .yaml."""
    return parameter_option(parser, '--controller', graph.CONTROLLER,
                            default=graph.CONTROLLER.default)


def add_scenario(parser):
    """The positional scenario: what path_publisher's `scenario` takes."""
    return parameter_option(parser, 'scenario', parameter('path_publisher', 'scenario'))


def add_strict(parser):
    parser.add_argument('--strict', action='store_true', help=STRICT_HELP)


def add_cluster(parser):
    """Where `tune` and `bench tuned` run their trials, and in what pieces."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, default=2, help='local Dask worker processes, one '
                       'thread each (default 2)')
    where.add_argument('--scheduler', metavar='ADDRESS', help='a running Dask scheduler instead, '
                       'e.g. tcp://10.0.0.5:8786 (its workers need this package)')
    parser.add_argument('--per-task', type=int, default=4, metavar='K', help='trials per cluster '
                        'task, run as the lanes of one batch simulation, whatever the worker '
                        'count (default 4)')


def add_commands(parser, table, dest, metavar):
    """One sub-parser per entry of `table` ({name: module}); each module gives
    HELP (and optionally DESCRIPTION) and add_arguments(parser). The chosen
    name lands in args.<dest>; the caller runs table[name].run(args)."""
    sub = parser.add_subparsers(dest=dest, metavar=metavar)
    sub.required = True
    for name, module in table.items():
        p = sub.add_parser(name, help=module.HELP, description=getattr(module, 'DESCRIPTION', None),
                           formatter_class=HelpFormatter)
        module.add_arguments(p)
    return sub
