"""`bench control --monte-carlo`: the draws (deterministic, inside the declared
bounds, a checked distributions file), the summary's arithmetic, and the
command end to end."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from hfuzzy_nav.core.config import load_yaml
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.studies.monte_carlo import (COLUMNS, default_spec_file, draw_cases, draw_plant,
                                          load_spec, percentile, summarize)
from ros_harness import ROOT
from hfuzzy_nav.core.robot import load_robot


def spec_dict(**changes):
    """The shipped distributions with dotted `changes` ('a__b' for 'a.b')."""
    data = load_yaml(default_spec_file())
    for dotted, value in changes.items():
        *parents, last = dotted.split('__')
        node = data
        for p in parents:
            node = node[p]
        node[last] = value
    return data


def test_draws_are_deterministic_per_seed_and_stable_in_n():
    a, b = draw_cases(8, 1), draw_cases(8, 1)
    assert a == b
    other = draw_cases(8, 2)
    assert [d['plant_overrides'] for d in other] != [d['plant_overrides'] for d in a]
    assert draw_cases(4, 1) == a[:4]       # draw i does not depend on n
    assert [d['draw'] for d in a] == list(range(8))
    for d in a:
        assert d['plant_overrides']['random_seed'] == d['seed']
        assert set(d['values']) == set(COLUMNS)


def test_draws_stay_inside_the_declared_bounds():
    spec = load_spec()
    v = spec.values
    nominal = load_robot()
    draws = draw_cases(300, 7)
    scales = {'armature_resistance_ohm': 'armature_resistance_scale',
              'back_emf_constant_Vs_per_rad': 'back_emf_constant_scale'}

    def within(x, name):
        return v[name + '.low'] <= x <= v[name + '.high']

    for d in draws:
        ov, val = d['plant_overrides'], d['values']
        assert d['scenario'] in spec.scenarios and d['scenario'] != 'velocity_profile'
        assert ov['encoder_ticks_per_rev'] in spec.ticks
        assert isinstance(ov['encoder_ticks_per_rev'], int)
        assert 0 <= d['seed'] <= 2 ** 31 - 1
        for name in ('payload_kg', 'encoder_noise_std_rad', 'slope_rad',
                     'slope_downhill_direction_rad', 'disturbance_force_N',
                     'disturbance_torque_Nm'):
            assert within(ov[name], name), (name, ov[name])
        assert within(val['viscous_friction_scale'], 'viscous_friction_scale')
        assert within(val['coulomb_friction_scale'], 'coulomb_friction_scale')
        assert ov['viscous_friction_Nms_per_rad'] == pytest.approx(
            nominal.viscous_friction_Nms_per_rad * val['viscous_friction_scale'])
        for side in ('left', 'right'):
            assert within(ov[f'{side}_slip_ratio'], 'slip_ratio')
            source = getattr(nominal, ('right' if (side == 'left') == val['motor_swap'] else 'left')
                             + '_motor')
            for key, scale in scales.items():
                factor = val[f'{side}_{scale}']
                assert within(factor, scale)
                assert ov[f'{side}_motor'][key] == pytest.approx(getattr(source, key) * factor)
    # The draws spread over their ranges, and every choice comes up.
    assert {d['scenario'] for d in draws} == set(spec.scenarios)
    assert {d['plant_overrides']['encoder_ticks_per_rev'] for d in draws} == set(spec.ticks)
    swaps = np.mean([d['values']['motor_swap'] for d in draws])
    assert abs(swaps - v['motor_swap_probability']) < 0.1
    payload = [d['plant_overrides']['payload_kg'] for d in draws]
    assert max(payload) - min(payload) > 0.8 * (v['payload_kg.high'] - v['payload_kg.low'])
    ra = [d['values']['left_armature_resistance_scale'] for d in draws]
    assert np.mean(ra) == pytest.approx(1.0, abs=0.03)
    assert np.std(ra) == pytest.approx(v['armature_resistance_scale.sd'], rel=0.25)
    for d in draws[:5]:
        draw_plant(d)     # a valid robot


@pytest.mark.parametrize('changes, key', [
    ({'payload_kg__high': 1e9}, 'payload_kg.high'),
    ({'payload_kg__high': 'lots'}, 'payload_kg.high'),
    ({'payload_kg__low': 30.0, 'payload_kg__high': 10.0}, 'payload_kg.high'),
    ({'motor_swap_probability': 1.5}, 'motor_swap_probability'),
    ({'armature_resistance_scale__sd': -0.1}, 'armature_resistance_scale.sd'),
    ({'armature_resistance_scale__mean': 1.5}, 'armature_resistance_scale.mean'),
    ({'back_emf_constant_scale__low': 0.0}, 'back_emf_constant_scale.low'),
    ({'scenario__choices': ['circle', 'velocity_profile']}, 'scenario.choices[1]'),
    ({'scenario__choices': []}, 'scenario.choices'),
    ({'encoder_ticks_per_rev__choices': [0, 512.5]}, 'encoder_ticks_per_rev.choices[1]'),
    ({'encoder_ticks_per_rev__choices': [0, -4]}, 'encoder_ticks_per_rev.choices'),
    ({'slope_rad__high': float('nan')}, 'slope_rad.high'),
    ({'disturbance_force_N__sd': 1.0}, 'disturbance_force_N.sd'),
])
def test_a_bad_distributions_file_names_the_key(tmp_path, changes, key):
    path = tmp_path / 'mc.yaml'
    path.write_text(yaml.safe_dump(spec_dict(**changes)))
    with pytest.raises(ConfigError) as err:
        draw_cases(2, 1, spec=path)
    assert err.value.key == key
    assert str(path) in str(err.value) and key in str(err.value)


def test_a_missing_quantity_is_named(tmp_path):
    data = spec_dict()
    del data['disturbance_torque_Nm']['high']
    with pytest.raises(ConfigError, match='disturbance_torque_Nm.high: missing'):
        load_spec(data)


def test_a_motor_swap_draw_swaps_the_motors():
    nominal = load_robot()
    exact = dict(armature_resistance_scale__sd=0.0, back_emf_constant_scale__sd=0.0)
    for d in draw_cases(3, 5, spec=spec_dict(motor_swap_probability=1.0, **exact)):
        plant = draw_plant(d)
        assert d['values']['motor_swap'] is True
        assert plant.left_motor == nominal.right_motor and plant.right_motor == nominal.left_motor
    for d in draw_cases(3, 5, spec=spec_dict(motor_swap_probability=0.0, **exact)):
        plant = draw_plant(d)
        assert d['values']['motor_swap'] is False
        assert plant.left_motor == nominal.left_motor and plant.right_motor == nominal.right_motor


def _row(controller, draw, max_err, rms, settling=0.0, sat=0.0):
    metrics = {'max_position_error_m': max_err, 'rms_position_error_m': rms,
               'max_cross_track_error_m': max_err, 'max_orientation_error_rad': 0.1,
               'final_position_error_m': 0.0, 'overshoot_m': 0.0, 'settling_time_s': settling,
               'v_rms_error_mps': 0.0, 'w_rms_error_radps': 0.0, 'sim_duration_s': 10.0,
               'wall_time_s': None, 'real_time_factor': None}
    return {'controller': controller, 'draw': draw, 'scenario': 'circle', 'metrics': metrics,
            'saturated_fraction': sat}


def test_the_summary_percentiles_and_best_shares():
    a_err = [0.10, 0.20, 0.30, 0.40, 0.50]
    b_err = [0.10, 0.30, 0.20, 0.10, 0.60]     # ties A on draw 0
    c_err = [0.90, 0.90, 0.90, 0.05, 0.90]
    a_settle = [1.0, None, 3.0, 2.0, None]     # never settled twice
    rows = ([_row('A', i, e, e / 2, s, sat=i / 10) for i, (e, s) in enumerate(zip(a_err, a_settle))]
            + [_row('B', i, e, e / 2) for i, e in enumerate(b_err)]
            + [_row('C', i, e, e / 2) for i, e in enumerate(c_err)])
    s = summarize(rows, ['A', 'B', 'C'])
    # Best by max position error: draw 0 A=B tie (half each), 1 A, 2 B, 3 C, 4 A.
    assert s['A']['best_draws'] == pytest.approx(2.5) and s['A']['best_share'] == pytest.approx(0.5)
    assert s['B']['best_share'] == pytest.approx(0.3)
    assert s['C']['best_share'] == pytest.approx(0.2)
    assert sum(s[c]['best_share'] for c in 'ABC') == pytest.approx(1.0)
    m = s['A']['metrics']['max_position_error_m']
    assert m['p50'] == pytest.approx(0.30) and m['max'] == pytest.approx(0.50)
    assert m['p95'] == pytest.approx(0.48)          # 0.40 + 0.8 * (0.50 - 0.40)
    assert m['p95'] == pytest.approx(np.percentile(a_err, 95)) and m['n_inf'] == 0
    rms = s['B']['metrics']['rms_position_error_m']
    half = np.array(b_err) / 2
    assert (rms['p50'], rms['p95'], rms['max']) == pytest.approx(
        (np.percentile(half, 50), np.percentile(half, 95), half.max()))
    # Settling: [1, 2, 3, inf, inf]: p50 3, p95 between inf and inf, max inf; 2 never settled.
    st = s['A']['metrics']['settling_time_s']
    assert st['p50'] == 3.0 and math.isinf(st['p95']) and math.isinf(st['max'])
    assert st['n_inf'] == 2 and s['A']['never_settled'] == 2 and s['B']['never_settled'] == 0
    assert s['A']['saturated_fraction']['max'] == pytest.approx(0.4)
    assert 'sim_duration_s' not in s['A']['metrics'] and 'wall_time_s' not in s['A']['metrics']


def test_percentile_interpolates_towards_inf_as_inf():
    assert percentile([1.0, 2.0, math.inf], 50) == 2.0
    assert math.isinf(percentile([1.0, 2.0, math.inf], 51))
    assert percentile([1.0, 2.0, 3.0, 4.0], 95) == pytest.approx(np.percentile([1, 2, 3, 4], 95))
    assert percentile([5.0], 95) == 5.0


def test_the_command_writes_its_three_files(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'bench', 'control',
                          '--monte-carlo', '4', '--seed', '3', '--out', tmp_path],
                         capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr
    for name in ('monte_carlo.md', 'monte_carlo.json', 'monte_carlo.png'):
        assert (tmp_path / name).stat().st_size > 0, name
    result = json.loads((tmp_path / 'monte_carlo.json').read_text())
    assert result['n'] == 4 and result['seed'] == 3
    controllers = result['controllers']
    assert len(controllers) == 5 and len(result['rows']) == 4 * len(controllers)
    scenario_of = {d['draw']: d['scenario'] for d in result['draws']}
    assert all(r['scenario'] == scenario_of[r['draw']] for r in result['rows'])
    assert result['draws'] == json.loads(json.dumps(draw_cases(4, 3)))
    assert sum(result['summary'][c]['best_share'] for c in controllers) == pytest.approx(1.0)
    md = (tmp_path / 'monte_carlo.md').read_text()
    assert 'N = 4 draws' in md and 'seed 3' in md and 'monte_carlo.yaml' in md
    assert 'Wall time' in md and 'wall time:' in out.stdout
    for c in controllers:
        assert c in md


def test_the_command_refuses_a_bad_count(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'bench', 'control',
                          '--monte-carlo', '0', '--out', tmp_path],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 2 and '--monte-carlo' in out.stderr
    assert not (tmp_path / 'monte_carlo.md').exists()
