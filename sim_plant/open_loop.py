"""Open-loop runs: a piecewise-linear voltage profile through the plant, as
the paper validated its model against the prototype."""
import csv
import math

import numpy as np

from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.reference import PiecewiseLinear
from sim_plant.dynamics import DiffDrivePlant

TRAJECTORY_COLUMNS = ('t_s', 'x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps', 'left_wheel_radps',
                      'right_wheel_radps', 'left_A', 'right_A')
VOLTAGE_COLUMNS = ('t_s', 'left_V', 'right_V')


def read_voltage_csv(path):
    """[(t_s, left_V, right_V)] from a CSV with those columns; ConfigError on bad input."""
    try:
        with open(path, newline='') as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            rows = list(reader)
    except FileNotFoundError:
        raise ConfigError(path, 'file', 'not found') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(path, 'file', f'cannot be read: {exc}') from None
    if header is None or [h.strip() for h in header] != list(VOLTAGE_COLUMNS):
        raise ConfigError(path, 'header', f'must be {",".join(VOLTAGE_COLUMNS)}, got {header}')
    points = []
    for n, row in enumerate(rows, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 3:
            raise ConfigError(path, f'line {n}', f'expected 3 values, got {len(row)}')
        try:
            values = [float(c) for c in row]
        except ValueError:
            raise ConfigError(path, f'line {n}', f'not a number in {row}') from None
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(path, f'line {n}', f'NaN or infinite value in {row}')
        if points and values[0] <= points[-1][0]:
            raise ConfigError(path, f'line {n}', f'times must increase strictly ({values[0]} '
                              f'after {points[-1][0]})')
        points.append(tuple(values))
    if len(points) < 2:
        raise ConfigError(path, 'rows', 'need at least two voltage points')
    if points[0][0] != 0.0:
        raise ConfigError(path, 'line 2', 'the profile must start at t_s = 0')
    return points


def run_open_loop(robot, points):
    """Drive the plant through the profile; a (steps+1, 10) array of TRAJECTORY_COLUMNS."""
    left = PiecewiseLinear([(p[0], p[1]) for p in points])
    right = PiecewiseLinear([(p[0], p[2]) for p in points])
    plant = DiffDrivePlant(robot)
    h = robot.plant_step_s
    n = int(math.floor(points[-1][0] / h + 1e-9))
    st = plant.state

    def row():
        wl, wr = plant.wheel_speeds_radps()
        return (st.t_s, st.x_m, st.y_m, st.theta_rad, st.v_mps, st.w_radps, wl, wr,
                st.left_A, st.right_A)

    out = [row()]
    for k in range(n):
        t0, t1 = k * h, (k + 1) * h
        plant.step(left(t0), right(t0), left(t1), right(t1))
        st.t_s = t1  # no accumulated rounding in the time column
        out.append(row())
    return np.array(out)


def run_voltage_steps(robot, steps, initial_pose=(0.0, 0.0, 0.0), end_time_s=None):
    """Drive the plant, at rest at `initial_pose` at the first step's time, with
    voltages held from each (t_s, left_V, right_V) to the next (what a motor
    driver does with a command stream). Returns rows of TRAJECTORY_COLUMNS,
    one per plant step, times as in `steps`."""
    from sim_plant.dynamics import PlantState
    if len(steps) == 0:
        raise ValueError('no voltages to replay')
    x, y, th = initial_pose
    plant = DiffDrivePlant(robot, PlantState(x_m=x, y_m=y, theta_rad=th))
    h = robot.plant_step_s
    t0 = float(steps[0][0])
    end = float(end_time_s if end_time_s is not None else steps[-1][0])
    n = int(math.floor((end - t0) / h + 1e-9))
    st = plant.state
    out = []
    k_step = 0
    for k in range(n + 1):
        t = t0 + k * h
        while k_step + 1 < len(steps) and steps[k_step + 1][0] <= t + 1e-9:
            k_step += 1
        wl, wr = plant.wheel_speeds_radps()
        out.append((t, st.x_m, st.y_m, st.theta_rad, st.v_mps, st.w_radps, wl, wr,
                    st.left_A, st.right_A))
        if k < n:
            plant.step(steps[k_step][1], steps[k_step][2])
    return np.array(out)
