"""`hfuzzy-nav launch`: a scenario through the node graph, one process per node."""
from hfuzzy_nav.cli import options

HELP = 'run a scenario through the node graph, one process per node'


def add_arguments(parser):
    options.add_scenario(parser)
    options.add_controller(parser)
    parser.add_argument('--namespace', help='namespace of the whole robot, e.g. robot1')
    rate = options.parameter('diff_drive_sim', 'real_time_factor')
    options.parameter_option(parser, '--rate', rate, type=float, default=1.0)
    parser.add_argument('--duration', type=float, help='seconds to track (default: the scenario\'s)')
    parser.add_argument('--params', help='ROS parameter file (default config/hfuzzy_nav.params.yaml)')
    parser.add_argument('--log-dir', help='where node logs go (default: a temporary directory)')
    parser.add_argument('--json', help='write the metrics and loop figures as JSON here')
    parser.add_argument('--record', metavar='DIR', help='record the run into this bag directory')
    parser.add_argument('--robot', help='robot .yaml for every node (default config/robot.yaml), '
                        'e.g. the one `identify` wrote')


def run(args):
    from hfuzzy_nav.launching.launcher import Launch, report_launch
    launch = Launch(args.scenario, controller=args.controller, namespace=args.namespace or '',
                    rate=args.rate, duration_s=args.duration, params_file=args.params,
                    log_dir=args.log_dir, record_dir=args.record, robot_file=args.robot)
    report_launch(launch.run(), json_path=args.json)
    return 0
