"""The restructure (layers, one schema, one graph) changed no behaviour:
every scenario with every preset, and every case of the robustness matrix,
gives the metrics recorded before it (test/data/*_before_restructure.json,
written by the code at e7773f9) to 1e-9."""
import json
import math
from pathlib import Path

import pytest

from hfuzzy_nav.core.presets import BUILTIN_PRESETS
from hfuzzy_nav.core.scenarios import builtin_scenarios
from hfuzzy_nav.tools.bench import control_matrix
from hfuzzy_nav.tools.simulate import load_run_inputs, simulate

DATA = Path(__file__).parent / 'data'
TIMING = ('wall_time_s', 'real_time_factor')


def recorded(name):
    return json.loads((DATA / name).read_text())['runs']


def assert_same(got, want, what):
    got = {k: v for k, v in got.items() if k not in TIMING}
    assert set(got) == set(want), what
    for key, value in want.items():
        if value is None or got[key] is None:
            assert got[key] == value, f'{what}: {key}'
        else:
            assert math.isclose(got[key], value, rel_tol=0.0, abs_tol=1e-9), \
                f'{what}: {key} {got[key]!r} != {value!r}'


@pytest.mark.parametrize('scenario', builtin_scenarios())
@pytest.mark.parametrize('preset', BUILTIN_PRESETS)
def test_every_scenario_with_every_preset_keeps_its_metrics(scenario, preset):
    want = recorded('metrics_before_restructure.json')[f'{scenario}/{preset}']
    assert_same(simulate(load_run_inputs(scenario, preset)).metrics, want, f'{scenario}/{preset}')


def test_every_robustness_case_keeps_its_metrics():
    want = recorded('control_matrix_before_restructure.json')
    rows, _ = control_matrix(progress=False)
    assert len(rows) == len(want)
    for r in rows:
        key = f"{r['scenario']}/{r['case']}/{r['controller']}"
        assert_same(r['metrics'], want[key], key)
