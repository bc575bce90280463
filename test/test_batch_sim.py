"""The batch simulator's lanes equal scalar `sim` runs of the same cases to
1e-9 on every metric: every built-in scenario, the fuzzy presets and the
baselines, three perturbed plants, in mixed batches. Both run the same
formulas, so this checks the compiler and the batch's bookkeeping (which
lane reads which row), not a second copy of the equations."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.scenarios import builtin_scenarios
from hfuzzy_nav.sim.batch_sim import run_lanes, saturated_fraction, simulate_batch
from hfuzzy_nav.sim.simulate import LOG_COLUMNS, load_run_inputs, simulate

PLANTS = {
    'payload, motors swapped': ['plant.payload_kg=50', 'plant.left_motor.armature_resistance_ohm=0.233',
                                'plant.right_motor.armature_resistance_ohm=0.476',
                                'plant.left_motor.back_emf_constant_Vs_per_rad=0.051',
                                'plant.right_motor.back_emf_constant_Vs_per_rad=0.057'],
    'encoder ticks and noise, friction': ['plant.encoder_ticks_per_rev=512',
                                          'plant.encoder_noise_std_rad=0.001',
                                          'plant.coulomb_friction_Nm=1.5',
                                          'plant.viscous_friction_Nms_per_rad=0.1'],
    'slope, slip, disturbance': ['plant.slope_rad=0.05', 'plant.slope_downhill_direction_rad=-1.5708',
                                 'plant.left_slip_ratio=0.08', 'plant.right_slip_ratio=0.03',
                                 'plant.disturbance_force_N=20', 'plant.disturbance_torque_Nm=4'],
}
METRES = ('max_position_error_m', 'rms_position_error_m', 'max_cross_track_error_m',
          'final_position_error_m', 'overshoot_m')
OTHERS = ('max_orientation_error_rad', 'v_rms_error_mps', 'w_rms_error_radps', 'sim_duration_s')


def cases_for(presets):
    return [(sc, pr, plant, load_run_inputs(sc, pr, sets))
            for sc in builtin_scenarios() for pr in presets for plant, sets in PLANTS.items()]


def compare(cases):
    result = simulate_batch([c[-1] for c in cases])
    worst = 0.0
    for (sc, pr, plant, inputs), m, sat in zip(cases, result.metrics, result.saturated_fraction):
        run = simulate(inputs)
        s = run.metrics
        where = f'{sc} / {pr} / {plant}'
        for key in METRES + OTHERS:
            assert m[key] == pytest.approx(s[key], abs=1e-9), (where, key, m[key], s[key])
            worst = max(worst, abs(m[key] - s[key]))
        if s['settling_time_s'] is None:
            assert m['settling_time_s'] is None, where
        else:
            assert m['settling_time_s'] == pytest.approx(s['settling_time_s'], abs=1e-9), where
        c = LOG_COLUMNS.index
        assert sat == saturated_fraction(run.log[:, c('left_V')], run.log[:, c('right_V')],
                                         inputs.robot.supply_voltage_V), where
    return worst


def test_fuzzy_lanes_equal_scalar_runs():
    worst = compare(cases_for(('paper', 'enhanced')))
    print(f'\nworst difference over every metric: {worst:.3g}')


def test_plain_python_lanes_equal_the_compiled_ones():
    """run_steps in plain Python (slow, so a short run) gives the compiled lanes'
    numbers exactly: the compiled code is the formulas' own."""
    import dataclasses
    cases = []
    for preset in ('enhanced', 'kanayama', 'pure_pursuit'):
        for sets in PLANTS.values():
            inputs = load_run_inputs('left_turn', preset, sets)
            cases.append(dataclasses.replace(
                inputs, scenario=dataclasses.replace(inputs.scenario, duration_s=0.6)))
    for part in (cases[:3], cases[3:6], cases[6:]):
        (plain, plain_sat), (fast, fast_sat) = run_lanes(part, compiled=False), run_lanes(part)
        assert plain == fast and plain_sat.tolist() == fast_sat.tolist()


def test_baseline_lanes_equal_scalar_runs():
    compare(cases_for(('kanayama', 'pure_pursuit', 'paper_fitted')))


