"""`hfuzzy-nav bench sensitivity`: the headline figures against the paper's open choices."""
from hfuzzy_nav.cli import options

HELP = ('every headline figure against every value the paper leaves open, each moved -20 %% and '
        '+20 %% alone')


def add_arguments(parser):
    options.add_controller(parser)
    parser.add_argument('--out', default='bench', help='directory for sensitivity.md/.json/.png')
    parser.add_argument('--json', help='write the JSON here instead')


def run(args):
    from hfuzzy_nav.studies.sensitivity import sensitivity_command
    sensitivity_command(args.controller, args.out, json_path=args.json)
    return 0
