"""A regression against our own runs, not a comparison with the paper: every
scenario with every preset, and every case of the robustness matrix, gives
the metrics recorded in test/data/*_recorded.json. A change that moves any
figure must say so and re-record them:

    .venv/bin/python test/test_metrics_regression.py --write

Each figure must agree to 1e-9, or to SPREAD_FACTOR times its rounding
spread where that is larger: the largest change of that figure when the
start moves by +-1e-12 m in x or +-1e-12 rad in heading, recorded with it.
Two machines round differently (OpenBLAS picks its kernels by CPU, and
numpy's transcendental loops differ with and without AVX-512), and the
closed loop amplifies that as it amplifies a moved start. Measured on
2026-12-18: the earlier recording, made where CI passed, against this one on
an AVX2 machine (2133 figures differ; the largest, 2.4e-4 rad, is
circle/paper_fitted's max orientation error, whose spread is 2.5e-3): no
difference above 3.05 spreads. Runs through noisy 512-tick encoders are the
loosest: any moved start flips ticks (0.19 s of settling time), yet between
the two machines they agreed to 6e-15.

(first recorded before the restructure of issue 8, at e7773f9; re-recorded
when issue 10 replaced the presets' swept values by principled ones, and
with the spreads on 2026-12-18)."""
import dataclasses
import json
import math
from pathlib import Path

import pytest

from hfuzzy_nav.core.presets import BUILTIN_PRESETS
from hfuzzy_nav.core.scenarios import builtin_scenarios
from hfuzzy_nav.studies.bench import control_matrix
from hfuzzy_nav.sim.simulate import load_run_inputs, simulate

DATA = Path(__file__).parent / 'data'
TIMING = ('wall_time_s', 'real_time_factor')
ABS_TOL = 1e-9
SPREAD_FACTOR = 10.0
START_OFFSETS = ((1e-12, 0.0, 0.0), (-1e-12, 0.0, 0.0), (0.0, 0.0, 1e-12), (0.0, 0.0, -1e-12))


def recorded(name):
    data = json.loads((DATA / name).read_text())
    return data['runs'], data['rounding_spread']


def assert_same(got, want, spread, what):
    got = {k: v for k, v in got.items() if k not in TIMING}
    assert set(got) == set(want), what
    for key, value in want.items():
        if value is None or got[key] is None:
            assert got[key] == value, f'{what}: {key}'
        else:
            tol = max(ABS_TOL, SPREAD_FACTOR * spread[key])
            assert math.isclose(got[key], value, rel_tol=0.0, abs_tol=tol), \
                f'{what}: {key} {got[key]!r} != {value!r} (tolerance {tol:.3g})'


@pytest.mark.parametrize('scenario', builtin_scenarios())
@pytest.mark.parametrize('preset', BUILTIN_PRESETS)
def test_every_scenario_with_every_preset_keeps_its_metrics(scenario, preset):
    runs, spread = recorded('metrics_recorded.json')
    key = f'{scenario}/{preset}'
    assert_same(simulate(load_run_inputs(scenario, preset)).metrics, runs[key], spread[key], key)


def test_every_robustness_case_keeps_its_metrics():
    runs, spread = recorded('control_matrix_recorded.json')
    rows, _ = control_matrix(progress=False)
    assert len(rows) == len(runs)
    for r in rows:
        key = f"{r['scenario']}/{r['case']}/{r['controller']}"
        assert_same(r['metrics'], runs[key], spread[key], key)


def test_the_tolerance_is_loosened_only_where_rounding_moves_a_figure():
    """Not a blanket: the well-conditioned S-curve with enhanced keeps 1e-9 on every
    figure, a run that rounding moves gets a wide tolerance, and most figures keep 1e-9
    (in the recording of 2026-12-18: 16 of 350, and 392 of 2450 in the matrix,
    mostly its noisy-encoder rows, where a 1e-12 m start flips encoder ticks)."""
    for name, share in (('metrics_recorded.json', 0.1), ('control_matrix_recorded.json', 0.2)):
        _, spread = recorded(name)
        values = [v for m in spread.values() for v in m.values()]
        loose = sum(SPREAD_FACTOR * v > ABS_TOL for v in values)
        assert 0 < loose < share * len(values), (name, loose, len(values))
    _, spread = recorded('metrics_recorded.json')
    assert SPREAD_FACTOR * max(spread['s_curve/enhanced'].values()) < ABS_TOL
    assert spread['circle/paper_fitted']['max_orientation_error_rad'] > 1e-5


def scenario_runs(offset=None):
    from hfuzzy_nav.studies.bench import offset_start
    out = {}
    for sc in builtin_scenarios():
        for p in BUILTIN_PRESETS:
            inputs = load_run_inputs(sc, p)
            if offset:
                inputs = dataclasses.replace(inputs, scenario=offset_start(inputs.scenario, offset))
            out[f'{sc}/{p}'] = simulate(inputs).metrics
    return out


def matrix_runs(offset=None):
    rows, _ = control_matrix(progress=False, start_offset=offset)
    return {f"{r['scenario']}/{r['case']}/{r['controller']}": r['metrics'] for r in rows}


def recording(runs_of, note):
    """{'recorded', 'runs', 'rounding_spread'}: the metrics (timing keys left out) and
    each one's largest change over START_OFFSETS."""
    base = runs_of()
    moved = [runs_of(o) for o in START_OFFSETS]
    runs = {key: {k: v for k, v in m.items() if k not in TIMING} for key, m in base.items()}
    spread = {key: {k: max((abs(other[key][k] - v) for other in moved
                            if v is not None and other[key][k] is not None), default=0.0)
                    for k, v in m.items()} for key, m in runs.items()}
    return {'recorded': note, 'runs': runs, 'rounding_spread': spread}


def write_recordings(note):
    for name, runs_of in (('metrics_recorded.json', scenario_runs),
                          ('control_matrix_recorded.json', matrix_runs)):
        (DATA / name).write_text(json.dumps(recording(runs_of, note), indent=1, sort_keys=True)
                                 + '\n')


if __name__ == '__main__':
    import subprocess
    import sys
    if sys.argv[1:] != ['--write']:
        raise SystemExit('usage: test/test_metrics_regression.py --write')
    head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True,
                          cwd=DATA).stdout.strip()
    dirty = subprocess.run(['git', 'status', '--porcelain'], capture_output=True, text=True,
                           cwd=DATA).stdout.strip()
    import platform
    import numpy
    import scipy
    flags = Path('/proc/cpuinfo').read_text() if Path('/proc/cpuinfo').exists() else ''
    simd = 'AVX-512' if 'avx512f' in flags else 'AVX2' if 'avx2' in flags else platform.machine()
    write_recordings(f"{head}{' with uncommitted changes' if dirty else ''} on {simd}, "
                     f'numpy {numpy.__version__}, scipy {scipy.__version__}')
