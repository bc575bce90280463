"""BatchPlant and CompiledBatchPlant against N DiffDrivePlants: every state
of every lane at every step to 1e-9, for batches of different robots under
varied voltages, in both of BatchPlant's ways of doing the linear step (a
dgemm per run of identical robots, per-lane coefficients by einsum), with
features on all lanes or on a few. exact_steps' stacked discretisation
equals the per-robot one bit for bit.

`.venv/bin/python test/test_batch_plant.py` prints the cost of a step at
N = 1,000 and 10,000 (a benchmark, not a test)."""
import math
import time
from dataclasses import replace

import numpy as np
import pytest

import sim_plant.batch_dynamics as batch_dynamics
from sim_plant import batch_dynamics_kernel as plant_kernel
from sim_plant.batch_dynamics import BatchPlant, exact_steps
from sim_plant.batch_dynamics_kernel import CompiledBatchPlant
from sim_plant.dynamics import DiffDrivePlant, PlantState, continuous_model, discretise
from hfuzzy_nav.core.robot import load_robot

needs_numba = pytest.mark.skipif(not plant_kernel.AVAILABLE, reason='numba is not installed')
BOTH = [BatchPlant, pytest.param(CompiledBatchPlant, marks=needs_numba)]

FIELDS = ('t_s', 'x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps', 'left_A', 'right_A',
          'left_wheel_rad', 'right_wheel_rad')
TOL = 1e-9


def variants():
    base = load_robot()
    return {
        'nominal': base,
        'payload': replace(base, payload_kg=50.0),
        'swapped': replace(base, left_motor=base.right_motor, right_motor=base.left_motor),
        'coulomb': replace(base, coulomb_friction_Nm=1.5),
        'slope': replace(base, slope_rad=0.05, slope_downhill_direction_rad=0.7),
        'disturbance': replace(base, disturbance_force_N=20.0, disturbance_torque_Nm=5.0),
        'slip': replace(base, left_slip_ratio=0.1, right_slip_ratio=0.03),
        'printed': replace(base, bbar_convention='paper_printed'),
        'frictionless': replace(base, coulomb_friction_Nm=0.0, viscous_friction_Nms_per_rad=0.0,
                                com_offset_m=0.0),
        'everything': replace(base, payload_kg=20.0, coulomb_friction_Nm=1.0, slope_rad=-0.1,
                              slope_downhill_direction_rad=-2.0, disturbance_force_N=15.0,
                              disturbance_torque_Nm=3.0, disturbance_frequency_hz=1.3,
                              left_slip_ratio=0.05, supply_voltage_V=12.0),
    }


