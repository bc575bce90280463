"""Compiled loops over lanes for the batch simulator's hottest numpy paths.

Each stands in for a numpy path over all the lanes that makes a pass per
operation; a compiled loop does a lane's few operations at once. They are
checked against those paths in test_batch_kernels.

`fuzzy_partitions` is BatchFuzzySystem.evaluate for partition term sets:
FuzzySystem._evaluate_partitions' formulas (TermSet.adjacent_memberships,
the four adjacent rules summed rows then columns ascending), the numpy
path's operations in its order: bit for bit.

`grid_slots` and `nearest_candidates` are the binning and the evaluation
step of batch_metrics.nearest_fast: each point against its grid cell's
candidate segments, with SampledReference.nearest's formulas, the lowest
index winning a tie: bit for bit.

`lane_metrics` is the per-lane reduction of batch_metrics.
tracking_metrics_batch (maxima, root mean squares, overshoot, settling)
in one pass over each lane's samples instead of a dozen (L, n) temporaries;
a NaN propagates through the maxima as through numpy's; the means are sums
in order, not pairwise (within 1e-12).

`dead_reckoning` is BatchDeadReckoning.update's arithmetic per lane (the
same series for small angles, decided per lane rather than per batch:
within 1e-12).

numba is optional: without it `AVAILABLE` is False and the numpy paths run.
"""
import math
import os

import numpy as np

try:
    import numba
except ImportError:
    numba = None

# HFUZZY_NAV_COMPILED=0 runs the numpy paths even where numba is installed.
AVAILABLE = numba is not None and os.environ.get('HFUZZY_NAV_COMPILED', '1') != '0'


def _adjacent(x, lo, hi, a, b, c, col):
    """(i, mu_i, mu_i+1) of term set column `col` of a, b, c (terms, sets) at x. Every
    side has nonzero width (BatchFuzzySystem checks), so the where()s of the formulas
    are clamps of the ratios to [0, 1]: the same numbers, without a branch."""
    x = lo if x < lo else hi if x > hi else x
    count = b.shape[0]
    i = -1
    for t in range(count):        # searchsorted(b, x, 'right') - 1
        i += b[t, col] <= x
    i = 0 if i < 0 else count - 2 if i > count - 2 else i
    b_lo, c_lo = b[i, col], c[i, col]
    a_hi, b_hi = a[i + 1, col], b[i + 1, col]
    mu_lo = min(max((c_lo - x) / (c_lo - b_lo), 0.0), 1.0)
    mu_hi = min(max((x - a_hi) / (b_hi - a_hi), 0.0), 1.0)
    return i, mu_lo, mu_hi


def _fuzzy_partitions(rows, cols, r_lo, r_hi, ra, rb, rc, c_lo, c_hi, ca, cb, cc, grids,
                      product, out):
    """out[o, k]: output o of lane k's system at (rows[k], cols[k]). Term-set and
    grid arrays have one column per lane, or one column that every lane shares.
    A NaN input gives NaN outputs, as 0 / 0 does on the numpy path."""
    n = rows.shape[0]
    rs, cs, gs = ra.shape[1] > 1, ca.shape[1] > 1, grids.shape[1] > 1
    ncols = ca.shape[0]
    n_out = grids.shape[0]
    for k in range(n):
        kr = k if rs else 0
        kc = k if cs else 0
        kg = k if gs else 0
        x, y = rows[k], cols[k]
        if x != x or y != y:
            for o in range(n_out):
                out[o, k] = np.nan
            continue
        ir, r0, r1 = _adjacent(x, r_lo[kr], r_hi[kr], ra, rb, rc, kr)
        ic, c0, c1 = _adjacent(y, c_lo[kc], c_hi[kc], ca, cb, cc, kc)
        flat = ir * ncols + ic
        if product:
            w00, w01, w10, w11 = r0 * c0, r0 * c1, r1 * c0, r1 * c1
        else:
            w00 = r0 if r0 < c0 else c0
            w01 = r0 if r0 < c1 else c1
            w10 = r1 if r1 < c0 else c0
            w11 = r1 if r1 < c1 else c1
        den = 0.0 + w00
        den += w01
        den += w10
        den += w11
        for o in range(n_out):
            num = 0.0 + w00 * grids[o, kg, flat]
            num += w01 * grids[o, kg, flat + 1]
            num += w10 * grids[o, kg, flat + ncols]
            num += w11 * grids[o, kg, flat + ncols + 1]
            out[o, k] = num / den


