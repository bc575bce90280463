"""The closed loop in one process: plant, encoders, odometry, FS and the
velocity loops at the controller's sample time."""
import math
import time
from dataclasses import dataclass

import numpy as np

from sim_plant.dynamics import DiffDrivePlant, PlantState
from sim_plant.encoders import Encoders
from .metrics import tracking_metrics
from .reference import SampledReference

LOG_COLUMNS = ('t_s', 'x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps', 'ref_x_m', 'ref_y_m',
               'ref_theta_rad', 'ref_v_mps', 'ref_w_radps', 'v_cmd_mps', 'w_cmd_radps',
               'odom_x_m', 'odom_y_m', 'odom_theta_rad', 'left_V', 'right_V')


@dataclass
class RunResult:
    columns: tuple
    log: np.ndarray            # one row per control sample, LOG_COLUMNS
    metrics: dict
    reference: SampledReference


def run_closed_loop(scenario, preset, robot):
    """Simulate `scenario` with the controller `preset` on the plant `robot`."""
    ts = preset.sample_time_s
    substeps = max(1, int(round(ts / robot.plant_step_s)))
    if abs(substeps * robot.plant_step_s - ts) > 1e-9:
        raise ValueError(f'plant_step_s {robot.plant_step_s} must divide the sample time {ts}')
    x0, y0, th0 = scenario.initial_pose
    plant = DiffDrivePlant(robot, PlantState(x_m=x0, y_m=y0, theta_rad=th0))
    encoders = Encoders(robot)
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
        for _ in range(substeps):
            step(u_l, u_r)
    wall = time.perf_counter() - wall0
    log = np.array(rows)
    c = LOG_COLUMNS.index
    metrics = tracking_metrics(log[:, 0], log[:, c('x_m')], log[:, c('y_m')],
                               log[:, c('theta_rad')], log[:, c('v_mps')], log[:, c('w_radps')],
                               sampled, wall_time_s=wall)
    return RunResult(LOG_COLUMNS, log, metrics, sampled)
