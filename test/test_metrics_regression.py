"""A regression against our own runs, not a comparison with the paper: every
scenario with every preset, and every case of the robustness matrix, gives
the metrics recorded in test/data/*_recorded.json to 1e-9. A change that
moves any figure must say so and re-record them:

    .venv/bin/python test/test_metrics_regression.py --write

(first recorded before the restructure of issue 8, at e7773f9; re-recorded
when issue 10 replaced the presets' swept values by principled ones)."""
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
    want = recorded('metrics_recorded.json')[f'{scenario}/{preset}']
    assert_same(simulate(load_run_inputs(scenario, preset)).metrics, want, f'{scenario}/{preset}')


def test_every_robustness_case_keeps_its_metrics():
    want = recorded('control_matrix_recorded.json')
    rows, _ = control_matrix(progress=False)
    assert len(rows) == len(want)
    for r in rows:
        key = f"{r['scenario']}/{r['case']}/{r['controller']}"
        assert_same(r['metrics'], want[key], key)


def write_recordings(note):
    """Record every run's metrics (timing keys left out) into test/data."""
    def clean(m):
        return {k: v for k, v in m.items() if k not in TIMING}
    runs = {f'{sc}/{p}': clean(simulate(load_run_inputs(sc, p)).metrics)
            for sc in builtin_scenarios() for p in BUILTIN_PRESETS}
    (DATA / 'metrics_recorded.json').write_text(json.dumps({'recorded': note, 'runs': runs},
                                                           indent=1, sort_keys=True) + '\n')
    rows, _ = control_matrix(progress=False)
    matrix = {f"{r['scenario']}/{r['case']}/{r['controller']}": clean(r['metrics']) for r in rows}
    (DATA / 'control_matrix_recorded.json').write_text(json.dumps({'recorded': note, 'runs': matrix},
                                                                  indent=1, sort_keys=True) + '\n')


if __name__ == '__main__':
    import subprocess
    import sys
    if sys.argv[1:] != ['--write']:
        raise SystemExit('usage: test/test_metrics_regression.py --write')
    head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True,
                          cwd=DATA).stdout.strip()
    dirty = subprocess.run(['git', 'status', '--porcelain'], capture_output=True, text=True,
                           cwd=DATA).stdout.strip()
    write_recordings(f"{head}{' with uncommitted changes' if dirty else ''}")
