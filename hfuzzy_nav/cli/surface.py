"""`hfuzzy-nav surface`: the control surfaces of a preset's rule bases."""
from hfuzzy_nav.cli import options

HELP = 'control surfaces of the rule bases (PNG and CSV)'


def add_arguments(parser):
    options.add_controller(parser)
    parser.add_argument('--out', default='out/surfaces', help='output directory')


def run(args):
    from hfuzzy_nav.reports.surfaces import surface_command
    surface_command(args.controller, args.out)
    return 0