def _nearest_candidates(px, py, slot, start, count, cand, ax, ay, sx, sy, seg_len2, gth,
                        turn_sign, dist, lateral, tangent, turn, settled):
    """For each point i with slot[i] >= 0 and count[slot[i]] > 0: SampledReference.nearest
    over the segments cand[start[slot]:start[slot] + count[slot]] (ascending) into dist,
    lateral, tangent and turn, settled[i] True; other points are left to the caller."""
    for i in range(px.shape[0]):
        c = slot[i]
        if c < 0 or count[c] == 0:
            settled[i] = False
            continue
        qx, qy = px[i], py[i]
        best = np.inf
        kb = -1
        ub = 0.0
        for j in range(start[c], start[c] + count[c]):
            k = cand[j]
            u = ((qx - ax[k]) * sx[k] + (qy - ay[k]) * sy[k]) / seg_len2[k]
            u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
            dx = qx - (ax[k] + u * sx[k])
            dy = qy - (ay[k] + u * sy[k])
            d2 = dx * dx + dy * dy
            if d2 < best or kb < 0:    # strictly: a tie keeps the lower index
                best, kb, ub = d2, k, u
        d = np.sqrt(best)
        dist[i] = d
        cross = sx[kb] * (qy - ay[kb]) - sy[kb] * (qx - ax[kb])
        lateral[i] = (1.0 if cross > 0.0 else -1.0 if cross < 0.0 else 0.0) * d
        tangent[i] = gth[kb] + ub * (gth[kb + 1] - gth[kb])
        turn[i] = turn_sign[kb]
        settled[i] = True


def _max(m, x):
    """np.maximum's rule: NaN wins."""
    if m != m:
        return m
    return x if (x != x or x > m) else m


def _lane_metrics(t, x, y, theta, v, w, rx, ry, rv, rw, dist, lateral, tangent, turn,
                  t0, band, out):
    """out[:, i] for lane i of the (L, n) samples: max, rms and final position error,
    max cross-track and orientation error, overshoot, settling time (-1: never
    settled), v and w rms errors; formulas of tracking_metrics_batch."""
    lanes, n = x.shape
    two_pi = 2.0 * math.pi
    for i in range(lanes):
        pos_max = cross_max = orient_max = -np.inf
        worst_out = -np.inf
        has_turn = False
        pos2 = v2 = w2 = 0.0
        last = -1
        pe = 0.0
        for j in range(n):
            pe = math.hypot(rx[j] - x[i, j], ry[j] - y[i, j])
            pos_max = _max(pos_max, pe)
            pos2 += pe * pe
            d = dist[i, j]
            cross_max = _max(cross_max, d)
            o = abs((theta[i, j] - tangent[i, j] + math.pi) % two_pi - math.pi)
            orient_max = _max(orient_max, o)
            if turn[i, j] != 0.0:
                has_turn = True
                worst_out = _max(worst_out, -turn[i, j] * lateral[i, j])
            if t[j] >= t0 and d > band:
                last = j
            e = rv[j] - v[i, j]
            v2 += e * e
            e = rw[j] - w[i, j]
            w2 += e * e
        out[0, i] = pos_max
        out[1, i] = math.sqrt(pos2 / n)
        out[2, i] = cross_max
        out[3, i] = orient_max
        out[4, i] = pe
        out[5, i] = (worst_out if worst_out > 0.0 else 0.0) if has_turn else cross_max
        if last < 0:
            out[6, i] = 0.0
        elif last == n - 1:
            out[6, i] = -1.0
        else:
            out[6, i] = t[last + 1] - t0
        out[7, i] = math.sqrt(v2 / n)
        out[8, i] = math.sqrt(w2 / n)


