"""The compiled loops of core/batch_kernels.py against the numpy paths they
stand in for: the fuzzy systems bit for bit (shared and per-lane values, min
and product, inputs on the vertices, beyond the universe, NaN), the grid's
binning and the nearest-segment search bit for bit, the lane metrics to
1e-12, dead reckoning to 1e-12 over a long run. The whole closed loop is
compared with scalar runs in test_batch_sim, on both paths."""
import copy
import os
import subprocess
import sys

import numpy as np
import pytest

from hfuzzy_nav.core import batch_kernels
from hfuzzy_nav.core.batch_control import BatchDeadReckoning, BatchFuzzySystem
from hfuzzy_nav.core.batch_metrics import _Grid, _path, nearest_fast, tracking_metrics_batch
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.core.reference import SampledReference

pytestmark = pytest.mark.skipif(not batch_kernels.AVAILABLE, reason='numba is not installed')


def numpy_path(monkeypatch, build):
    """build() with the kernels switched off: the numpy path's object or result."""
    with monkeypatch.context() as m:
        m.setattr(batch_kernels, 'AVAILABLE', False)
        return build()


def system_variants():
    """Lists of per-lane systems: one shared, per-lane values (scaled inputs and
    outputs), and the same under product inference."""
    presets = [load_preset('enhanced', [(('steering', 'inputs', 'phi', 'scale'), 0.7 + 0.2 * k),
                                        (('steering', 'inputs', 'd_e', 'scale'), 1.5 - 0.3 * k),
                                        (('steering', 'outputs', 'w_d', 'scale'), 0.8 + 0.1 * k)])
               for k in range(3)]
    paper = load_preset('paper')
    out = {}
    for name, attr in (('steering', 'steering_system'), ('loop', 'loop_system')):
        shared = [getattr(paper, attr)] * 7
        mixed = [getattr(presets[k % 3], attr) for k in range(7)]
        product = []
        for s in mixed:
            s = copy.copy(s)
            s.inference, s._product = 'product', True
            product.append(s)
        out[f'{name} shared'] = shared
        out[f'{name} per lane'] = mixed
        out[f'{name} product'] = product
    return out


def inputs_for(system, n_lanes, rng):
    """Row and column inputs for n_lanes lanes x many samples: uniform over and past
    the universe, on every vertex, and NaN."""
    rows, cols = system.rows, system.columns
    r = [rng.uniform(rows.lo - 0.5, rows.hi + 0.5, 400), np.ravel(rows.abc), [np.nan, rows.lo, rows.hi]]
    c = [rng.uniform(cols.lo - 0.5, cols.hi + 0.5, 400), np.ravel(cols.abc), [cols.lo, np.nan, cols.hi]]
    r, c = np.concatenate(r), np.concatenate(c)
    k = min(r.size, c.size)
    r, c = rng.permutation(r)[:k], rng.permutation(c)[:k]
    return np.resize(r, (k, n_lanes)), np.resize(c, (k, n_lanes))


@pytest.mark.parametrize('variant', sorted(system_variants()))
def test_fuzzy_partitions_equal_the_numpy_path_bit_for_bit(monkeypatch, variant):
    systems = system_variants()[variant]
    compiled = BatchFuzzySystem(systems)
    plain = numpy_path(monkeypatch, lambda: BatchFuzzySystem(systems))
    assert compiled._compiled is not None and plain._compiled is None
    rows, cols = inputs_for(systems[0], len(systems), np.random.default_rng(3))
    for r, c in zip(rows, cols):
        got = compiled.evaluate(r, c)
        want = plain.evaluate(r.copy(), c.copy())
        for g, w in zip(got, want):
            assert np.array_equal(g, w, equal_nan=True), (r, c, g, w)


def test_a_nan_input_gives_nan_outputs():
    system = BatchFuzzySystem([load_preset('paper').loop_system] * 3)
    out = system.evaluate(np.array([np.nan, 0.1, 0.2]), np.array([0.5, np.nan, 0.5]))[0]
    assert np.isnan(out[0]) and np.isnan(out[1]) and np.isfinite(out[2])


def scattered_points(reference, n, rng):
    gx, gy, _, _ = reference.path_points(0.01)
    k = rng.integers(0, gx.size, n)
    px = gx[k] + rng.normal(0.0, 0.05, n) * rng.choice([0.01, 1.0, 20.0], n)
    py = gy[k] + rng.normal(0.0, 0.05, n) * rng.choice([0.01, 1.0, 20.0], n)
    px[:3], py[:3] = (np.nan, np.inf, 1e150), (0.0, 0.0, 0.0)
    return px, py


@pytest.mark.parametrize('scenario', ['s_curve', 'figure_eight', 'square', 'slalom'])
def test_grid_and_nearest_equal_the_numpy_path_bit_for_bit(monkeypatch, scenario):
    ref = SampledReference.from_reference(load_scenario(scenario).reference, step_s=0.01)
    px, py = scattered_points(ref, 20_000, np.random.default_rng(len(scenario)))
    path = _path(ref, 0.01)
    got = _Grid(path, px, py, 0.01)
    want = numpy_path(monkeypatch, lambda: _Grid(path, px, py, 0.01))
    assert np.array_equal(got.point_slot, want.point_slot)
    assert np.array_equal(got.code, want.code) and np.array_equal(got.pos, want.pos)
    fast = nearest_fast(ref, px, py)
    plain = numpy_path(monkeypatch, lambda: nearest_fast(ref, px, py))
    for g, w in zip(fast, plain):
        assert np.array_equal(g, w, equal_nan=True)


