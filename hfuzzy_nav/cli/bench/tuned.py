"""`hfuzzy-nav bench tuned`: the controllers tuned alike, compared on held-out cases."""
from hfuzzy_nav.cli import options

HELP = ('paper, enhanced, kanayama and pure_pursuit each tuned with the same budget, then '
        'compared on held-out scenarios, every perturbation and Monte-Carlo plants '
        '(tuned.md/.json)')


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for tuned.md/.json, '
                        'tuned_convergence.png and tuned/ (default bench)')
    parser.add_argument('--trials', type=int, default=64, help='trials per controller (default 64)')
    parser.add_argument('--seed', type=int, default=0, help='TPE seed, the same for every '
                        'controller (default 0)')
    parser.add_argument('--batch', type=int, default=8, help='trials asked per round (default 8)')
    options.add_cluster(parser)
    parser.add_argument('--draws', type=int, default=24, help='Monte-Carlo plants on the held-out '
                        'scenarios (0: none; default 24)')


def run(args):
    from hfuzzy_nav.studies.tuned_comparison import tuned_command
    tuned_command(args.out, trials=args.trials, seed=args.seed, batch=args.batch,
                  workers=args.workers, scheduler=args.scheduler, draws=args.draws,
                  per_task=args.per_task)
    return 0
