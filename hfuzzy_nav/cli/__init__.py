"""`hfuzzy-nav`: the command line of the package, one module per command (as
ros2cli's verbs): each gives HELP (and optionally DESCRIPTION),
add_arguments(parser) and run(args), which imports what the command needs
(numpy, numba, scipy, rclpy) only when it runs, so `hfuzzy-nav --help` is
fast. `bench` has one module per benchmark in cli/bench/, the same way.
Help texts are written once: see cli/options.py."""
import argparse
import os
import sys

from hfuzzy_nav.cli import (analyze, bag, bench, excite, identify, launch, options, params, plant,
                            play, sim, surface, tune)
from hfuzzy_nav.core.errors import HfuzzyError

PROG = 'hfuzzy-nav'
DDS_VERBS = ('launch', 'play', 'excite', 'bench')   # those that may join a ROS domain
VERBS = {   # in the order of the help
    'sim': sim,
    'plant': plant,
    'launch': launch,
    'play': play,
    'analyze': analyze,
    'surface': surface,
    'bench': bench,
    'tune': tune,
    'params': params,
    'bag': bag,
    'excite': excite,
    'identify': identify,
}


def build_parser():
    parser = argparse.ArgumentParser(prog=PROG, description='Hierarchical fuzzy navigation of '
                                     'differential-drive robots (Lin, Huang & Chuang 2005).',
                                     formatter_class=options.HelpFormatter)
    options.add_commands(parser, VERBS, dest='command', metavar='COMMAND')
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.command in DDS_VERBS:
        from hfuzzy_nav.ros.graph import domain_id_problem
        problem = domain_id_problem(os.environ)
        if problem:
            print(f'{PROG}: error: {problem}', file=sys.stderr)
            return 2
    try:
        return VERBS[args.command].run(args)
    except HfuzzyError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `hfuzzy-nav ... | head`
        return 0
