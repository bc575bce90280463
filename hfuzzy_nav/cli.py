"""`hfuzzy-nav`: the command line of the package, one subcommand per job."""
import argparse
import sys

from hfuzzy_nav.core.errors import HfuzzyError

PROG = 'hfuzzy-nav'
STRICT_HELP = 'stop at a damaged chunk instead of skipping it with a warning'


def cmd_sim(args):
    from hfuzzy_nav.sim.simulate import load_run_inputs, report_run, simulate
    inputs = load_run_inputs(args.scenario, args.controller, args.set, args.robot)
    report_run(inputs, simulate(inputs), json_path=args.json, csv_path=args.csv)
    return 0


def cmd_plant(args):
    from hfuzzy_nav.sim.plant_runs import plant_command
    if (args.voltages is None) == (args.bag is None):
        raise HfuzzyError('plant: give either a VOLTAGES.csv or --bag BAG')
    plant_command(args.voltages, args.bag, args.robot, args.set, args.csv, args.json, args.strict)
    return 0


def cmd_launch(args):
    from hfuzzy_nav.launching.launcher import Launch, report_launch
    launch = Launch(args.scenario, controller=args.controller, namespace=args.namespace or '',
                    rate=args.rate, duration_s=args.duration, params_file=args.params,
                    log_dir=args.log_dir, record_dir=args.record, robot_file=args.robot)
    report_launch(launch.run(), json_path=args.json)
    return 0


def cmd_play(args):
    from hfuzzy_nav.ros.player import play
    play(args.bag, rate=args.rate, topics=args.topics, remaps=args.remap, loop=args.loop,
         publish_clock=args.clock, delay_s=args.delay, strict=args.strict)
    return 0


def cmd_bag(args):
    from hfuzzy_nav.bags.bag import print_info, print_repair
    (print_repair if args.bag_command == 'repair' else print_info)(args.bag)
    return 0


def cmd_analyze(args):
    from hfuzzy_nav.reports.analysis import analyze_command
    analyze_command(args.bag, json_path=args.json, plots_dir=args.plots, strict=args.strict)
    return 0


def cmd_surface(args):
    from hfuzzy_nav.reports.surfaces import surface_command
    surface_command(args.controller, args.out)
    return 0


def cmd_bench(args):
    from hfuzzy_nav.studies import bench
    if args.bench_command == 'control' and args.monte_carlo is not None:
        from hfuzzy_nav.studies.monte_carlo import monte_carlo_command
        monte_carlo_command(args.monte_carlo, 1 if args.seed is None else args.seed, args.out)
    elif args.bench_command == 'control':
        if args.seed is not None:
            raise HfuzzyError('--seed: only with --monte-carlo (the matrix draws nothing)')
        bench.control_command(args.out)
    elif args.bench_command == 'faults':
        bench.faults_command(args.out)
    elif args.bench_command == 'sensitivity':
        from hfuzzy_nav.studies.sensitivity import sensitivity_command
        sensitivity_command(args.controller, args.out, json_path=args.json)
    elif args.bench_command == 'ablation':
        from hfuzzy_nav.studies.ablation import ablation_command
        ablation_command(args.out, json_path=args.json)
    elif args.bench_command == 'tuned':
        from hfuzzy_nav.studies.tuned_comparison import tuned_command
        tuned_command(args.out, trials=args.trials, seed=args.seed, batch=args.batch,
                      workers=args.workers, scheduler=args.scheduler, draws=args.draws,
                      per_task=args.per_task)
    elif args.bench_command == 'calibrate':
        from hfuzzy_nav.studies.calibration import calibrate_command
        calibrate_command(args.out, write_preset=args.write_preset)
    else:
        bench.compute_command(args.out, json_path=args.json, graph=not args.no_graph,
                              graph_duration_s=args.graph_duration, batch_lanes=args.batch_lanes)
    return 0


def cmd_tune(args):
    from hfuzzy_nav.studies.tuning import tune_command
    tune_command(args.preset, robot_file=args.robot, scenarios=args.scenarios, cases=args.cases,
                 trials=args.trials, workers=args.workers, scheduler=args.scheduler,
                 seed=args.seed, batch=args.batch, out=args.out,
                 eval_scenarios=args.eval_scenarios, eval_cases=args.eval_cases,
                 per_task=args.per_task)
    return 0


def cmd_excite(args):
    from hfuzzy_nav.sysid.excite import excite_command
    excite_command(args.profile, args.amplitude_V, args.duration, args.record, args.sim,
                   params_file=args.params, log_dir=args.log_dir)
    return 0


