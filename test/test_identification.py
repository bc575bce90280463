"""Identification against a hidden truth: records from the plant on a perturbed
robot (2048-tick encoders with noise), fitted from config/robot.yaml."""
import math
from dataclasses import replace

import numpy as np
import pytest

from sim_plant.identification import (DEFAULT_KEYS, Record, get_value, identify,
                                            with_values)
from sim_plant.dynamics import DiffDrivePlant
from sim_plant.encoders import Encoders
from hfuzzy_nav.core.robot import load_robot

DT = 0.01
DURATION_S = 30.0


def hidden_truth(start):
    """Resistances +30 %, back-EMF -15 %, payload +40 kg, viscous x2, Coulomb x1.5."""
    new = {}
    for key in DEFAULT_KEYS:
        v = get_value(start, key)
        new[key] = (v * 1.3 if 'resistance' in key else v * 0.85 if 'back_emf' in key else
                    v + 40.0 if key == 'payload_kg' else v * 2.0 if key.startswith('viscous')
                    else v * 1.5)
    return replace(with_values(start, new), encoder_ticks_per_rev=2048,
                   encoder_noise_std_rad=0.0005, random_seed=7)


def excitation(duration_s, dt=DT, amplitude_V=12.0, seed=3):
    """(t, volts (n, 2)): a third common-mode and differential steps, a third chirps,
    a third PRBS; within +-amplitude_V."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s / dt))
    t = np.arange(n) * dt
    seg = duration_s / 3.0
    cm, df = np.zeros(n), np.zeros(n)
    steps_c, steps_d = (1, 0.3, -0.5, 0.8, 0.0, -1.0), (0, 1, -1, 0.5, -0.5, 1)
    hold = int(round(0.4 / dt))
    bits_c = rng.choice([-1.0, 0.3, 1.0], size=n // hold + 2)
    bits_d = rng.choice([-1.0, 1.0], size=n // hold + 2)
    for k, tk in enumerate(t):
        if tk < seg:
            cm[k] = 0.6 * steps_c[int(tk / (seg / 6)) % 6]
            df[k] = 0.3 * steps_d[int(tk / (seg / 6) + 0.5) % 6]
        elif tk < 2 * seg:
            tau = tk - seg
            cm[k] = 0.5 * math.sin(2 * math.pi * (0.05 * tau + 0.75 * tau * tau / seg))
            df[k] = 0.3 * math.sin(2 * math.pi * (0.03 * tau + 0.6 * tau * tau / seg) + 1.0)
        else:
            i = k - int(2 * seg / dt)
            cm[k] = 0.5 * bits_c[i // hold]
            df[k] = 0.3 * bits_d[(i + hold // 2) // hold]
    return t, amplitude_V * np.column_stack([cm - df, cm + df])


def plant_record(robot, t, volts, dt=DT):
    """Run the plant (at rest) with volts[k] held over [t_k, t_k+1): encoder angles
    and wheel torques r_g K i at every t_k."""
    plant = DiffDrivePlant(robot)
    enc = Encoders(robot)
    st = plant.state
    sub = int(round(dt / robot.plant_step_s))
    gl = robot.gear_ratio * robot.left_motor.back_emf_constant_Vs_per_rad
    gr = robot.gear_ratio * robot.right_motor.back_emf_constant_Vs_per_rad
    angles, efforts = [enc.read(0.0, 0.0)], [(0.0, 0.0)]
    for k in range(len(t) - 1):
        for _ in range(sub):
            plant.step(*volts[k])
        angles.append(enc.read(st.left_wheel_rad, st.right_wheel_rad))
        efforts.append((gl * st.left_A, gr * st.right_A))
    return np.array(angles), np.array(efforts)


def make_record(robot, duration_s=DURATION_S, effort=True, seed=3):
    t, volts = excitation(duration_s, seed=seed)
    angles, efforts = plant_record(robot, t, volts)
    return Record(t, volts[:-1], angles, None, efforts if effort else None)


@pytest.fixture(scope='module')
def start():
    return load_robot()


@pytest.fixture(scope='module')
def truth(start):
    return hidden_truth(start)


@pytest.fixture(scope='module')
def with_effort(start, truth):
    return identify(make_record(truth), start)


@pytest.fixture(scope='module')
def without_effort(start, truth):
    return identify(make_record(truth, effort=False), start)


def test_with_effort_every_parameter_recovered(with_effort, truth):
    res = with_effort
    assert res.used_effort and not res.held
    for key in DEFAULT_KEYS:
        true = get_value(truth, key)
        tol = 0.10 if key == 'payload_kg' else 0.05
        assert abs(res.values[key] - true) <= tol * abs(true), (key, res.values[key], true)
        assert res.ci95[key] is not None and res.ci95[key] < tol * abs(true)
    assert res.validation_rms_pct < 2.0 and res.fit_rms_pct < 2.0
    assert 'identification time' in res.table()


def test_without_effort_combinations_recovered_and_the_rest_named(without_effort, truth):
    res = without_effort
    g = truth.gear_ratio
    assert not res.used_effort
    # Speeds alone cannot split back-EMF damping from viscous friction.
    assert 'viscous_friction_Nms_per_rad' in res.held
    assert 'not identifiable' in res.table() and 'viscous_friction_Nms_per_rad' in res.table()
    v = res.values
    for side in ('left', 'right'):
        k, r = f'{side}_motor.back_emf_constant_Vs_per_rad', f'{side}_motor.armature_resistance_ohm'
        tk, tr = get_value(truth, k), get_value(truth, r)
        tcv = truth.viscous_friction_Nms_per_rad
        assert v[k] / v[r] == pytest.approx(tk / tr, rel=0.05)
        damping = (g * v[k]) ** 2 / v[r] + v['viscous_friction_Nms_per_rad']
        assert damping == pytest.approx((g * tk) ** 2 / tr + tcv, rel=0.05)
        named = [c for c in res.combinations if c.name.startswith(side) and 'damping' in c.name]
        assert named and named[0].value == pytest.approx(damping, rel=1e-6)
    for key in ('payload_kg', 'coulomb_friction_Nm'):
        if key not in res.held:
            assert v[key] == pytest.approx(get_value(truth, key), rel=0.10 if key == 'payload_kg'
                                           else 0.05)
    assert res.validation_rms_pct < 2.0


def test_identified_model_in_closed_loop_s_curve(with_effort, without_effort, start, truth):
    from hfuzzy_nav.core.presets import load_preset
    from hfuzzy_nav.core.scenarios import load_scenario
    from hfuzzy_nav.sim.simulate import run_closed_loop
    scenario, preset = load_scenario('s_curve'), load_preset('paper')
    enc = dict(encoder_ticks_per_rev=truth.encoder_ticks_per_rev,
               encoder_noise_std_rad=truth.encoder_noise_std_rad, random_seed=truth.random_seed)
    ref = run_closed_loop(scenario, preset, start, truth).metrics['max_position_error_m']
    for res in (with_effort, without_effort):
        got = run_closed_loop(scenario, preset, start, replace(res.robot, **enc)).metrics
        assert abs(got['max_position_error_m'] - ref) <= 0.005, (got['max_position_error_m'], ref)


def test_refusals(start, truth):
    rec = make_record(truth, duration_s=6.0)
    const = Record(rec.t_s, np.full_like(rec.volts, 5.0), rec.angles_rad, None, None)
    with pytest.raises(ValueError, match='too little excitation'):
        identify(const, start)
    same = Record(rec.t_s, np.column_stack([rec.volts[:, 0], rec.volts[:, 0]]), rec.angles_rad)
    with pytest.raises(ValueError, match='too little excitation'):
        identify(same, start)
    bad = rec.angles_rad.copy()
    bad[100, 1] = np.nan
    with pytest.raises(ValueError, match='NaN samples'):
        identify(Record(rec.t_s, rec.volts, bad), start)
    with pytest.raises(ValueError, match='too short'):
        identify(Record(rec.t_s[:50], rec.volts[:49], rec.angles_rad[:50]), start)
    with pytest.raises(ValueError, match='cannot fit'):
        identify(rec, start, keys=('wheel_radius_m',))
