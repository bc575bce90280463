"""The plant's exact-over-a-step integration against an independent
high-accuracy integration (scipy Radau) and analytic steady states."""
import dataclasses
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from sim_plant.dynamics import DiffDrivePlant
from hfuzzy_nav.core.robot import load_robot


def varying_volts(t):
    # Both signs, so the wheels reverse and Coulomb friction switches.
    return (6 + 5 * math.sin(1.3 * t) + 3 * math.sin(4.1 * t),
            6 + 5 * math.sin(0.7 * t + 1) - 4 * math.sin(3.3 * t))


def run_plant(robot, volts, duration_s):
    plant = DiffDrivePlant(robot)
    h = robot.plant_step_s
    for k in range(int(round(duration_s / h))):
        a, b = volts(k * h), volts((k + 1) * h)
        plant.step(a[0], a[1], b[0], b[1])
    return plant


def radau(plant, volts, duration_s):
    sol = solve_ivp(lambda t, y: plant.derivatives(t, y, volts), (0.0, duration_s), np.zeros(8),
                    method='Radau', rtol=1e-9, atol=1e-12)
    assert sol.success
    return sol.y[:, -1]


@pytest.mark.parametrize('overrides', [
    {},
    {'payload_kg': 50.0, 'disturbance_force_N': 20.0, 'disturbance_torque_Nm': 5.0,
     'slope_rad': 0.05, 'slope_downhill_direction_rad': 1.0},
], ids=['nominal', 'payload-disturbance-slope'])
def test_pose_matches_radau_within_0_1_mm_over_10_s(overrides):
    robot = replace(load_robot(), **overrides)
    plant = run_plant(robot, varying_volts, 10.0)
    y = radau(plant, varying_volts, 10.0)
    st = plant.state
    assert math.hypot(st.x_m - y[6], st.y_m - y[7]) <= 1e-4
    assert abs(st.theta_rad - y[5]) <= 1e-4
    assert abs(st.v_mps - y[0]) <= 1e-5 and abs(st.w_radps - y[1]) <= 1e-5
    assert abs(st.left_A - y[2]) <= 1e-3 and abs(st.right_A - y[3]) <= 1e-3
    assert math.hypot(y[6], y[7]) > 2.0  # it did travel


def test_stable_with_steps_far_beyond_the_electrical_time_constant():
    robot = replace(load_robot(), plant_step_s=0.02)  # 20 ms >> L/R of about 0.5-1 ms
    plant = run_plant(robot, lambda t: (24.0, 24.0), 5.0)
    assert all(math.isfinite(v) for v in dataclasses.astuple(plant.state))
    assert 0.5 < plant.state.v_mps < 3.0


def symmetric_robot(**kw):
    base = load_robot()
    return replace(base, right_motor=base.left_motor, **kw)


def test_equal_voltages_and_motors_drive_straight_at_the_analytic_speed():
    volts = 10.0
    robot = symmetric_robot()
    plant = run_plant(robot, lambda t: (volts, volts), 8.0)
    m = robot.left_motor
    k = robot.gear_ratio * m.back_emf_constant_Vs_per_rad
    r = robot.wheel_radius_m
    cv, cc = robot.viscous_friction_Nms_per_rad, robot.coulomb_friction_Nm

    def wheel_torque_balance(v):
        wheel = v / r
        current = (volts - k * wheel) / m.armature_resistance_ohm
        return k * current - cv * wheel - cc * math.tanh(wheel / robot.coulomb_smoothing_radps)

    v_ss = fsolve(lambda u: [wheel_torque_balance(u[0])], [1.0])[0]
    assert plant.state.v_mps == pytest.approx(v_ss, rel=0.01)
    assert abs(plant.state.w_radps) < 1e-9
    assert abs(plant.state.y_m) < 1e-9


def test_unequal_motors_at_equal_voltages_drive_the_analytic_left_circle():
    volts = 5.0
    robot = load_robot()
    plant = run_plant(robot, lambda t: (volts, volts), 12.0)
    r, b = robot.wheel_radius_m, robot.half_track_m
    mcd = robot.carried_mass_kg * robot.com_offset_m
    rg = robot.gear_ratio

    def balance(u):
        v, w = u
        torques = []
        for motor, wheel in ((robot.left_motor, (v - b * w) / r), (robot.right_motor, (v + b * w) / r)):
            k = rg * motor.back_emf_constant_Vs_per_rad
            i = (volts - k * wheel) / motor.armature_resistance_ohm
            torques.append(k * i - robot.viscous_friction_Nms_per_rad * wheel
                           - robot.coulomb_friction_Nm * math.tanh(wheel / robot.coulomb_smoothing_radps))
        force = (torques[0] + torques[1]) / r + mcd * w * w
        torque = b * (torques[1] - torques[0]) / r - mcd * w * v
        return [force, torque]

    v_ss, w_ss = fsolve(balance, [0.5, 0.1])
    assert w_ss > 0.0  # the weaker left motor makes it curve left
    assert plant.state.v_mps == pytest.approx(v_ss, rel=0.01)
    assert plant.state.w_radps == pytest.approx(w_ss, rel=0.01)


def test_voltages_saturate_at_the_supply():
    robot = symmetric_robot()
    fast = run_plant(robot, lambda t: (100.0, 100.0), 6.0)
    limit = run_plant(robot, lambda t: (robot.supply_voltage_V,) * 2, 6.0)
    assert fast.state.v_mps == pytest.approx(limit.state.v_mps, rel=1e-12)


def test_paper_printed_bbar_doubles_the_force():
    robot = symmetric_robot(coulomb_friction_Nm=0.0)
    physical = DiffDrivePlant(robot)
    printed = DiffDrivePlant(replace(robot, bbar_convention='paper_printed'))
    a1, _ = physical._a, physical._bm
    a2 = printed._a
    assert a2[0, 2] == pytest.approx(2 * a1[0, 2])


def test_slip_makes_the_wheels_turn_more_than_the_ground_needs():
    robot = symmetric_robot(left_slip_ratio=0.1, right_slip_ratio=0.1)
    plant = run_plant(robot, lambda t: (8.0, 8.0), 4.0)
    st = plant.state
    ground_wheel_rad = st.x_m / robot.wheel_radius_m
    assert st.left_wheel_rad == pytest.approx(ground_wheel_rad / 0.9, rel=1e-6)


def test_slope_pulls_the_robot_downhill():
    robot = symmetric_robot(slope_rad=0.1, slope_downhill_direction_rad=math.pi)
    plant = run_plant(robot, lambda t: (0.0, 0.0), 3.0)  # shorted motors brake, but it rolls
    assert plant.state.x_m < -0.01


def test_wheel_torques_are_the_motor_torque_at_the_wheel():
    from sim_plant.dynamics import DiffDrivePlant, PlantState, wheel_torques_Nm
    from hfuzzy_nav.core.robot import load_robot
    robot = load_robot()
    plant = DiffDrivePlant(robot, PlantState())
    for _ in range(40):                      # 0.1 s of unequal voltages
        plant.step(6.0, 3.0)
    left, right = wheel_torques_Nm(robot, plant.state)
    g = robot.gear_ratio
    assert left == g * robot.left_motor.back_emf_constant_Vs_per_rad * plant.state.left_A
    assert right == g * robot.right_motor.back_emf_constant_Vs_per_rad * plant.state.right_A
    assert left > right > 0.0                # 6 V against 3 V
