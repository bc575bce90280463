"""`hfuzzy-nav`: the command line of the package, one subcommand per job."""
import argparse
import sys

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


def cmd_plant(args):
    from sim_plant.open_loop import TRAJECTORY_COLUMNS, read_voltage_csv, run_open_loop
    from sim_plant.params import load_robot
    from .io import write_csv, write_json
    _, plant_ov, _ = _split_overrides(['plant.' + s if not s.startswith('plant.') else s
                                       for s in args.set or ()])
    robot = load_robot(args.robot, plant_ov)
    points = read_voltage_csv(args.voltages)
    traj = run_open_loop(robot, points)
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
                    log_dir=args.log_dir)
    result = launch.run()
    print(format_table(result['metrics'], f'{result["scenario"]} with the {result["controller"]} '
                                          'controller, node graph over DDS'))
    print(format_rates(result))
    if args.json:
        write_json(args.json, dict(result['metrics'], scenario=result['scenario'],
                                   controller=result['controller'], rates_hz=result['rates_hz'],
                                   loop=result['plant']))
        print(f'metrics: {args.json}')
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
    p.add_argument('voltages', help='CSV with columns t_s,left_V,right_V (piecewise linear)')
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
    p.set_defaults(func=cmd_launch)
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


if __name__ == '__main__':
    sys.exit(main())
