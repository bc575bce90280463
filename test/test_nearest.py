"""The nearest-path search of the metrics (core/nearest.py) against a brute
force over every segment written with numpy here, bit for bit: closed-loop
trajectories perturbed, paths that cross themselves, points far from the path
or outside its grid, points that are not finite, a path of one point; and
the compiled twin equal to the plain formula."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.nearest import PathGrid, nearest_points
from hfuzzy_nav.core.reference import PathReference, SampledReference, SegmentPath, TrapezoidSpeed, line
from hfuzzy_nav.core.scenarios import load_scenario


def brute_force(gx, gy, gth, turn_sign, px, py):
    """Every segment for every point, the lowest index winning a tie (np.argmin)."""
    ax, ay, sx, sy = gx[:-1], gy[:-1], np.diff(gx), np.diff(gy)
    qx, qy = px[:, None], py[:, None]
    len2 = sx * sx + sy * sy
    inv_len2 = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0.0)
    u = np.clip(((qx - ax) * sx + (qy - ay) * sy) * inv_len2, 0.0, 1.0)
    dx, dy = qx - (ax + u * sx), qy - (ay + u * sy)
    d2 = dx * dx + dy * dy
    k = np.argmin(d2, axis=1)
    rows = np.arange(k.size)
    dist = np.sqrt(d2[rows, k])
    cross = sx[k] * (py - ay[k]) - sy[k] * (px - ax[k])
    return dist, np.sign(cross) * dist, gth[k] + u[rows, k] * (gth[k + 1] - gth[k]), turn_sign[k]


def sampled(name):
    sc = load_scenario(name)
    return SampledReference.from_reference(sc.reference, 0.01, max(sc.reference.end_time_s,
                                                                   sc.duration_s))


def points_near(reference, count, spread_m, seed):
    rng = np.random.default_rng(seed)
    gx, gy, _, _ = reference.path_points(0.01)
    i = rng.integers(0, gx.size, count)
    return gx[i] + rng.normal(0, spread_m, count), gy[i] + rng.normal(0, spread_m, count)


def check(reference, px, py):
    got = reference.nearest(px, py)
    want = brute_force(*reference.path_points(0.01), px, py)
    for name, g, w in zip(('distance', 'lateral', 'tangent', 'turn'), got, want):
        assert np.array_equal(g, w), (name, np.max(np.abs(g - w)))


@pytest.mark.parametrize('scenario', ['s_curve', 'figure_eight', 'square', 'slalom', 'circle'])
def test_nearest_equals_a_search_over_every_segment(scenario):
    reference = sampled(scenario)
    for spread, seed in ((0.003, 1), (0.05, 2), (0.4, 3), (3.0, 4)):
        check(reference, *points_near(reference, 3000, spread, seed))


def test_points_far_outside_the_grid_and_on_vertices():
    reference = sampled('figure_eight')
    gx, gy, _, _ = reference.path_points(0.01)
    px = np.concatenate([[40.0, -25.0, 1e6], gx[::37]])
    py = np.concatenate([[3.0, -9.0, -1e6], gy[::37]])
    check(reference, px, py)


def test_points_that_are_not_finite_give_nan():
    reference = sampled('s_curve')
    dist, lateral, tangent, _ = reference.nearest([np.nan, 0.5, np.inf], [0.0, 0.1, 0.0])
    assert math.isnan(dist[0]) and math.isnan(lateral[0]) and math.isnan(tangent[0])
    assert math.isnan(dist[2]) and math.isfinite(dist[1])


def test_a_path_of_one_point():
    grid = PathGrid([1.0], [2.0], [0.3], [0.0])
    dist, lateral, tangent, turn = grid.nearest([4.0, 1.0], [6.0, 2.0])
    assert dist.tolist() == [5.0, 0.0] and tangent.tolist() == [0.3, 0.3]
    assert lateral.tolist() == [0.0, 0.0] and turn.tolist() == [0.0, 0.0]


def test_a_straight_path_gives_the_signed_offset():
    ref = PathReference(SegmentPath([line(4.0)]), TrapezoidSpeed(4.0, 0.5, 0.5))
    reference = SampledReference.from_reference(ref, 0.01)
    dist, lateral, tangent, turn = reference.nearest([1.0, 2.0, -1.0], [0.3, -0.2, 0.0])
    assert dist == pytest.approx([0.3, 0.2, 1.0]) and lateral == pytest.approx([0.3, -0.2, 0.0])
    assert tangent == pytest.approx([0.0, 0.0, 0.0]) and turn.tolist() == [0.0, 0.0, 0.0]


def test_the_compiled_search_equals_the_plain_formula():
    from hfuzzy_nav.sim.compiled import compiled
    reference = sampled('slalom')
    g = PathGrid(*reference.path_points(0.01))
    px, py = points_near(reference, 500, 0.2, 7)
    outs = []
    for fn in (nearest_points, compiled(nearest_points)):
        out = tuple(np.empty(px.size) for _ in range(4))
        fn(px, py, px.size, g.ax, g.ay, g.sx, g.sy, g.inv_len2, g.gth, g.turn_sign, g.nseg, g.x0,
           g.y0, g.h, g.nx, g.ny, g.cell_start, g.cell_segments, *out)
        outs.append(out)
    for a, b in zip(*outs):
        assert np.array_equal(a, b)