def test_lane_metrics_equal_the_numpy_path(monkeypatch):
    ref = SampledReference.from_reference(load_scenario('s_curve').reference, step_s=0.01)
    t = np.arange(0.0, 16.0, 0.01)
    rx, ry, rth, rv, rw = ref.at_times(t)
    rng = np.random.default_rng(5)
    lanes = 9
    drift = np.linspace(0.0, 1.0, t.size)[None, :] * rng.uniform(-0.3, 0.3, (lanes, 1))
    x = rx + drift + rng.normal(0.0, 0.01, (lanes, t.size))
    y = ry - drift + rng.normal(0.0, 0.01, (lanes, t.size))
    th = rth + rng.normal(0.0, 0.05, (lanes, t.size)) + 6.0 * (np.arange(lanes)[:, None] % 3 == 1)
    v, w = rv + rng.normal(0.0, 0.02, (lanes, t.size)), rw + rng.normal(0.0, 0.05, (lanes, t.size))
    x[0], y[0] = rx, ry                         # on the path: settles at once
    x[1, -300:] += 1.0                          # leaves the band at the end: never settles
    x[2, 700] = np.nan                          # a NaN sample
    got = tracking_metrics_batch(t, x, y, th, v, w, ref)
    want = numpy_path(monkeypatch, lambda: tracking_metrics_batch(t, x, y, th, v, w, ref))
    assert got[1]['settling_time_s'] is None and got[0]['settling_time_s'] == 0.0
    assert np.isnan(got[2]['max_position_error_m'])
    for g, w_ in zip(got, want):
        assert g.keys() == w_.keys()
        for key, value in w_.items():
            if value is None or g[key] is None:
                assert value is None and g[key] is None, key
            elif np.isnan(value):
                assert np.isnan(g[key]), key
            else:
                assert g[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key


@pytest.mark.parametrize('integration', ['exact_arc', 'euler'])
def test_dead_reckoning_equals_the_numpy_path(monkeypatch, integration):
    n = 6
    rng = np.random.default_rng(7)
    r, b = rng.uniform(0.04, 0.12, n), rng.uniform(0.1, 0.3, n)
    pose = rng.uniform(-3.0, 3.0, (3, n))
    fast = BatchDeadReckoning(r, b, integration, *pose)
    plain = BatchDeadReckoning(r, b, integration, *pose)
    left, right = np.zeros(n), np.zeros(n)
    for k in range(3000):
        # Slow and fast turns: some steps past the series' reach (|half| >= 0.05 rad).
        left = left + rng.uniform(0.0, 0.5, n) * (1 + 40 * (k % 500 == 3))
        right = right + rng.uniform(-0.2, 0.6, n)
        heading = fast.theta_rad
        got = fast.update(left, right, 0.01)
        want = numpy_path(monkeypatch, lambda: plain.update(left, right, 0.01))
        for g, w in zip(got, want):
            assert np.max(np.abs(g - w)) <= 1e-12
        for name in ('x_m', 'y_m', 'theta_rad', 'cos_th', 'sin_th'):
            assert np.max(np.abs(getattr(fast, name) - getattr(plain, name))) <= 1e-12, (k, name)
        # As on the numpy path, the heading is a new array: one kept from before stays
        # (the first reading only sets the reference angles).
        assert (heading is not fast.theta_rad) == (k > 0)


def test_wrong_lane_counts_are_refused_not_read_past():
    system = BatchFuzzySystem([load_preset('paper').loop_system] * 4)
    for bad in (np.zeros(2), np.zeros(6)):
        with pytest.raises(ValueError, match='expected 4 values'):
            system.evaluate(bad, np.zeros(4))
    assert np.all(np.isfinite(system.evaluate(0.1, np.full(4, 0.5))[0]))   # a scalar broadcasts
    odom = BatchDeadReckoning([0.05] * 3, [0.2] * 3, 'exact_arc', [0.0] * 3, [0.0] * 3, [0.0] * 3)
    odom.update(np.zeros(3), np.zeros(3), 0.01)
    with pytest.raises(ValueError, match='expected 3 values'):
        odom.update(np.zeros(5), np.zeros(5), 0.01)
    ref = SampledReference.from_reference(load_scenario('s_curve').reference, step_s=0.01)
    with pytest.raises(ValueError, match='3 x values for 2 y values'):
        nearest_fast(ref, np.zeros(3), np.zeros(2))


def test_without_a_writable_cache_the_kernels_compile_in_each_process(monkeypatch):
    real = batch_kernels.numba.njit

    def njit(*args, **options):
        if options.get('cache'):
            raise RuntimeError('cannot cache function: no locator available')
        return real(*args, **options)
    monkeypatch.setattr(batch_kernels.numba, 'njit', njit)
    assert batch_kernels.jit(lambda x: 2.0 * x)(1.5) == 3.0
    assert batch_kernels.jit(lambda x: 1.0 / x)(0.0) == np.inf     # error_model numpy


def test_the_environment_switches_the_kernels_off():
    code = ('from hfuzzy_nav.core import batch_kernels as a; from sim_plant import batch_dynamics_kernel as b; '
            'print(a.AVAILABLE, b.AVAILABLE)')
    for value, want in (('0', 'False False'), ('1', 'True True')):
        env = dict(os.environ, HFUZZY_NAV_COMPILED=value)
        out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                             text=True, check=True).stdout
        assert out.strip() == want
