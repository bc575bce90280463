"""`hfuzzy-nav plant`: the plant driven open loop by a voltage profile, or by
a bag's recorded wheel_voltages and compared with the bag's trajectory (the
paper's model-validation loop, Fig. 6)."""
import numpy as np

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.reports.analysis import load_run
from hfuzzy_nav.reports.result_files import write_csv, write_json
from hfuzzy_nav.sim.simulate import split_overrides
from sim_plant.open_loop import (TRAJECTORY_COLUMNS, read_voltage_csv, run_open_loop,
                                 run_voltage_steps)
from hfuzzy_nav.core.robot import load_robot


def replay_bag_voltages(robot, bag, run):
    """(trajectory, deviation in m per recorded sample): the plant, at rest at
    the bag's pose at its first voltage, driven by the bag's wheel_voltages
    (held between messages); `run` is the bag's RunData."""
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
    return traj, np.hypot(mx - tt[:, 1], my - tt[:, 2])[inside]


def bag_robot(run, robot_file, plant_overrides, bag):
    """The robot to replay a bag with: the file given (noting where it differs
    from the robot the bag was recorded with), else the bag's own, else the
    default robot (with a note: the bag does not say)."""
    from hfuzzy_nav.core import provenance
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA, robot_from_flat
    from hfuzzy_nav.core.schema import flatten
    recorded = provenance.robot_values(run.provenance or {})
    if robot_file or recorded is None:
        if recorded is None:
            print(f'note: {bag} does not say which robot it was recorded with: '
                  f'{robot_file or "config/robot.yaml"} is used')
        robot = load_robot(robot_file, plant_overrides, '--set plant')
        if recorded is not None:
            given = ROBOT_SCHEMA.check_tree(*_robot_tree(robot_file, plant_overrides))
            differ = sorted(k for k in given if k in recorded and given[k] != recorded[k])
            if differ:
                print(f'note: {bag} was recorded with another robot; differing: '
                      + ', '.join(f'{k} {recorded[k]} (bag) vs {given[k]}' for k in differ[:8]))
        return robot
    source = f'{bag}: recorded robot'
    values = ROBOT_SCHEMA.check_flat(dict(recorded, **flatten(plant_overrides or {})), source)
    print(f'robot: as recorded in {bag}')
    return robot_from_flat(values, source)


def _robot_tree(robot_file, plant_overrides):
    from hfuzzy_nav.core.robot import load_robot_dict
    return load_robot_dict(robot_file, plant_overrides, '--set plant')


def plant_command(voltages, bag, robot_file, assignments, csv_path, json_path, strict=False):
    _, _, plant_ov, _ = split_overrides(['plant.' + s if not s.startswith('plant.') else s
                                         for s in assignments or ()])
    if bag:
        run = load_run(bag, strict)
        robot = bag_robot(run, robot_file, plant_ov, bag)
        traj, dev = replay_bag_voltages(robot, bag, run)
        print(f'model driven by {run.volts.shape[0]} recorded wheel_voltages: deviation from '
              f'{run.truth_topic} max {dev.max():.4f} m, final {dev[-1]:.4f} m')
    else:
        robot = load_robot(robot_file, plant_ov, '--set plant')
        traj = run_open_loop(robot, read_voltage_csv(voltages))
    last = dict(zip(TRAJECTORY_COLUMNS, traj[-1]))
    print(f'{len(traj)} samples at {robot.plant_step_s} s; final pose x={last["x_m"]:.4f} m '
          f'y={last["y_m"]:.4f} m theta={last["theta_rad"]:.4f} rad, '
          f'v={last["v_mps"]:.4f} m/s w={last["w_radps"]:.4f} rad/s')
    if csv_path:
        write_csv(csv_path, TRAJECTORY_COLUMNS, traj)
        print(f'trajectory: {csv_path}')
    if json_path:
        write_json(json_path, {c: traj[:, k].tolist() for k, c in enumerate(TRAJECTORY_COLUMNS)})
        print(f'trajectory: {json_path}')