def voltages(k, h, n):
    """Varied sequences per lane: sinusoids, steps past the supply, reversals, rest."""
    t = k * h
    lane = np.arange(n)
    left = 10.0 * np.sin(0.7 * t + lane) + np.where((k // 250 + lane) % 4 == 1, 30.0, 0.0)
    right = 9.0 * np.cos(1.1 * t + 0.5 * lane) - 4.0 * ((k // 400 + lane) % 3)
    right = np.where((k // 600 + lane) % 5 == 4, -right, right)
    left = np.where((k // 700 + lane) % 7 == 6, 0.0, left)
    return left, right


def compare(robots, states=None, steps=2000, volts=voltages, plant=BatchPlant):
    states = states or [None] * len(robots)
    batch = plant(robots, [replace(s) if s else None for s in states])
    scalar = [DiffDrivePlant(r, replace(s) if s else None) for r, s in zip(robots, states)]
    h = robots[0].plant_step_s
    worst = dict.fromkeys(FIELDS, 0.0)
    for k in range(steps):
        left, right = volts(k, h, len(robots))
        batch.step(left, right)
        for p, ul, ur in zip(scalar, left.tolist(), right.tolist()):
            p.step(ul, ur)
        for name in FIELDS:
            want = np.array([getattr(p.state, name) for p in scalar])
            err = float(np.max(np.abs(getattr(batch, name) - want)))
            worst[name] = max(worst[name], err)
            assert err <= TOL, f'{name} at step {k}: {err:.3g}'
    return batch, scalar, worst


def mixed_states(n):
    return [PlantState(t_s=0.3 * (i % 3), x_m=0.5 * i, y_m=-0.2 * i, theta_rad=1.3 * i - 2.0,
                       v_mps=0.1 * (i % 2), w_radps=-0.2 * (i % 3))
            if i % 2 else None for i in range(n)]


@pytest.mark.parametrize('plant', BOTH)
def test_different_robots_equal_their_scalar_plants(plant):
    robots = list(variants().values()) + [variants()['nominal']] * 2
    compare(robots, mixed_states(len(robots)), plant=plant)


@needs_numba
def test_every_feature_on_every_lane_equals_the_scalar_plants_compiled():
    e = variants()['everything']
    robots = [replace(e, payload_kg=10.0 * i, slope_downhill_direction_rad=i - 3.0,
                      disturbance_frequency_hz=0.2 * i, right_slip_ratio=0.02 * i,
                      random_seed=i) for i in range(7)]    # odd: the kernel's last lane alone
    compare(robots, mixed_states(7), steps=1500, plant=CompiledBatchPlant)


def test_per_lane_coefficients_equal_their_scalar_plants(monkeypatch):
    # Too many runs of identical robots for a dgemm each: per-lane coefficients, einsum.
    monkeypatch.setattr(batch_dynamics, 'MAX_RUNS', 0)
    robots = list(variants().values())
    compare(robots, mixed_states(len(robots)))


@pytest.mark.parametrize('max_runs', [0, 32])
def test_every_feature_on_every_lane_equals_the_scalar_plants(monkeypatch, max_runs):
    # As a Monte-Carlo batch: all lanes distinct, slope and disturbance everywhere.
    monkeypatch.setattr(batch_dynamics, 'MAX_RUNS', max_runs)
    e = variants()['everything']
    robots = [replace(e, payload_kg=10.0 * i, slope_downhill_direction_rad=i - 3.0,
                      disturbance_frequency_hz=0.2 * i, right_slip_ratio=0.02 * i,
                      random_seed=i) for i in range(6)]
    batch, _, _ = compare(robots, mixed_states(6), steps=1500)
    assert batch._slope.all and batch._dist.all and batch._folded == (max_runs > 0)


def test_interleaved_robots_switch_to_per_lane_coefficients():
    v = variants()
    robots = [v['payload'] if i % 2 else v['slip'] for i in range(batch_dynamics.MAX_RUNS + 4)]
    batch, _, _ = compare(robots, mixed_states(len(robots)), steps=400)
    assert not batch._folded


@pytest.mark.parametrize('plant', BOTH)
def test_robots_without_nonlinear_inputs_equal_their_scalar_plants(plant):
    v = variants()
    compare([v['frictionless'], replace(v['frictionless'], payload_kg=30.0)], steps=800,
            plant=plant)


@pytest.mark.parametrize('plant', BOTH)
def test_one_robot_on_every_lane_equals_the_scalar_plant(plant):
    robot = variants()['nominal']
    compare([robot] * 6, mixed_states(6), steps=1200, plant=plant)


def test_features_on_a_few_lanes_equal_their_scalar_plants():
    # Slope and disturbance on a minority of lanes: computed on those lanes only.
    v = variants()
    robots = [v['nominal']] * 5 + [v['slope']] + [v['payload']] * 3 + [v['disturbance']]
    batch, _, _ = compare(robots, mixed_states(len(robots)), steps=1200)
    assert not batch._slope.all and not batch._dist.all


def test_large_turns_per_step_take_the_exact_trig_path(monkeypatch):
    # A 50 ms plant step on a narrow 48 V robot turns ~1 rad per step: past the reach
    # of the Taylor series, so cos and sin, and the phasors recomputed.
    exact = []
    series = BatchPlant._expi

    def spy(*args):
        ok = series(*args)
        exact.append(not ok)
        return ok
    monkeypatch.setattr(BatchPlant, '_expi', staticmethod(spy))
    v = variants()
    robots = [replace(v[name], plant_step_s=0.05, half_track_m=0.1, supply_voltage_V=48.0)
              for name in ('nominal', 'slope', 'printed')]

    def spin(k, h, n):
        return np.full(n, 48.0), np.full(n, -48.0) * (1.0 if k < 60 else -0.5)
    compare(robots, steps=120, volts=spin)
    assert any(exact) and not all(exact)


@needs_numba
def test_large_turns_per_step_equal_the_scalar_plants_compiled():
    # Half turns past the series' reach: the kernel's trig branch.
    v = variants()
    robots = [replace(v[name], plant_step_s=0.05, half_track_m=0.1, supply_voltage_V=48.0)
              for name in ('nominal', 'slope', 'printed')]

    def spin(k, h, n):
        return np.full(n, 48.0), np.full(n, -48.0) * (1.0 if k < 60 else -0.5)
    batch, _, _ = compare(robots, steps=120, volts=spin, plant=CompiledBatchPlant)
    assert np.max(np.abs(batch.w_radps)) * 0.05 / 2 > plant_kernel.SMALL_ANGLE_RAD


def test_the_rotation_series_equals_cos_and_sin():
    rng = np.random.default_rng(4)
    for scale in (1e-10, 1e-5, 1e-3, 5e-3, 0.03, 0.1, 0.3, 0.45, 2.0):
        x = rng.uniform(-scale, scale, 500)
        out, x2, sinc = np.empty(500, complex), np.empty(500), np.empty(500)
        BatchPlant._expi(x, out, x2, sinc)
        assert np.max(np.abs(out.real - np.cos(x))) <= 4e-16
        assert np.max(np.abs(out.imag - np.sin(x))) <= 4e-16
        want = np.where(np.abs(x) > 1e-9, np.sin(x) / np.where(x == 0, 1.0, x), 1.0)
        assert np.max(np.abs(sinc - want)) <= 4e-16


@pytest.mark.parametrize('plant', BOTH)
def test_substeps_are_that_many_steps(plant):
    v = variants()
    robots = [v['everything'], v['slope'], v['nominal']]
    one, four = plant(robots), plant(robots)
    for k in range(300):
        left, right = voltages(k, 0.01, 3)
        for _ in range(4):
            one.step(left, right)
        four.step(left, right, substeps=4)
    # The numpy plant carries its heading phasor across calls, so bit for bit; the
    # kernel takes cos and sin of the heading afresh at each call: the same to rounding.
    tol = 0.0 if plant is BatchPlant else 1e-12
    for name in FIELDS:
        assert np.max(np.abs(getattr(one, name) - getattr(four, name))) <= tol, name


@pytest.mark.parametrize('plant', BOTH)
def test_lanes_must_share_the_plant_step(plant):
    robot = load_robot()
    with pytest.raises(ValueError, match='plant_step_s'):
        plant([robot, replace(robot, plant_step_s=0.005)])
    with pytest.raises(ValueError, match='at least one'):
        plant([])


@pytest.mark.parametrize('plant', BOTH)
def test_state_arrays_are_read_only_and_set_state_resyncs(plant):
    robot = variants()['slope']
    batch = plant([robot, robot])
    with pytest.raises(ValueError):
        batch.x_m[0] = 1.0
    start = PlantState(t_s=2.0, x_m=1.0, y_m=2.0, theta_rad=1.0, v_mps=0.3, w_radps=0.1)
    batch.set_state(1, start)
    assert batch.state(1) == start
    scalar = DiffDrivePlant(robot, replace(start))
    for _ in range(300):
        batch.step(np.array([5.0, 5.0]), np.array([6.0, 6.0]))
        scalar.step(5.0, 6.0)
    got = batch.state(1)
    for name in FIELDS:
        assert abs(getattr(got, name) - getattr(scalar.state, name)) <= TOL, name


@pytest.mark.parametrize('plant', BOTH)
def test_default_states_are_rest_at_the_origin(plant):
    batch = plant([load_robot()] * 3)
    for name in FIELDS:
        assert np.all(getattr(batch, name) == 0.0)
        assert getattr(batch, name).shape == (3,)


@pytest.mark.parametrize('plant', BOTH)
def test_wheel_speeds_equal_the_scalar_plants(plant):
    v = variants()
    robots = [v['slip'], v['printed'], v['everything']]
    batch = plant(robots)
    scalar = [DiffDrivePlant(r) for r in robots]
    for k in range(200):
        left, right = voltages(k, 0.0025, 3)
        batch.step(left, right)
        for p, ul, ur in zip(scalar, left.tolist(), right.tolist()):
            p.step(ul, ur)
    got = np.array(batch.wheel_speeds_radps())
    want = np.array([p.wheel_speeds_radps() for p in scalar]).T
    assert np.max(np.abs(got - want)) <= TOL


def test_stacked_exact_steps_equal_each_robots_bit_for_bit():
    v = variants()
    robots = list(v.values()) + [replace(v['everything'], payload_kg=3.0 * i, plant_step_s=0.001)
                                 for i in range(5)]
    batch_dynamics._EXACT.clear()
    got = exact_steps(robots + robots[:3])          # repeats come from the cache
    for robot, steps in zip(robots + robots[:3], got):
        a, bm = continuous_model(robot)
        for want, have in zip(discretise(a, bm, robot.plant_step_s), steps):
            assert np.array_equal(want, have)


def benchmark(sizes=(1_000, 10_000), steps=200):
    """Print the cost of one BatchPlant.step for a few mixes of robots and features."""
    base = load_robot()
    rng = np.random.default_rng(1)

    def mixes(n):
        yield 'nominal robot.yaml on every lane (Coulomb, m_c d)', [base] * n
        ten = [replace(base, payload_kg=10.0 * g) for g in range(10)]
        yield '10 robots, lanes grouped by robot', [ten[i * 10 // n] for i in range(n)]
        yield '10 robots interleaved (per-lane einsum)', [ten[i % 10] for i in range(n)]
        yield 'all distinct + slope + disturbance (Monte Carlo)', [
            replace(base, payload_kg=float(rng.uniform(0, 500)),
                    slope_rad=float(rng.uniform(-0.5, 0.5)),
                    disturbance_force_N=float(rng.uniform(0, 1000)),
                    disturbance_torque_Nm=float(rng.uniform(0, 500)),
                    left_slip_ratio=float(rng.uniform(0, 0.5))) for _ in range(n)]

    kinds = [BatchPlant] + ([CompiledBatchPlant] if plant_kernel.AVAILABLE else [])
    for n in sizes:
        for (label, robots), kind in ((m, k) for m in mixes(n) for k in kinds):
            label = f'{kind.__name__}: {label}'
            t0 = time.perf_counter()
            plant = kind(robots)
            build = time.perf_counter() - t0
            left, right = rng.uniform(6.0, 12.0, n), rng.uniform(6.0, 12.0, n)
            plant.step(left, right, 20)
            best = math.inf
            for _ in range(3):
                t0 = time.perf_counter()
                for _ in range(steps // 4):
                    plant.step(left, right, substeps=4)    # a 10 ms control period
                best = min(best, (time.perf_counter() - t0) / (steps // 4 * 4))
            print(f'N={n:6d}  {best * 1e6:7.1f} us/step  (build {build:5.2f} s)  {label}')


if __name__ == '__main__':
    benchmark()
