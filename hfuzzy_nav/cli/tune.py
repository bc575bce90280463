"""`hfuzzy-nav tune`: a preset's tunable keys searched with Optuna (TPE) on Dask."""
from hfuzzy_nav.cli import options

HELP = "search a preset's tunable keys with Optuna (TPE) on Dask; write the tuned preset"
DESCRIPTION = ('Tune a preset: minimise the mean over the scenarios x cases of '
               'max_position_error_m + 0.5 m x saturated_fraction (the share of control samples '
               'with a wheel command at the supply). The keys searched are those the schema marks '
               "tunable for the preset's steering algorithm and velocity loops; the same seed, "
               'trials, --batch and --per-task give the same best on any number of workers.')


def add_arguments(parser):
    options.add_controller(parser)
    parser.add_argument('--robot', help=options.ROBOT_HELP)
    parser.add_argument('--scenarios', nargs='+', default=['s_curve', 'left_turn', 'circle'],
                        metavar='SCENARIO', help='tuning scenarios (default s_curve left_turn circle)')
    parser.add_argument('--cases', nargs='+', default=['nominal', 'payload +50 kg', 'motors swapped'],
                        metavar='CASE', help="plant cases of `bench control` by name (default "
                        "nominal 'payload +50 kg' 'motors swapped')")
    parser.add_argument('--trials', type=int, default=64, help='number of trials (default 64)')
    options.add_cluster(parser)
    parser.add_argument('--seed', type=int, default=0, help='TPE sampler seed (default 0)')
    parser.add_argument('--batch', type=int, default=8, help='trials asked and run per round, '
                        'whatever the worker count (default 8)')
    parser.add_argument('--out', help='output directory (default out/tune/<preset>)')
    parser.add_argument('--eval-scenarios', nargs='+', default=['figure_eight', 'square', 'slalom'],
                        metavar='SCENARIO', help='held-out scenarios (default figure_eight square '
                        'slalom)')
    parser.add_argument('--eval-cases', nargs='+', metavar='CASE',
                        help='held-out plant cases (default: every case of `bench control`)')


def run(args):
    from hfuzzy_nav.studies.tuning import tune_command
    tune_command(args.controller, robot_file=args.robot, scenarios=args.scenarios, cases=args.cases,
                 trials=args.trials, workers=args.workers, scheduler=args.scheduler,
                 seed=args.seed, batch=args.batch, out=args.out,
                 eval_scenarios=args.eval_scenarios, eval_cases=args.eval_cases,
                 per_task=args.per_task)
    return 0