def _grid_cells(px, py, x0, y0, h, nx, ny, cell, occupied):
    """cell[i]: the grid cell of point i (-1 outside, or not finite), marked occupied:
    floor((p - origin) / h) as batch_metrics._Grid._slots bins them."""
    for i in range(px.shape[0]):
        fx = (px[i] - x0) / h
        fy = (py[i] - y0) / h
        if 0.0 <= fx < nx and 0.0 <= fy < ny:
            c = int(math.floor(fx)) * ny + int(math.floor(fy))
            cell[i] = c
            occupied[c] = True
        else:
            cell[i] = -1


def _cell_slots(cell, slot, out):
    for i in range(cell.shape[0]):
        c = cell[i]
        out[i] = slot[c] if c >= 0 else -1


SMALL_ANGLE_RAD = 0.05     # batch_control's: below it the series are exact to rounding


def _cos_sin(u):
    if abs(u) >= SMALL_ANGLE_RAD:
        return math.cos(u), math.sin(u)
    q = u * u
    c = 1.0 - q * (0.5 - q * (1.0 / 24.0 - q * (1.0 / 720.0 - q * (1.0 / 40320.0))))
    s = u * (1.0 - q * (1.0 / 6.0 - q * (1.0 / 120.0 - q * (1.0 / 5040.0))))
    return c, s


def _dead_reckoning(left, right, last_l, last_r, dt, r, two_b, exact, resync, x, y, th, c, s,
                    v_out, w_out):
    """One DeadReckoning.update per lane, in place: pose x, y, th, the heading's cos
    and sin c, s (rotated by the step's turn; recomputed when resync), v and w out."""
    two_pi = 2.0 * math.pi
    for k in range(left.shape[0]):
        lr = (left[k] - last_l[k]) / dt
        rr = (right[k] - last_r[k]) / dt
        v = r[k] * (lr + rr) * 0.5
        w = r[k] * (rr - lr) / two_b[k]
        dth = w * dt
        ck, sk = c[k], s[k]
        if exact:
            half = 0.5 * dth
            if abs(half) >= SMALL_ANGLE_RAD:
                chord = math.sin(half) / half if abs(half) > 1e-9 else 1.0
            else:
                q = half * half
                chord = 1.0 - q * (1.0 / 6.0 - q * (1.0 / 120.0 - q * (1.0 / 5040.0)))
            ds = v * dt * chord
            ch, sh = _cos_sin(half)
            cm, sm = ck * ch - sk * sh, sk * ch + ck * sh
            x[k] += ds * cm
            y[k] += ds * sm
            c1, s1 = cm * ch - sm * sh, sm * ch + cm * sh
        else:
            step = dt * v
            x[k] += step * ck
            y[k] += step * sk
            cd, sd = _cos_sin(dth)
            c1, s1 = ck * cd - sk * sd, sk * cd + ck * sd
        # wrap_angles: fmod(a + pi, 2 pi), + 2 pi if <= 0, - pi. fmod is the identity
        # (exactly) inside (-2 pi, 2 pi), where a small turn leaves the sum.
        a = th[k] + dth + math.pi
        if not -two_pi < a < two_pi:
            a = np.fmod(a, two_pi)
        if a <= 0.0:
            a += two_pi
        th[k] = a - math.pi
        if resync:
            c1, s1 = math.cos(th[k]), math.sin(th[k])
        c[k], s[k] = c1, s1
        v_out[k], w_out[k] = v, w


def jit(fn, **options):
    """numba.njit(fn) with the machine code cached beside the source (compiled once
    per machine, not per process: forkserver workers, test runs), error_model numpy
    (a division by zero gives inf or NaN, as numpy's does, not an exception). Where
    no cache directory is writable (a read-only install without a writable home),
    compiled in each process instead."""
    try:
        return numba.njit(cache=True, error_model='numpy', **options)(fn)
    except RuntimeError:     # numba: "cannot cache function ...: no locator available"
        return numba.njit(error_model='numpy', **options)(fn)


