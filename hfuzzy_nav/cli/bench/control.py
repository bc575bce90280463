"""`hfuzzy-nav bench control`: the robustness matrix, or --monte-carlo N random plants."""
from hfuzzy_nav.core.errors import HfuzzyError

HELP = 'every controller x scenario x plant perturbation'


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for the table, JSON and plot')
    parser.add_argument('--monte-carlo', type=int, metavar='N', help='instead: every controller on '
                        'the same N random plants of config/monte_carlo.yaml '
                        '(monte_carlo.md/.json/.png)')
    parser.add_argument('--seed', type=int, metavar='S',
                        help='seed of the --monte-carlo draws (default 1)')


def run(args):
    if args.monte_carlo is not None:
        from hfuzzy_nav.studies.monte_carlo import monte_carlo_command
        monte_carlo_command(args.monte_carlo, 1 if args.seed is None else args.seed, args.out)
        return 0
    if args.seed is not None:
        raise HfuzzyError('--seed: only with --monte-carlo (the matrix draws nothing)')
    from hfuzzy_nav.studies.bench import control_command
    control_command(args.out)
    return 0