def cmd_identify(args):
    from hfuzzy_nav.sysid.identify import identify_command
    identify_command(args.bag, robot_file=args.robot, fit=args.fit, out=args.out,
                     json_path=args.json, plots_dir=args.plots, strict=args.strict)
    return 0


def cmd_params(args):
    from hfuzzy_nav.reports.param_tables import params_command
    return params_command(args.readme, write=args.write)


def _cluster_arguments(p):
    """Where `tune` and `bench tuned` run their trials, and in what pieces."""
    where = p.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, default=2, help='local Dask worker processes, one '
                       'thread each (default 2)')
    where.add_argument('--scheduler', metavar='ADDRESS', help='a running Dask scheduler instead, '
                       'e.g. tcp://10.0.0.5:8786 (its workers need this package)')
    p.add_argument('--per-task', type=int, default=4, metavar='K', help='trials per cluster task, '
                   'run as the lanes of one batch simulation, whatever the worker count (default 4)')


def build_parser():
    parser = argparse.ArgumentParser(prog=PROG, description='Hierarchical fuzzy navigation of '
                                     'differential-drive robots (Lin, Huang & Chuang 2005).')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    sub.required = True

    p = sub.add_parser('sim', help='run a scenario in-process and print its tracking metrics')
    p.add_argument('scenario', help='built-in scenario name or path to a scenario .yaml')
    p.add_argument('--controller', default='paper', help='paper, enhanced or a preset .yaml')
    p.add_argument('--set', action='append', metavar='KEY=VALUE',
                   help='override a preset key (steering.lookahead_m=0.3), a robot key for '
                        'the controllers and the plant (robot.wheel_radius_m=0.13), a key of '
                        'the plant alone (plant.payload_kg=50) or a scenario key '
                        '(scenario.speed_mps=0.4)')
    p.add_argument('--robot', help='robot/plant .yaml (default config/robot.yaml)')
    p.add_argument('--json', help='write the metrics as JSON here')
    p.add_argument('--csv', help='write the time series as CSV here')
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser('plant', help='drive the plant open-loop with a voltage profile')
    p.add_argument('voltages', nargs='?', help='CSV with columns t_s,left_V,right_V (piecewise linear)')
    p.add_argument('--bag', help="replay a recorded run's wheel_voltages instead, and compare")
    p.add_argument('--robot', help='robot/plant .yaml (default config/robot.yaml)')
    p.add_argument('--set', action='append', metavar='KEY=VALUE', help='override a plant key')
    p.add_argument('--csv', help='write the trajectory as CSV here')
    p.add_argument('--json', help='write the trajectory as JSON here')
    p.add_argument('--strict', action='store_true', help=STRICT_HELP)
    p.set_defaults(func=cmd_plant)

    p = sub.add_parser('launch', help='run a scenario through the node graph, one process per node')
    p.add_argument('scenario', help='built-in scenario name or path to a scenario .yaml')
    p.add_argument('--controller', default='paper', help='paper, enhanced or a preset .yaml')
    p.add_argument('--namespace', help='namespace of the whole robot, e.g. robot1')
    p.add_argument('--rate', type=float, default=1.0, help='real-time factor of the simulation')
    p.add_argument('--duration', type=float, help='seconds to track (default: the scenario\'s)')
    p.add_argument('--params', help='ROS parameter file (default config/hfuzzy_nav.params.yaml)')
    p.add_argument('--log-dir', help='where node logs go (default: a temporary directory)')
    p.add_argument('--json', help='write the metrics and loop figures as JSON here')
    p.add_argument('--record', metavar='DIR', help='record the run into this bag directory')
    p.add_argument('--robot', help='robot .yaml for every node (default config/robot.yaml), e.g. '
                   'the one `identify` wrote')
    p.set_defaults(func=cmd_launch)

    p = sub.add_parser('play', help='publish a bag with its recorded timing and QoS')
    p.add_argument('bag', help='bag directory (or .mcap file)')
    p.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    p.add_argument('--topics', nargs='+', help='only these topics')
    p.add_argument('--remap', action='append', metavar='FROM:=TO', help='publish FROM on TO')
    p.add_argument('--loop', action='store_true', help='play again and again')
    p.add_argument('--clock', action='store_true', help='publish /clock from the bag time')
    p.add_argument('--delay', type=float, default=1.0, help='seconds to wait for subscribers first')
    p.add_argument('--strict', action='store_true', help=STRICT_HELP)
    p.set_defaults(func=cmd_play)

    p = sub.add_parser('analyze', help='metrics and plots of a recorded run')
    p.add_argument('bag', help='bag directory (or .mcap file)')
    p.add_argument('--json', help='write the metrics as JSON here')
    p.add_argument('--plots', metavar='DIR', help='write PNG figures here')
    p.add_argument('--strict', action='store_true', help=STRICT_HELP)
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser('surface', help='control surfaces of the rule bases (PNG and CSV)')
    p.add_argument('--controller', '--config', dest='controller', default='paper',
                   help='paper, enhanced or a preset .yaml')
    p.add_argument('--out', default='out/surfaces', help='output directory')
    p.set_defaults(func=cmd_surface)

    p = sub.add_parser('bench', help='benchmarks: robustness matrix, compute costs')
    bench_sub = p.add_subparsers(dest='bench_command', metavar='WHICH')
    bench_sub.required = True
    q = bench_sub.add_parser('control', help='every controller x scenario x plant perturbation')
    q.add_argument('--out', default='bench', help='directory for the table, JSON and plot')
    q.add_argument('--monte-carlo', type=int, metavar='N', help='instead: every controller on '
                   'the same N random plants of config/monte_carlo.yaml (monte_carlo.md/.json/.png)')
    q.add_argument('--seed', type=int, metavar='S',
                   help='seed of the --monte-carlo draws (default 1)')
    q = bench_sub.add_parser('compute', help='fuzzy evaluation, plant step, real-time factors, '
                             'graph latency, recorder throughput')
    q.add_argument('--out', default='bench', help='directory for compute.json/.txt')
    q.add_argument('--json', help='write the figures here instead')
    q.add_argument('--no-graph', action='store_true', help='skip the DDS figures')
    q.add_argument('--batch-lanes', type=int, nargs='+', default=[1000, 10000], metavar='N',
                   help='lane counts of the batch simulator figures (default 1000 10000)')
    q.add_argument('--graph-duration', type=float, default=60.0, help='seconds of graph run')
    q = bench_sub.add_parser('faults', help='the fault campaign: dead nodes, a killed launcher, '
                             'hostile inputs (about 2 minutes)')
    q.add_argument('--out', default='bench', help='directory for faults.md/.json')
    q = bench_sub.add_parser('sensitivity', help='every headline figure against every value the '
                             'paper leaves open, each moved -20 %% and +20 %% alone')
    q.add_argument('--controller', default='paper', help='paper, enhanced or a preset .yaml')
    q.add_argument('--out', default='bench', help='directory for sensitivity.md/.json/.png')
    q.add_argument('--json', help='write the JSON here instead')
    q = bench_sub.add_parser('ablation', help="enhanced's additions each added to paper and "
                             'removed from enhanced, on every scenario and perturbation')
    q.add_argument('--out', default='bench', help='directory for ablation.md/.json/.png')
    q.add_argument('--json', help='write the JSON here instead')
    q = bench_sub.add_parser('calibrate', help='the fit of paper_fitted to Fig. 8 (S-curve only) '
                             'on its declared grid')
    q.add_argument('--out', default='bench', help='directory for calibration.md/.json')
    q.add_argument('--write-preset', action='store_true',
                   help='write config/controllers/paper_fitted.yaml from the result')
    q = bench_sub.add_parser('tuned', help='paper, enhanced, kanayama and pure_pursuit each '
                             'tuned with the same budget, then compared on held-out scenarios, '
                             'every perturbation and Monte-Carlo plants (tuned.md/.json)')
    q.add_argument('--out', default='bench', help='directory for tuned.md/.json, '
                   'tuned_convergence.png and tuned/ (default bench)')
    q.add_argument('--trials', type=int, default=64, help='trials per controller (default 64)')
    q.add_argument('--seed', type=int, default=0, help='TPE seed, the same for every controller '
                   '(default 0)')
    q.add_argument('--batch', type=int, default=8, help='trials asked per round (default 8)')
    _cluster_arguments(q)
    q.add_argument('--draws', type=int, default=24, help='Monte-Carlo plants on the held-out '
                   'scenarios (0: none; default 24)')
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser('tune', help="search a preset's tunable keys with Optuna (TPE) on Dask; "
                       'write the tuned preset', description='Tune a preset: minimise the mean '
                       'over the scenarios x cases of max_position_error_m + 0.5 m x '
                       'saturated_fraction (the share of control samples with a wheel command at '
                       'the supply). The keys searched are those the schema marks tunable for the '
                       "preset's steering algorithm and velocity loops; the same seed, trials, "
                       '--batch and --per-task give the same best on any number of workers.')
    p.add_argument('--preset', default='paper', help='paper, enhanced, kanayama, pure_pursuit or '
                   'a preset .yaml (default paper)')
    p.add_argument('--robot', help='robot/plant .yaml (default config/robot.yaml)')
    p.add_argument('--scenarios', nargs='+', default=['s_curve', 'left_turn', 'circle'],
                   metavar='SCENARIO', help='tuning scenarios (default s_curve left_turn circle)')
    p.add_argument('--cases', nargs='+', default=['nominal', 'payload +50 kg', 'motors swapped'],
                   metavar='CASE', help="plant cases of `bench control` by name (default nominal "
                   "'payload +50 kg' 'motors swapped')")
    p.add_argument('--trials', type=int, default=64, help='number of trials (default 64)')
    _cluster_arguments(p)
    p.add_argument('--seed', type=int, default=0, help='TPE sampler seed (default 0)')
    p.add_argument('--batch', type=int, default=8, help='trials asked and run per round, '
                   'whatever the worker count (default 8)')
    p.add_argument('--out', help='output directory (default out/tune/<preset>)')
    p.add_argument('--eval-scenarios', nargs='+', default=['figure_eight', 'square', 'slalom'],
                   metavar='SCENARIO', help='held-out scenarios (default figure_eight square slalom)')
    p.add_argument('--eval-cases', nargs='+', metavar='CASE',
                   help='held-out plant cases (default: every case of `bench control`)')
    p.set_defaults(func=cmd_tune)

    p = sub.add_parser('params', help="check (or --write) the README's parameter tables "
                       'against the schema')
    p.add_argument('--readme', help='the README to check or rewrite (default: the package\'s)')
    p.add_argument('--write', action='store_true', help='rewrite the tables in place')
    p.set_defaults(func=cmd_params)

    p = sub.add_parser('bag', help='inspect or repair a bag')
    bag_sub = p.add_subparsers(dest='bag_command', metavar='ACTION')
    bag_sub.required = True
    q = bag_sub.add_parser('info', help='topics, types and message counts')
    q.add_argument('bag')
    q = bag_sub.add_parser('repair', help='recover a bag left without footer or metadata.yaml')
    q.add_argument('bag')
    p.set_defaults(func=cmd_bag)

    p = sub.add_parser('excite', help='drive a base (or --sim) with a safe voltage profile for '
                       'identification, and record it')
    p.add_argument('--profile', choices=('steps', 'chirp', 'prbs'),
                   help='the profile (default: the excitation node\'s, steps)')
    p.add_argument('--amplitude-V', dest='amplitude_V', type=float,
                   help='bound on each wheel\'s voltage (default 3 V, at most 24 V)')
    p.add_argument('--duration', type=float, help='seconds of profile (default 20)')
    p.add_argument('--record', metavar='DIR', help='record wheel_voltages, wheel_voltages_applied '
                   'and joint_states into this bag directory')
    p.add_argument('--sim', action='store_true', help='start the simulated base too')
    p.add_argument('--params', help='ROS parameter file (default config/hfuzzy_nav.params.yaml); '
                   'its /**/excitation section sets the speed limits and joint names')
    p.add_argument('--log-dir', help='where node logs go (default: a temporary directory)')
    p.set_defaults(func=cmd_excite)

    p = sub.add_parser('identify', help="fit the plant's parameters to a recorded excitation "
                       'and write a robot.yaml')
    p.add_argument('bag', help='bag with wheel_voltages_applied (or wheel_voltages) and '
                   'joint_states')
    p.add_argument('--robot', help='start robot .yaml (default config/robot.yaml)')
    p.add_argument('--fit', metavar='KEYS', help='comma-separated robot keys to fit (default: '
                   'both armature resistances and back-EMF constants, payload_kg, viscous and '
                   'Coulomb friction)')
    p.add_argument('--out', default='robot.yaml', help='the identified robot .yaml to write')
    p.add_argument('--json', help='write the report as JSON here')
    p.add_argument('--plots', metavar='DIR', help='write a PNG of model against record here')
    p.add_argument('--strict', action='store_true', help=STRICT_HELP)
    p.set_defaults(func=cmd_identify)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except HfuzzyError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `hfuzzy-nav ... | head`
        return 0


if __name__ == '__main__':
    sys.exit(main())
