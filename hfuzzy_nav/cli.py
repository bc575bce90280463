"""`hfuzzy-nav`: the command line of the package, one subcommand per job."""
import argparse
import sys
import time

from .errors import HfuzzyError

PROG = 'hfuzzy-nav'


def _split_overrides(assignments):
    """--set KEY=VALUE pairs split into controller, plant and scenario overrides."""
    from .config import parse_assignment
    controller, plant, scenario = [], {}, []
    for text in assignments or ():
        parts, value = parse_assignment(text)
        if parts[0] == 'plant':
            if len(parts) < 2:
                raise HfuzzyError(f'--set {text}: name a plant key, e.g. plant.payload_kg=50')
            node = plant
            for p in parts[1:-1]:
                node = node.setdefault(p, {})
            node[parts[-1]] = value
        elif parts[0] == 'scenario':
            scenario.append((parts[1:], value))
        else:
            controller.append((parts, value))
    return controller, plant, scenario


def load_run_inputs(scenario_name, controller_name, assignments, robot_file=None):
    """Scenario, preset and robot with every override applied."""
    from sim_plant.params import load_robot
    from .config import deep_merge
    from .controller import load_preset
    from .scenario import load_scenario
    controller_ov, plant_ov, scenario_ov = _split_overrides(assignments)
    scenario = load_scenario(scenario_name, scenario_ov)
    preset = load_preset(controller_name, controller_ov)
    robot = load_robot(robot_file, deep_merge(scenario.plant_overrides, plant_ov))
    return scenario, preset, robot


def cmd_sim(args):
    from .io import write_csv, write_json
    from .metrics import format_table
    from .simulate import run_closed_loop
    scenario, preset, robot = load_run_inputs(args.scenario, args.controller, args.set, args.robot)
    result = run_closed_loop(scenario, preset, robot)
    print(format_table(result.metrics, f'{scenario.name} with the {preset.name} controller '
                                       f'({scenario.mode} mode)'))
    if args.json:
        write_json(args.json, dict(result.metrics, scenario=scenario.name, controller=preset.name))
        print(f'metrics: {args.json}')
    if args.csv:
        write_csv(args.csv, result.columns, result.log)
        print(f'time series: {args.csv}')
    return 0


def replay_bag_voltages(robot, bag):
    """The plant driven by a bag's wheel_voltages; prints the deviation from the
    bag's recorded trajectory (the paper's model-validation loop, Fig. 6)."""
    import numpy as np
    from sim_plant.open_loop import run_voltage_steps
    from .analysis import load_run
    run = load_run(bag)
    if run.volts.shape[0] < 2:
        raise HfuzzyError(f'{bag}: no wheel_voltages recorded')
    truth = run.truth
    t0 = run.volts[0, 0]
    start = int(np.searchsorted(truth[:, 0], t0 - 1e-9))
    if start >= truth.shape[0]:
        raise HfuzzyError(f'{bag}: no {run.truth_topic} samples after the first voltage')
    pose = tuple(truth[start, 1:4])
    traj = run_voltage_steps(robot, run.volts, pose, end_time_s=min(truth[-1, 0], run.volts[-1, 0]))
    traj[:, 0] += run.start_s
    tt = truth[start:]
    mx = np.interp(tt[:, 0] + run.start_s, traj[:, 0], traj[:, 1])
    my = np.interp(tt[:, 0] + run.start_s, traj[:, 0], traj[:, 2])
    inside = tt[:, 0] + run.start_s <= traj[-1, 0] + 1e-9
    dev = np.hypot(mx - tt[:, 1], my - tt[:, 2])[inside]
    print(f'model driven by {run.volts.shape[0]} recorded wheel_voltages: deviation from '
          f'{run.truth_topic} max {dev.max():.4f} m, final {dev[-1]:.4f} m')
    return traj


