"""`hfuzzy-nav bag ACTION`: a bag inspected or repaired."""
from hfuzzy_nav.cli import options

HELP = 'inspect or repair a bag'
# action: (help, the function of hfuzzy_nav.bags.bag that does it)
ACTIONS = {
    'info': ('topics, types and message counts', 'print_info'),
    'repair': ('recover a bag left without footer or metadata.yaml', 'print_repair'),
}


def add_arguments(parser):
    sub = parser.add_subparsers(dest='bag_command', metavar='ACTION')
    sub.required = True
    for name, (text, _) in ACTIONS.items():
        sub.add_parser(name, help=text, formatter_class=options.HelpFormatter).add_argument('bag')


def run(args):
    from hfuzzy_nav.bags import bag
    getattr(bag, ACTIONS[args.bag_command][1])(args.bag)
    return 0
