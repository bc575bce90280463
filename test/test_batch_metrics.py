"""tracking_metrics_batch against tracking_metrics lane by lane (1e-9, None
where None), and nearest_fast against SampledReference.nearest bit for bit:
closed-loop runs of several scenarios and presets, the same perturbed, paths
that cross themselves (circle, figure eight), points far from the path or not
finite, a straight reference with no turn, a reference that never moves.

`.venv/bin/python test/test_batch_metrics.py` prints the time of 10,000 lanes
x 1,601 samples of the S-curve (a benchmark, not a test)."""
import math
import time

import numpy as np
import pytest

from hfuzzy_nav.core.batch_metrics import nearest_fast, tracking_metrics_batch
from hfuzzy_nav.core.metrics import METRIC_KEYS, tracking_metrics
from hfuzzy_nav.core.reference import SampledReference
from hfuzzy_nav.sim.simulate import LOG_COLUMNS, load_run_inputs, simulate

COLUMNS = ('x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps')
RUNS = {}


def run(scenario, preset, *assignments):
    key = (scenario, preset, assignments)
    if key not in RUNS:
        RUNS[key] = simulate(load_run_inputs(scenario, preset, assignments))
    return RUNS[key]


def lanes_of(result, count, seed, spread=0.05):
    """(t, [x, y, theta, v, w] as (count, n) arrays): the run's trajectory, then
    copies perturbed by smooth offsets and by white noise of growing size."""
    log = result.log
    t = log[:, 0]
    base = np.array([log[:, LOG_COLUMNS.index(c)] for c in COLUMNS])
    rng = np.random.default_rng(seed)
    lanes = np.repeat(base[:, None, :], count, axis=1)
    for i in range(1, count):
        size = spread * i / count
        phase = rng.uniform(0, 2 * math.pi, 5)
        smooth = np.sin(0.4 * t[None, :] + phase[:, None]) * size
        lanes[:, i] += smooth + rng.normal(0.0, 0.3 * size, base.shape)
    return t, lanes


def assert_metrics_equal(got, want, what):
    assert set(got) == set(METRIC_KEYS) == set(want), what
    for key in METRIC_KEYS:
        if want[key] is None or got[key] is None:
            assert got[key] is None and want[key] is None, f'{what}: {key}'
        else:
            assert abs(got[key] - want[key]) <= 1e-9, f'{what}: {key} {got[key]} {want[key]}'


def check(t, lanes, reference, **kw):
    got = tracking_metrics_batch(t, *lanes, reference, **kw)
    assert len(got) == lanes.shape[1]
    for i, m in enumerate(got):
        want = tracking_metrics(t, *(a[i] for a in lanes), reference, **kw)
        assert_metrics_equal(m, want, f'lane {i}')
    return got


def check_nearest(reference, px, py):
    want = reference.nearest(px, py)
    got = nearest_fast(reference, px, py)
    for name, g, w in zip(('dist', 'lateral', 'tangent', 'turn'), got, want):
        assert g.shape == w.shape
        assert np.array_equal(g, w, equal_nan=True), name


@pytest.mark.parametrize('scenario, preset', [
    ('s_curve', 'paper'), ('s_curve', 'enhanced'), ('left_turn', 'kanayama'),
    ('square', 'pure_pursuit'), ('circle', 'paper_fitted'), ('figure_eight', 'enhanced'),
    ('velocity_profile', 'paper'),
])
def test_closed_loop_runs_and_their_perturbations(scenario, preset):
    result = run(scenario, preset)
    t, lanes = lanes_of(result, 12, seed=len(scenario))
    got = check(t, lanes, result.reference)
    assert_metrics_equal(got[0], dict(result.metrics, wall_time_s=None, real_time_factor=None),
                         'the run itself')


def test_settled_and_never_settled_lanes():
    result = run('s_curve', 'paper')
    t, lanes = lanes_of(result, 10, seed=3, spread=0.3)
    lanes[:2, 4, -50:] += 0.4              # one lane ends far off: never settled
    got = check(t, lanes, result.reference)
    kinds = {m['settling_time_s'] is None for m in got}
    assert kinds == {True, False}
    check(t, lanes, result.reference, settling_band_m=0.2)


def test_lanes_far_from_the_path():
    result = run('square', 'enhanced')
    t, lanes = lanes_of(result, 6, seed=4)
    lanes[0, 1] += 30.0                          # beyond the grid: per-point checks
    lanes[1, 2] -= 0.8                           # in the grid's margin, far from the path
    lanes[0, 3] = 5.0 * np.cos(0.2 * t)          # circling the whole square
    lanes[1, 3] = 5.0 * np.sin(0.2 * t)
    check(t, lanes, result.reference)


def test_a_payload_run_and_a_noisy_plant():
    result = run('figure_eight', 'paper', 'plant.payload_kg=50',
                 'plant.encoder_ticks_per_rev=512', 'plant.encoder_noise_std_rad=0.001')
    t, lanes = lanes_of(result, 8, seed=8, spread=0.2)
    check(t, lanes, result.reference)