def cmd_plant(args):
    from sim_plant.open_loop import TRAJECTORY_COLUMNS, read_voltage_csv, run_open_loop
    from sim_plant.params import load_robot
    from .io import write_csv, write_json
    _, plant_ov, _ = _split_overrides(['plant.' + s if not s.startswith('plant.') else s
                                       for s in args.set or ()])
    robot = load_robot(args.robot, plant_ov)
    if (args.voltages is None) == (args.bag is None):
        raise HfuzzyError('plant: give either a VOLTAGES.csv or --bag BAG')
    if args.bag:
        traj = replay_bag_voltages(robot, args.bag)
    else:
        traj = run_open_loop(robot, read_voltage_csv(args.voltages))
    last = dict(zip(TRAJECTORY_COLUMNS, traj[-1]))
    print(f'{len(traj)} samples at {robot.plant_step_s} s; final pose x={last["x_m"]:.4f} m '
          f'y={last["y_m"]:.4f} m theta={last["theta_rad"]:.4f} rad, '
          f'v={last["v_mps"]:.4f} m/s w={last["w_radps"]:.4f} rad/s')
    if args.csv:
        write_csv(args.csv, TRAJECTORY_COLUMNS, traj)
        print(f'trajectory: {args.csv}')
    if args.json:
        write_json(args.json, {c: traj[:, k].tolist() for k, c in enumerate(TRAJECTORY_COLUMNS)})
        print(f'trajectory: {args.json}')
    return 0


def cmd_launch(args):
    from .io import write_json
    from .launcher import Launch, format_rates
    from .metrics import format_table
    launch = Launch(args.scenario, controller=args.controller, namespace=args.namespace or '',
                    rate=args.rate, duration_s=args.duration, params_file=args.params,
                    log_dir=args.log_dir, record_dir=args.record)
    result = launch.run()
    print(format_table(result['metrics'], f'{result["scenario"]} with the {result["controller"]} '
                                          'controller, node graph over DDS'))
    print(format_rates(result))
    if result.get('bag'):
        print(f"recorded {result['bag']}:")
        for topic, n in sorted(result['bag_counts'].items()):
            print(f'  {topic:<32} {n:8d}')
    if args.json:
        write_json(args.json, dict(result['metrics'], scenario=result['scenario'],
                                   controller=result['controller'], rates_hz=result['rates_hz'],
                                   loop=result['plant']))
        print(f'metrics: {args.json}')
    return 0


def cmd_play(args):
    import rclpy
    from .nodes.player import Player, parse_remaps
    remaps = parse_remaps(args.remap)
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    player = None
    try:
        player = Player(args.bag, context, rate=args.rate, topics=args.topics, remaps=remaps,
                        publish_clock=args.clock)
        executor.add_node(player)
        loops = 0
        while True:
            n = player.play_once(executor, delay_s=args.delay if loops == 0 else 0.0)
            loops += 1
            print(f'played {n} messages from {args.bag}' + (f' (loop {loops})' if args.loop else ''))
            if not args.loop or n == 0:
                break
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # let reliable deliveries finish
            executor.spin_once(timeout_sec=0.05)
    finally:
        if player is not None:
            player.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
    return 0


def cmd_bag(args):
    from .bag import BagReader, repair
    if args.bag_command == 'repair':
        path, counts = repair(args.bag)
        print(f'repaired {path}: {sum(counts.values())} messages')
        for topic, n in sorted(counts.items()):
            print(f'  {topic:<32} {n:8d}')
    else:
        reader = BagReader(args.bag)
        counts = reader.counts()
        print(f'{args.bag}: {sum(counts.values())} messages')
        for topic, (msgtype, _) in sorted(reader.topics.items()):
            print(f'  {topic:<32} {counts.get(topic, 0):8d}  {msgtype}')
    return 0


def cmd_analyze(args):
    from .analysis import analyze
    from .io import write_json
    from .metrics import format_table
    metrics, run = analyze(args.bag)
    print(format_table(metrics, f'{args.bag}: {run.truth_topic} against the reference path'))
    if args.json:
        write_json(args.json, dict(metrics, bag=str(args.bag), truth_topic=run.truth_topic))
        print(f'metrics: {args.json}')
    if args.plots:
        from .plots import run_figures
        for path in run_figures(run, args.plots, title=str(args.bag).rstrip('/').split('/')[-1]):
            print(f'plot: {path}')
    return 0


