"""`hfuzzy-nav analyze`: the metrics and plots of a recorded run."""
from hfuzzy_nav.cli import options

HELP = 'metrics and plots of a recorded run'


def add_arguments(parser):
    parser.add_argument('bag', help='bag directory (or .mcap file)')
    parser.add_argument('--json', help='write the metrics as JSON here')
    parser.add_argument('--plots', metavar='DIR', help='write PNG figures here')
    options.add_strict(parser)


def run(args):
    from hfuzzy_nav.reports.analysis import analyze_command
    analyze_command(args.bag, json_path=args.json, plots_dir=args.plots, strict=args.strict)
    return 0
