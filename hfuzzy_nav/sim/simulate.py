"""The closed loop in one process: plant, encoders, odometry, steering and
the velocity loops at the controller's sample time. The controllers read
the robot description; the plant reads it with the scenario's and the
command line's plant overrides, a model mismatch on purpose."""
import math
import time
from dataclasses import dataclass

import numpy as np

from hfuzzy_nav.core.config import deep_merge, parse_assignment
from hfuzzy_nav.core.errors import ConfigError, HfuzzyError
from hfuzzy_nav.core.metrics import tracking_metrics
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.reference import SampledReference
from hfuzzy_nav.core.scenarios import load_scenario
from sim_plant.dynamics import DiffDrivePlant, PlantState
from sim_plant.encoders import Encoders
from hfuzzy_nav.core.robot import load_robot

LOG_COLUMNS = ('t_s', 'x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps', 'ref_x_m', 'ref_y_m',
               'ref_theta_rad', 'ref_v_mps', 'ref_w_radps', 'v_cmd_mps', 'w_cmd_radps',
               'odom_x_m', 'odom_y_m', 'odom_theta_rad', 'left_V', 'right_V')


@dataclass
class RunResult:
    columns: tuple
    log: np.ndarray            # one row per control sample, LOG_COLUMNS
    metrics: dict
    reference: SampledReference


@dataclass
class RunInputs:
    scenario: object          # core.scenarios.Scenario
    preset: object            # core.presets.ControllerPreset
    robot: object             # RobotParams the controllers read
    plant: object             # RobotParams the plant simulates


EXAMPLES = {'robot': 'robot.wheel_radius_m=0.13', 'plant': 'plant.payload_kg=50',
            'scenario': 'scenario.speed_mps=0.4'}


def split_overrides(assignments):
    """--set KEY=VALUE texts split into preset overrides [(parts, value)], robot
    description overrides {nested} (controllers and plant), plant-only
    overrides {nested} and scenario overrides [(parts, value)]."""
    controller, robot, plant, scenario = [], {}, {}, []
    for text in assignments or ():
        parts, value = parse_assignment(text)
        if parts[0] in EXAMPLES and len(parts) < 2:
            raise HfuzzyError(f'--set {text}: name a {parts[0]} key, e.g. {EXAMPLES[parts[0]]}')
        if parts[0] in ('robot', 'plant'):
            node = robot if parts[0] == 'robot' else plant
            for p in parts[1:-1]:
                node = node.setdefault(p, {})
            node[parts[-1]] = value
        elif parts[0] == 'scenario':
            scenario.append((parts[1:], value))
        else:
            controller.append((parts, value))
    return controller, robot, plant, scenario


def load_run_inputs(scenario_name, controller_name, assignments=(), robot_file=None):
    """Scenario, preset, robot description and plant with every override applied."""
    controller_ov, robot_ov, plant_ov, scenario_ov = split_overrides(assignments)
    scenario = load_scenario(scenario_name, scenario_ov)
    preset = load_preset(controller_name, controller_ov)
    robot = load_robot(robot_file, robot_ov, '--set robot')
    plant = load_robot(robot_file, deep_merge(deep_merge(robot_ov, scenario.plant_overrides),
                                              plant_ov), '--set plant')
    return RunInputs(scenario, preset, robot, plant)


def run_closed_loop(scenario, preset, robot, plant_robot=None):
    """Simulate `scenario` with the controller `preset` reading the robot
    description `robot`, on a plant of `plant_robot` (default: the same)."""
    plant_robot = plant_robot or robot
    ts = preset.sample_time_s
    substeps = max(1, int(round(ts / plant_robot.plant_step_s)))
    if abs(substeps * plant_robot.plant_step_s - ts) > 1e-9:
        raise ConfigError('plant', 'plant_step_s', f'{plant_robot.plant_step_s} must divide the '
                          f"controller's sample_time_s {ts}")
    x0, y0, th0 = scenario.initial_pose
    plant = DiffDrivePlant(plant_robot, PlantState(x_m=x0, y_m=y0, theta_rad=th0))
    encoders = Encoders(plant_robot)
    odom = preset.make_odometry(robot.wheel_radius_m, robot.half_track_m,
                                x_m=x0, y_m=y0, theta_rad=th0)
    steering = preset.make_steering()
    velocity = preset.make_velocity_controller(robot.supply_voltage_V, robot.wheel_radius_m,
                                               robot.half_track_m)
    reference = scenario.reference
    sampled = SampledReference.from_reference(reference, step_s=0.01,
                                              end_time_s=max(reference.end_time_s, scenario.duration_s))
    steering.set_reference(sampled)
    position_mode = reference.mode == 'position'
    n = int(math.floor(scenario.duration_s / ts + 1e-9)) + 1
    rows = []
    append = rows.append
    st = plant.state
    step = plant.step
    wall0 = time.perf_counter()
    for k in range(n):
        t = k * ts
        left, right = encoders.read(st.left_wheel_rad, st.right_wheel_rad)
        v_m, w_m = odom.update(left, right, ts)
        rx, ry, rth, rv, rw = reference.at(t)
        if position_mode:
            v_d, w_d = steering.command(odom.x_m, odom.y_m, odom.theta_rad, rx, ry, rth, rv, rw)
        else:
            v_d, w_d = rv, rw
        u_l, u_r = velocity.step(v_d, w_d, v_m, w_m)
        append((t, st.x_m, st.y_m, st.theta_rad, st.v_mps, st.w_radps, rx, ry, rth, rv, rw,
                v_d, w_d, odom.x_m, odom.y_m, odom.theta_rad, u_l, u_r))
        step(u_l, u_r, substeps=substeps)
    wall = time.perf_counter() - wall0
    log = np.array(rows)
    c = LOG_COLUMNS.index
    metrics = tracking_metrics(log[:, 0], log[:, c('x_m')], log[:, c('y_m')],
                               log[:, c('theta_rad')], log[:, c('v_mps')], log[:, c('w_radps')],
                               sampled, wall_time_s=wall)
    return RunResult(LOG_COLUMNS, log, metrics, sampled)


def simulate(inputs):
    """run_closed_loop of loaded RunInputs."""
    return run_closed_loop(inputs.scenario, inputs.preset, inputs.robot, inputs.plant)


def report_run(inputs, result, json_path=None, csv_path=None):
    """Print the metrics table; write the metrics (JSON) and the time series (CSV)."""
    from hfuzzy_nav.core.metrics import format_table
    from hfuzzy_nav.reports.result_files import write_csv, write_json
    scenario, preset = inputs.scenario, inputs.preset
    print(format_table(result.metrics, f'{scenario.name} with the {preset.name} controller '
                                       f'({scenario.mode} mode)'))
    if json_path:
        write_json(json_path, dict(result.metrics, scenario=scenario.name, controller=preset.name))
        print(f'metrics: {json_path}')
    if csv_path:
        write_csv(csv_path, result.columns, result.log)
        print(f'time series: {csv_path}')
