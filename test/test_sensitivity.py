"""bench sensitivity: each choice moves by exactly -20 % / +20 % and alone, a
figure follows its choice, and the outputs hold every choice and figure."""
import json

import pytest

from hfuzzy_nav.core.metrics import SETTLING_BAND_M
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.studies import sensitivity as sens
from hfuzzy_nav.sim.simulate import load_run_inputs
from hfuzzy_nav.core.robot import load_robot_dict

BASE = load_preset('paper').values
ROBOT, _ = load_robot_dict()
BY_ID = {c.id: c for c in sens.CHOICES}
SCALARS = {'v_d_range': 'steering.outputs.v_d.range', 'w_d_range': 'steering.outputs.w_d.range',
           'E_v': 'velocity_loops.linear.error_scale_mps',
           'D_v': 'velocity_loops.linear.error_change_scale_mps',
           'E_w': 'velocity_loops.angular.error_scale_radps',
           'D_w': 'velocity_loops.angular.error_change_scale_radps',
           'K_v': 'velocity_loops.linear.feedforward_gain_V_per_mps',
           'C_v': 'velocity_loops.linear.output_scale_V',
           'K_w': 'velocity_loops.angular.feedforward_gain_V_per_radps',
           'C_w': 'velocity_loops.angular.output_scale_V'}


def inputs(choice_id, factor):
    changes = BY_ID[choice_id].changes(BASE, ROBOT, factor)
    return load_run_inputs('s_curve', 'paper', sens.assignments(changes))


def times(value, factor):
    return pytest.approx([v * factor for v in value] if isinstance(value, list) else value * factor,
                         rel=1e-9, abs=1e-12)


def changed_preset_keys(preset):
    return {k for k, v in preset.values.items() if v != BASE[k]}


@pytest.mark.parametrize('factor', sens.FACTORS.values())
def test_each_choice_moves_by_exactly_20_percent_and_alone(factor):
    assert set(sens.FACTORS.values()) == {0.8, 1.2}
    for cid, key in SCALARS.items():
        preset = inputs(cid, factor).preset
        assert preset.values[key] == times(BASE[key], factor)
        assert changed_preset_keys(preset) == {key}
    de = inputs('d_e_terms', factor).preset.values
    terms = [k for k in BASE if k.startswith('steering.inputs.d_e.terms.')]
    assert len(terms) >= 2
    for k in terms:
        assert de[k] == times(BASE[k], factor)
    assert de['steering.inputs.d_e.universe'][1] >= max(max(de[k]) for k in terms)
    assert de['steering.inputs.d_e.universe'][0] == BASE['steering.inputs.d_e.universe'][0]
    phi = inputs('phi_terms', factor).preset.values
    lo, hi = BASE['steering.inputs.phi.universe']
    for k in (k for k in BASE if k.startswith('steering.inputs.phi.terms.')):
        for new, old in zip(phi[k], BASE[k]):
            expected = old if old in (lo, hi) else min(max(old * factor, lo), hi)
            assert new == pytest.approx(expected, rel=1e-9)
    assert phi['steering.inputs.phi.universe'] == [lo, hi]
    run = inputs('friction', factor)
    for key in ('viscous_friction_Nms_per_rad', 'coulomb_friction_Nm'):
        assert getattr(run.plant, key) == times(ROBOT[key], factor)
        assert getattr(run.robot, key) == ROBOT[key]          # the plant alone
    assert not changed_preset_keys(run.preset)
    run = inputs('supply', factor)
    assert run.plant.supply_voltage_V == run.robot.supply_voltage_V == \
        times(ROBOT['supply_voltage_V'], factor)
    band = BY_ID['settling_band'].changes(BASE, ROBOT, factor)
    assert band == {sens.BAND_KEY: times(SETTLING_BAND_M, factor)}
    assert sens.assignments(band) == []


def test_a_figure_moves_with_its_choice_and_outputs_are_written(tmp_path):
    figures = [f for f in sens.FIGURES if f[0] == 's_curve'][:1]
    choices = [BY_ID['v_d_range'], BY_ID['settling_band']]
    result = sens.sensitivity('paper', choices=choices, figures=figures, progress=False)
    assert result['runs'] == 3 and len(result['choices']) == 2
    fid = sens.figure_id(figures[0])
    vd, band = result['choices']
    for run in vd['runs'].values():
        assert run['figures'][fid]['change'] != 0.0      # the v_d range moves the S-curve error
    for run in band['runs'].values():
        assert run['figures'][fid]['change'] == 0.0      # a metric parameter does not
    md = sens.sensitivity_markdown(result)
    assert 'FS v_d output range' in md and figures[0][2] in md
    sens.publish('sensitivity', result, md, sens.tornado_plot, tmp_path / 'out',
                 tmp_path / 's.json')
    assert (tmp_path / 'out' / 'sensitivity.md').read_text().startswith('# hfuzzy-nav bench')
    assert (tmp_path / 'out' / 'sensitivity.png').stat().st_size > 1000
    assert json.loads((tmp_path / 's.json').read_text())['figures'][0]['id'] == fid


def test_the_settling_band_is_applied_by_rescoring():
    result = sens.simulate(load_run_inputs('left_turn', 'paper'))
    same = sens.rescore(result, SETTLING_BAND_M)
    assert same['settling_time_s'] == result.metrics['settling_time_s']
    assert sens.rescore(result, 100.0)['settling_time_s'] == 0.0
    assert sens.rescore(result, 1e-6)['settling_time_s'] is None


class FakeRun:
    def __init__(self, inputs):
        v = inputs.preset.values
        self.metrics = {f[1]: v['steering.outputs.v_d.range'][1] + inputs.plant.supply_voltage_V
                        for f in sens.FIGURES}


def test_the_json_has_every_choice_and_figure(tmp_path, monkeypatch):
    """Every choice's changes pass the loaders; the simulator is replaced by a stand-in."""
    monkeypatch.setattr(sens, 'simulate', FakeRun)
    monkeypatch.setattr(sens, 'rescore', lambda result, band: result.metrics)
    result = sens.sensitivity('paper', progress=False)
    sens.publish('sensitivity', result, sens.sensitivity_markdown(result),
                 lambda result, path: path.write_bytes(b'') or path, tmp_path)
    data = json.loads((tmp_path / 'sensitivity.json').read_text())
    assert [c['id'] for c in data['choices']] == [c.id for c in sens.CHOICES]
    assert not data['skipped']
    ids = [sens.figure_id(f) for f in sens.FIGURES]
    assert [f['id'] for f in data['figures']] == ids
    for c in data['choices']:
        assert set(c['runs']) == set(sens.FACTORS)
        for run in c['runs'].values():
            assert set(run['figures']) == set(ids)
    vd = next(c for c in data['choices'] if c['id'] == 'v_d_range')['runs']['+20 %']
    top = BASE['steering.outputs.v_d.range'][1]
    assert vd['figures'][ids[0]]['change'] == pytest.approx(0.2 * top)
    assert (tmp_path / 'sensitivity.md').is_file()


def test_the_cli_has_the_command():
    from hfuzzy_nav.cli import build_parser
    args = build_parser().parse_args(['bench', 'sensitivity', '--controller', 'enhanced',
                                      '--out', 'x', '--json', 'y.json'])
    assert (args.bench_command, args.controller, args.out, args.json) == \
        ('sensitivity', 'enhanced', 'x', 'y.json')