def test_straight_reference_without_a_turn():
    t = np.linspace(0.0, 10.0, 501)
    reference = SampledReference(t, 0.3 * t, 0.1 * t, np.full(t.size, math.atan2(0.1, 0.3)))
    rng = np.random.default_rng(5)
    x = 0.3 * t + rng.normal(0, 0.05, (6, t.size))
    y = 0.1 * t + rng.normal(0, 0.05, (6, t.size))
    lanes = np.array([x, y, np.zeros_like(x), np.full_like(x, 0.3), np.zeros_like(x)])
    assert reference.first_turn_time_s() is None
    check(t, lanes, reference)


def test_a_reference_that_never_moves():
    t = np.linspace(0.0, 2.0, 101)
    reference = SampledReference(t, np.ones(t.size), np.full(t.size, 2.0), np.zeros(t.size))
    rng = np.random.default_rng(6)
    lanes = rng.normal(1.0, 0.3, (5, 3, t.size))
    check(t, lanes, reference)
    check_nearest(reference, lanes[0].ravel(), lanes[1].ravel())


@pytest.mark.parametrize('scenario', ['s_curve', 'circle', 'figure_eight', 'square'])
def test_nearest_fast_is_nearest_bit_for_bit(scenario):
    result = run(scenario, 'paper')
    reference = result.reference
    gx, gy, _, _ = reference.path_points(0.01)
    rng = np.random.default_rng(1)
    x, y = result.log[:, 1], result.log[:, 2]
    pts = [
        (x, y),                                               # the run itself
        (np.tile(x, 20) + rng.normal(0, 0.05, 20 * x.size),    # around it
         np.tile(y, 20) + rng.normal(0, 0.05, 20 * y.size)),
        (gx, gy),                                             # on the vertices: ties
        (0.5 * (gx[1:] + gx[:-1]), 0.5 * (gy[1:] + gy[:-1])),   # mid-segment
        (rng.uniform(gx.min() - 3, gx.max() + 3, 20000),      # anywhere near: centres
         rng.uniform(gy.min() - 3, gy.max() + 3, 20000)),     # of curvature, crossings
        (rng.uniform(-1e3, 1e3, 500), rng.uniform(-1e3, 1e3, 500)),   # far away
    ]
    for px, py in pts:
        check_nearest(reference, px, py)


def test_points_no_check_settles_go_to_the_scalar(monkeypatch):
    # A circle sampled so finely that its vertices all lie within 1e-8 m of radius 1:
    # from the centre no k nearest vertices prove a segment nearest.
    t = np.linspace(0.0, 10.0, 60001)
    phi = 2.0 * math.pi * t / 10.0
    reference = SampledReference(t, np.cos(phi), np.sin(phi), phi + 0.5 * math.pi)
    px, py = np.array([0.0, 1e-9, 0.5, 0.0]), np.array([0.0, 0.0, 0.1, -1e-9])
    asked = []
    scalar = SampledReference.nearest

    def spy(self, x, y, spacing_m=0.01):
        asked.append(np.size(x))
        return scalar(self, x, y, spacing_m)
    monkeypatch.setattr(SampledReference, 'nearest', spy)
    got = nearest_fast(reference, px, py)
    assert asked == [3]              # the centre and next to it; not (0.5, 0.1)
    for g, w in zip(got, scalar(reference, px, py)):
        assert np.array_equal(g, w)


def test_nearest_fast_with_points_that_are_not_finite():
    reference = run('circle', 'paper').reference
    px = np.array([0.0, np.nan, 1.0, np.inf, -np.inf, 0.3, 1e308])
    py = np.array([np.nan, 0.0, 1.0, 0.0, 2.0, -np.inf, 1e308])
    with np.errstate(invalid='ignore', over='ignore'):
        check_nearest(reference, px, py)


def test_metrics_need_samples_and_matching_shapes():
    reference = run('s_curve', 'paper').reference
    with pytest.raises(ValueError):
        tracking_metrics_batch([], *np.zeros((5, 2, 0)), reference)
    with pytest.raises(ValueError):
        tracking_metrics_batch([0.0, 1.0], *np.zeros((5, 2, 3)), reference)


def benchmark(lanes=10_000):
    """Print the time of tracking_metrics_batch on `lanes` perturbed S-curve runs."""
    result = simulate(load_run_inputs('s_curve', 'paper'))
    t, arrays = lanes_of(result, lanes, seed=0)
    t0 = time.perf_counter()
    nearest_fast(result.reference, arrays[0].ravel(), arrays[1].ravel())
    near = time.perf_counter() - t0
    t0 = time.perf_counter()
    tracking_metrics_batch(t, *arrays, result.reference)
    total = time.perf_counter() - t0
    one = time.perf_counter()
    tracking_metrics(t, *(a[1] for a in arrays), result.reference)
    one = time.perf_counter() - one
    print(f'{lanes} lanes x {t.size} samples: tracking_metrics_batch {total:.2f} s '
          f'(nearest_fast {near:.2f} s); scalar {one * 1e3:.0f} ms a lane, '
          f'{one * lanes:.0f} s for all')


if __name__ == '__main__':
    benchmark()
