"""`hfuzzy-nav sim`: a scenario run in-process, its tracking metrics printed."""
from hfuzzy_nav.cli import options

HELP = 'run a scenario in-process and print its tracking metrics'


def add_arguments(parser):
    options.add_scenario(parser)
    options.add_controller(parser)
    parser.add_argument('--set', action='append', metavar='KEY=VALUE',
                        help='override a preset key (steering.lookahead_m=0.3), a robot key for '
                             'the controllers and the plant (robot.wheel_radius_m=0.13), a key of '
                             'the plant alone (plant.payload_kg=50) or a scenario key '
                             '(scenario.speed_mps=0.4)')
    parser.add_argument('--robot', help=options.ROBOT_HELP)
    parser.add_argument('--json', help='write the metrics as JSON here')
    parser.add_argument('--csv', help='write the time series as CSV here')


def run(args):
    from hfuzzy_nav.sim.simulate import load_run_inputs, report_run, simulate
    inputs = load_run_inputs(args.scenario, args.controller, args.set, args.robot)
    report_run(inputs, simulate(inputs), json_path=args.json, csv_path=args.csv)
    return 0