def cmd_surface(args):
    from .controller import load_preset
    from .surface import write_surfaces
    preset = load_preset(args.config)
    for path in write_surfaces(preset, args.out):
        print(path)
    return 0


def cmd_bench(args):
    from .io import write_json
    from . import bench
    if args.bench_command == 'control':
        md, paths = bench.bench_control(args.out)
        print(md)
        for p in paths:
            print(f'written: {p}')
    else:
        figures = bench.bench_compute(graph=not args.no_graph, graph_duration_s=args.graph_duration)
        text = bench.format_compute(figures)
        print(text)
        out = args.json or f'{args.out}/compute.json'
        write_json(out, figures)
        from pathlib import Path
        Path(out).with_suffix('.txt').write_text(text + '\n')
        print(f'written: {out}')
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog=PROG, description='Hierarchical fuzzy navigation of '
                                     'differential-drive robots (Lin, Huang & Chuang 2005).')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    sub.required = True

    p = sub.add_parser('sim', help='run a scenario in-process and print its tracking metrics')
    p.add_argument('scenario', help='built-in scenario name or path to a scenario .yaml')
    p.add_argument('--controller', default='paper', help='paper, enhanced or a preset .yaml')
    p.add_argument('--set', action='append', metavar='KEY=VALUE',
                   help='override a preset key (steering.lookahead_m=0.3), a plant key '
                        '(plant.payload_kg=50) or a scenario key (scenario.speed_mps=0.4)')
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
    p.set_defaults(func=cmd_launch)

    p = sub.add_parser('play', help='publish a bag with its recorded timing and QoS')
    p.add_argument('bag', help='bag directory (or .mcap file)')
    p.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    p.add_argument('--topics', nargs='+', help='only these topics')
    p.add_argument('--remap', action='append', metavar='FROM:=TO', help='publish FROM on TO')
    p.add_argument('--loop', action='store_true', help='play again and again')
    p.add_argument('--clock', action='store_true', help='publish /clock from the bag time')
    p.add_argument('--delay', type=float, default=1.0, help='seconds to wait for subscribers first')
    p.set_defaults(func=cmd_play)

    p = sub.add_parser('analyze', help='metrics and plots of a recorded run')
    p.add_argument('bag', help='bag directory (or .mcap file)')
    p.add_argument('--json', help='write the metrics as JSON here')
    p.add_argument('--plots', metavar='DIR', help='write PNG figures here')
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser('surface', help='control surfaces of the rule bases (PNG and CSV)')
    p.add_argument('--config', default='paper', help='preset: paper, enhanced or a .yaml')
    p.add_argument('--out', default='out/surfaces', help='output directory')
    p.set_defaults(func=cmd_surface)

    p = sub.add_parser('bench', help='benchmarks: robustness matrix, compute costs')
    bench_sub = p.add_subparsers(dest='bench_command', metavar='WHICH')
    bench_sub.required = True
    q = bench_sub.add_parser('control', help='every controller x scenario x plant perturbation')
    q.add_argument('--out', default='bench', help='directory for the table, JSON and plot')
    q = bench_sub.add_parser('compute', help='fuzzy evaluation, plant step, real-time factors, '
                             'graph latency, recorder throughput')
    q.add_argument('--out', default='bench', help='directory for compute.json/.txt')
    q.add_argument('--json', help='write the figures here instead')
    q.add_argument('--no-graph', action='store_true', help='skip the DDS figures')
    q.add_argument('--graph-duration', type=float, default=60.0, help='seconds of graph run')
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser('bag', help='inspect or repair a bag')
    bag_sub = p.add_subparsers(dest='bag_command', metavar='ACTION')
    bag_sub.required = True
    q = bag_sub.add_parser('info', help='topics, types and message counts')
    q.add_argument('bag')
    q = bag_sub.add_parser('repair', help='recover a bag left without footer or metadata.yaml')
    q.add_argument('bag')
    p.set_defaults(func=cmd_bag)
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