def test_lanes_may_differ_in_preset_values():
    """One batch, one structure, a different lookahead and loop gain per lane.
    (Not lookahead 0 with feed-forward: on the reference the FS's bearing
    atan2(e_y, e_x) of a zero error is ill-conditioned, so rounding alone
    moves it; the paper preset has lookahead 0 but lags, so its error is not 0.)"""
    cases = []
    for k, look in enumerate((0.05, 0.1, 0.3)):
        sets = [f'steering.lookahead_m={look}', f'velocity_loops.linear.output_scale_V={4.0 + k}',
                'velocity_loops.angular.integral_gain_V_per_rad=5']
        cases.append(('s_curve', f'enhanced lookahead {look}', 'nominal',
                      load_run_inputs('s_curve', 'enhanced', sets)))
    compare(cases)


def test_a_lane_does_not_depend_on_its_batch_mates():
    """Every metric of a lane alone equals, bit for bit, the same lane among others
    (other scenarios, plants and preset values)."""
    cases = [c[-1] for c in cases_for(('enhanced',))]
    together = simulate_batch(cases + [load_run_inputs('s_curve', 'enhanced',
                                                       ['steering.lookahead_m=0.2'])])
    for k in (0, 4, 11, 20):
        alone = simulate_batch([cases[k]])
        assert alone.metrics[0] == together.metrics[k], k
        assert alone.saturated_fraction[0] == together.saturated_fraction[k], k


def test_results_come_back_in_the_callers_order():
    names = ['left_turn', 's_curve', 'left_turn']
    presets = ['kanayama', 'paper', 'enhanced']
    cases = [load_run_inputs(n, p) for n, p in zip(names, presets)]
    result = simulate_batch(cases)
    for case, m in zip(cases, result.metrics):
        assert m['max_position_error_m'] == pytest.approx(
            simulate(case).metrics['max_position_error_m'], abs=1e-9)
    assert result.simulated_s == pytest.approx(sum(m['sim_duration_s'] for m in result.metrics))
    assert math.isfinite(result.real_time_factor) and result.real_time_factor > 0


def test_an_empty_batch_is_empty():
    result = simulate_batch([])
    assert result.metrics == [] and np.asarray(result.saturated_fraction).size == 0


def test_worker_processes_give_the_same_lanes():
    cases = [load_run_inputs(n, 'enhanced', s) for n in ('left_turn', 'circle')
             for s in ([], ['plant.payload_kg=30'])]
    one = simulate_batch(cases)
    two = simulate_batch(cases, workers=2)
    assert one.metrics == two.metrics
    assert list(two.saturated_fraction) == list(one.saturated_fraction)


def test_plan_batches_groups_by_structure_and_splits_for_workers():
    from hfuzzy_nav.sim.batch_sim import plan_batches
    cases = [load_run_inputs('left_turn', p) for p in ('paper', 'enhanced', 'paper', 'kanayama')]
    batches = plan_batches(cases)
    assert sorted(map(sorted, batches)) == [[0, 2], [1], [3]]
    assert sorted(map(sorted, plan_batches(cases, workers=2))) == [[0], [1], [2], [3]]
    assert all(len(b) <= 1 for b in plan_batches(cases, max_lanes=1))


def test_distinct_plants_in_any_order_split_any_way_equal_scalar_runs():
    """Lanes reordered by plant, split by max_lanes and over two processes: each result
    still belongs to its own case."""
    sets = [[], ['plant.payload_kg=40'], ['plant.coulomb_friction_Nm=1.4'],
            ['plant.payload_kg=20', 'plant.slope_rad=0.04']]
    cases = [load_run_inputs(sc, 'enhanced', sets[k % len(sets)])
             for k, sc in enumerate(['circle', 'left_turn', 's_curve', 'left_turn', 'circle',
                                     's_curve', 'left_turn'])]
    result = simulate_batch(cases, max_lanes=2, workers=2)
    for case, m in zip(cases, result.metrics):
        s = simulate(case).metrics
        for key in METRES + OTHERS:
            assert m[key] == pytest.approx(s[key], abs=1e-9), (case.scenario.name, key)