if AVAILABLE:
    _cos_sin = jit(_cos_sin, inline='always')
    _dead_reckoning = jit(_dead_reckoning, nogil=True)
    _grid_cells = jit(_grid_cells, nogil=True)
    _cell_slots = jit(_cell_slots, nogil=True)
    _max = jit(_max, inline='always')
    _lane_metrics = jit(_lane_metrics, nogil=True)
    _nearest_candidates = jit(_nearest_candidates, nogil=True)
    # No fastmath: the numpy path's IEEE operations, one for one.
    _adjacent = jit(_adjacent, inline='always')
    _fuzzy_partitions = jit(_fuzzy_partitions, nogil=True)


def _lanes(values, n, what):
    """values as a contiguous float (n,) array (a scalar broadcast), or a ValueError:
    the kernels index by lane and check no bounds."""
    try:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (n,)))
    except ValueError:
        raise ValueError(f'{what}: expected {n} values (one per lane), got shape '
                         f'{np.shape(values)}') from None


def fuzzy_partitions(rows, cols, row_terms, col_terms, grids, product, out):
    """Evaluate into out (outputs, N). row_terms / col_terms: (lo, hi, a, b, c) with
    lo, hi of shape (M,) and a, b, c (terms, M), M = N or 1, every rising and falling
    side of nonzero width; grids (outputs, M, cells)."""
    n = out.shape[1]
    _fuzzy_partitions(_lanes(rows, n, 'row inputs'), _lanes(cols, n, 'column inputs'),
                      *row_terms, *col_terms, grids, bool(product), out)
    return out


def nearest_candidates(px, py, slot, start, count, cand, path_arrays, out):
    """Run _nearest_candidates; path_arrays: (ax, ay, sx, sy, seg_len2, gth, turn_sign),
    out: (dist, lateral, tangent, turn, settled). Returns out."""
    _nearest_candidates(px, py, slot, start, count, cand, *path_arrays, *out)
    return out


def lane_metrics(t, x, y, theta, v, w, rx, ry, rv, rw, dist, lateral, tangent, turn, t0, band):
    """(9, L) array of _lane_metrics."""
    out = np.empty((9, x.shape[0]))
    _lane_metrics(t, x, y, theta, v, w, rx, ry, rv, rw, dist, lateral, tangent, turn,
                  float(t0), float(band), out)
    return out


def grid_slots(px, py, x0, y0, h, nx, ny):
    """batch_metrics._Grid._slots: (slot of each point's cell among the occupied
    cells, -1 outside; the occupied cells, ascending)."""
    cell = np.empty(px.shape[0], dtype=np.int64)
    occupied = np.zeros(nx * ny, dtype=np.bool_)
    _grid_cells(px, py, float(x0), float(y0), float(h), int(nx), int(ny), cell, occupied)
    cells = np.flatnonzero(occupied)
    slot = np.empty(nx * ny, dtype=np.int32)
    slot[cells] = np.arange(cells.size, dtype=np.int32)
    point_slot = np.empty(px.shape[0], dtype=np.int32)
    _cell_slots(cell, slot, point_slot)
    return point_slot, cells


def dead_reckoning(odom, last, left, right, dt_s, resync):
    """_dead_reckoning on a BatchDeadReckoning's arrays from the readings `last` to
    left, right; returns (v, w). As on the numpy path, x and y change in place and
    the heading, its cos and its sin are new arrays."""
    n = odom.x_m.size
    v, w = np.empty(n), np.empty(n)
    odom.theta_rad, odom.cos_th, odom.sin_th = (
        odom.theta_rad.copy(), odom.cos_th.copy(), odom.sin_th.copy())
    _dead_reckoning(_lanes(left, n, 'left wheel angles'), _lanes(right, n, 'right wheel angles'),
                    _lanes(last[0], n, 'left wheel angles'), _lanes(last[1], n, 'right wheel angles'),
                    float(dt_s), odom.r, odom.two_b, odom.exact, bool(resync),
                    odom.x_m, odom.y_m, odom.theta_rad, odom.cos_th, odom.sin_th, v, w)
    return v, w
