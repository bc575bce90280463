"""`hfuzzy-nav identify`: the plant's parameters fitted to a recorded excitation."""
from hfuzzy_nav.cli import options

HELP = "fit the plant's parameters to a recorded excitation and write a robot.yaml"


def add_arguments(parser):
    parser.add_argument('bag', help='bag with wheel_voltages_applied (or wheel_voltages) and '
                        'joint_states')
    parser.add_argument('--robot', help='start robot .yaml (default config/robot.yaml)')
    parser.add_argument('--fit', metavar='KEYS', help='comma-separated robot keys to fit (default: '
                        'both armature resistances and back-EMF constants, payload_kg, viscous and '
                        'Coulomb friction)')
    parser.add_argument('--out', default='robot.yaml', help='the identified robot .yaml to write')
    parser.add_argument('--json', help='write the report as JSON here')
    parser.add_argument('--plots', metavar='DIR', help='write a PNG of model against record here')
    options.add_strict(parser)


def run(args):
    from hfuzzy_nav.sysid.identify import identify_command
    identify_command(args.bag, robot_file=args.robot, fit=args.fit, out=args.out,
                     json_path=args.json, plots_dir=args.plots, strict=args.strict)
    return 0
