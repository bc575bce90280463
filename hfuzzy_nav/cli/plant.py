"""`hfuzzy-nav plant`: the plant driven open-loop by a voltage profile or a bag's voltages."""
from hfuzzy_nav.cli import options
from hfuzzy_nav.core.errors import HfuzzyError

HELP = 'drive the plant open-loop with a voltage profile'


def add_arguments(parser):
    parser.add_argument('voltages', nargs='?', help='CSV with columns t_s,left_V,right_V '
                        '(piecewise linear)')
    parser.add_argument('--bag', help="replay a recorded run's wheel_voltages instead, and compare")
    parser.add_argument('--robot', help=options.ROBOT_HELP)
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', help='override a plant key')
    parser.add_argument('--csv', help='write the trajectory as CSV here')
    parser.add_argument('--json', help='write the trajectory as JSON here')
    options.add_strict(parser)


def run(args):
    from hfuzzy_nav.sim.plant_runs import plant_command
    if (args.voltages is None) == (args.bag is None):
        raise HfuzzyError('plant: give either a VOLTAGES.csv or --bag BAG')
    plant_command(args.voltages, args.bag, args.robot, args.set, args.csv, args.json, args.strict)
    return 0
