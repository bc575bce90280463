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
        action = sub.add_parser(name, help=text, formatter_class=options.HelpFormatter)
        action.add_argument('bag')
        if name == 'repair':
            action.add_argument('--out', metavar='DIR', help='write the repaired bag to DIR/<bag '
                                'name>/ and leave the bag as it is (for a full or read-only '
                                'filesystem)')


def run(args):
    from hfuzzy_nav.bags import bag
    extra = {'out': args.out} if args.bag_command == 'repair' else {}
    getattr(bag, ACTIONS[args.bag_command][1])(args.bag, **extra)
    return 0
