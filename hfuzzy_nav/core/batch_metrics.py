"""Tracking metrics of many runs against one reference at once.

`tracking_metrics_batch` is core.metrics.tracking_metrics for L lanes that
share a reference and a time base, and `nearest_fast` is
SampledReference.nearest without its brute force over every segment for
every point: both give the scalar's numbers (test_batch_metrics pins the
metrics to 1e-9; nearest is bit for bit).

nearest_fast is exact, not approximate. The points are binned into a grid of
cells; each occupied cell gets the segments that can be nearest to any point
in it (those within Dmin + 2 r of its centre, r the cell's half diagonal),
provably complete: every segment left out has both ends beyond the K-th
nearest vertex of the centre, so is at least sqrt(d_K^2 - L_max^2 / 4) away
(its nearest point is an end, or the foot of a right angle within L/2 of
one). Each point then evaluates
only its cell's few candidates, with the scalar's own formulas, and the
lowest index wins a tie as np.argmin's does. Points the grid cannot settle
(outside it, in a cell the check fails for) try k nearest vertices of their
own, verified the same way; what is left, and any non-finite point, goes to
SampledReference.nearest itself. Where numba is there, the binning, each
point's candidates and the per-lane reductions of the metrics are compiled
loops (core/batch_kernels.py), the same numbers.
"""
import math
import os
import weakref
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree

from hfuzzy_nav.core import batch_kernels as kernels
from hfuzzy_nav.core.metrics import METRIC_KEYS, SETTLING_BAND_M
from hfuzzy_nav.core.reference import wrap_array

GRID_MARGIN_M = 1.0        # the grid covers the path's box grown by this
MAX_CELLS = 1 << 22        # the cell grows past spacing / 2 to keep the grid this small
CELL_K = (16, 64, 256)     # nearest vertices tried per cell, until the check holds
POINT_K = (4, 16, 64)      # the same per point, for points the grid leaves
WIDTHS = (1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256)   # list lengths
CHUNK_ELEMENTS = 1 << 16   # points x candidates evaluated at once: buffers that stay in cache
CHUNK_POINTS = 1 << 16     # points sorted by list length at once, a task each
THREADS = min(4, os.cpu_count() or 1)   # tasks at once; 1: none in threads

_PATHS = weakref.WeakKeyDictionary()       # reference -> {spacing: _Path}


class _Path:
    """The polyline of reference.path_points(spacing) as nearest() sees it."""

    def __init__(self, reference, spacing_m):
        self.gx, self.gy, self.gth, self.turn_sign = reference.path_points(spacing_m)
        gx, gy = self.gx, self.gy
        self.ax, self.ay = gx[:-1], gy[:-1]
        self.sx, self.sy = np.diff(gx), np.diff(gy)
        self.seg_len2 = self.sx * self.sx + self.sy * self.sy
        self.nseg = self.ax.size
        # A zero-length segment makes every d2 of the scalar NaN: leave it to the scalar.
        self.degenerate = gx.size < 2 or not np.all(self.seg_len2 > 0.0)
        if self.degenerate:
            return
        self.quarter_lmax2 = float(self.seg_len2.max()) / 4.0
        self.tree = cKDTree(np.column_stack([gx, gy]))
        self.scale = float(max(np.abs(gx).max(), np.abs(gy).max(), 1.0))

    def arrays(self):
        """What kernels.nearest_candidates reads of the path."""
        return (self.ax, self.ay, self.sx, self.sy, self.seg_len2, self.gth, self.turn_sign)

    def candidates_of(self, vertices):
        """Segments touching the given vertices (m, k): (m, 2k), in range."""
        return np.clip(np.concatenate([vertices - 1, vertices], axis=1), 0, self.nseg - 1)

    def d2(self, qx, qy, seg, buf=None):
        """(u, d2) of points qx, qy against segments seg (an index array they broadcast
        with): nearest()'s formulas, into the scratch buf (6, *seg.shape) when given."""
        if buf is None:
            buf = np.empty((6,) + seg.shape)
        ax, ay, sx, sy, u, t = buf
        np.take(self.ax, seg, out=ax, mode='clip')
        np.take(self.ay, seg, out=ay, mode='clip')
        np.take(self.sx, seg, out=sx, mode='clip')
        np.take(self.sy, seg, out=sy, mode='clip')
        np.subtract(qx, ax, out=u)
        u *= sx
        np.subtract(qy, ay, out=t)
        t *= sy
        u += t
        u /= np.take(self.seg_len2, seg, out=t, mode='clip')
        np.clip(u, 0.0, 1.0, out=u)
        np.multiply(u, sx, out=sx)
        ax += sx                                   # cx
        np.multiply(u, sy, out=sy)
        ay += sy                                   # cy
        np.subtract(qx, ax, out=ax)
        np.square(ax, out=ax)
        np.subtract(qy, ay, out=ay)
        np.square(ay, out=ay)
        ax += ay
        return u, ax


def _path(reference, spacing_m):
    per = _PATHS.setdefault(reference, {})
    if spacing_m not in per:
        per[spacing_m] = _Path(reference, spacing_m)
    return per[spacing_m]


class _Grid:
    """The occupied cells of points px, py, each with its candidate segments: lists of
    a length in WIDTHS, code[cell] the index of that length (len(WIDTHS): unsettled),
    lists[code] the lists of that length, row pos[cell] of it."""

    def __init__(self, path, px, py, spacing_m):
        x0 = path.gx.min() - GRID_MARGIN_M
        y0 = path.gy.min() - GRID_MARGIN_M
        w = path.gx.max() + GRID_MARGIN_M - x0
        hgt = path.gy.max() + GRID_MARGIN_M - y0
        h = max(0.5 * spacing_m, math.sqrt(w * hgt / MAX_CELLS))
        nx, ny = int(w / h) + 1, int(hgt / h) + 1
        if kernels.AVAILABLE:
            self.point_slot, cells = kernels.grid_slots(px, py, x0, y0, h, nx, ny)
        else:
            self.point_slot, cells = self._slots(px, py, x0, y0, h, nx, ny)
        self.code = np.full(cells.size, len(WIDTHS), dtype=np.int8)
        self.pos = np.zeros(cells.size, dtype=np.int64)
        self.lists = {}
        cx = x0 + (cells // ny + 0.5) * h
        cy = y0 + (cells % ny + 0.5) * h
        # The half diagonal, with room for a point binned by rounding into a neighbour.
        r = 0.5 * math.sqrt(2.0) * h * (1.0 + 1e-9) + 1e-12 * path.scale
        todo = np.arange(cells.size)
        for k in CELL_K:
            if todo.size == 0:
                break
            todo = self._settle(path, cx[todo], cy[todo], todo, k, r)

    @staticmethod
    def _slots(px, py, x0, y0, h, nx, ny):
        """(slot of each point's cell among the occupied ones, -1 outside the grid;
        the occupied cells, ascending)."""
        with np.errstate(invalid='ignore'):
            # Non-finite or far points come out negative or huge: outside.
            ix = np.floor((px - x0) / h).astype(np.int64)
            iy = np.floor((py - y0) / h).astype(np.int64)
        inside = (ix.view(np.uint64) < nx) & (iy.view(np.uint64) < ny)
        cell = ix
        cell *= ny
        cell += iy
        cell[~inside] = 0
        occupied = np.zeros(nx * ny, dtype=bool)
        occupied[cell[inside]] = True
        cells = np.flatnonzero(occupied)
        slot = np.empty(nx * ny, dtype=np.int32)
        slot[cells] = np.arange(cells.size, dtype=np.int32)
        point_slot = np.take(slot, cell)
        point_slot[~inside] = -1
        return point_slot, cells

    def csr(self):
        """(start, count, cand): cell c's candidates are cand[start[c]:start[c] + count[c]]
        (count 0: unsettled), for kernels.nearest_candidates."""
        start = np.zeros(self.code.size, dtype=np.int64)
        count = np.zeros(self.code.size, dtype=np.int64)
        parts, base = [], 0
        for c in sorted(self.lists):
            block = self.lists[c]
            cells = np.flatnonzero(self.code == c)
            start[cells] = base + self.pos[cells] * block.shape[1]
            count[cells] = block.shape[1]
            parts.append(block.ravel())
            base += block.size
        cand = np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, dtype=np.int64)
        return start, count, cand

    def _settle(self, path, cx, cy, slots, k, r):
        """Candidates of the cells at slots from their centres' k nearest vertices;
        returns the slots whose check fails."""
        nvert = path.gx.size
        k = min(k, nvert)
        dk, iv = path.tree.query(np.column_stack([cx, cy]), k=k)
        dk, iv = dk.reshape(len(slots), k), iv.reshape(len(slots), k)
        seg = path.candidates_of(iv)
        _, d2 = path.d2(cx[:, None], cy[:, None], seg)
        dist = np.sqrt(d2)
        eps = 1e-9 + 1e-12 * path.scale
        thr = dist.min(axis=1) + 2.0 * r + eps
        if k == nvert:
            complete = np.ones(len(slots), dtype=bool)
        else:
            complete = dk[:, -1] ** 2 - path.quarter_lmax2 > thr * thr
        big = path.nseg
        keep = np.where(dist <= thr[:, None], seg, big)
        keep.sort(axis=1)
        keep[:, 1:][keep[:, 1:] == keep[:, :-1]] = big     # duplicates out
        keep.sort(axis=1)
        count = (keep < big).sum(axis=1)
        free = complete.copy()
        for c, width in enumerate(WIDTHS):
            rows = np.flatnonzero(free & (count <= width))
            if rows.size == 0:
                continue
            free[rows] = False
            block = keep[rows, :width] if keep.shape[1] >= width else np.pad(
                keep[rows], ((0, 0), (0, width - keep.shape[1])), constant_values=big)
            # Padded with the lowest candidate: argmin still picks the lowest of a tie.
            block = np.where(block == big, block[:, :1], block)
            prev = self.lists.get(c)
            at = 0 if prev is None else len(prev)
            self.code[slots[rows]] = c
            self.pos[slots[rows]] = at + np.arange(rows.size)
            self.lists[c] = block if prev is None else np.concatenate([prev, block])
        return slots[free | ~complete]


def _evaluate(path, qx, qy, seg):
    """(dist, lateral, tangent, turn, d2) for points qx, qy whose candidates are the
    rows of seg (n, w), ascending: the scalar's formulas on its nearest candidate. In
    pieces that stay in cache, a candidate per row (w, piece) so every pass is
    contiguous; the first of equal minima wins, as np.argmin's."""
    n, width = seg.shape
    out = tuple(np.empty(n) for _ in range(5))
    dist, lateral, tangent, turn, d2k = out
    step = max(1, CHUNK_ELEMENTS // width)
    buf = np.empty((6, width * min(n, step)))
    gth, turn_sign = path.gth, path.turn_sign
    for lo in range(0, n, step):
        hi = min(n, lo + step)
        m = hi - lo
        s = np.ascontiguousarray(seg[lo:hi].T)
        x, y = qx[lo:hi], qy[lo:hi]
        u, d2 = path.d2(x, y, s, buf[:, :width * m].reshape(6, width, m))
        if width <= 8:
            best = d2[0].copy()
            j = np.zeros(m, dtype=np.intp)
            for r in range(1, width):
                better = np.less(d2[r], best)     # strictly: a tie keeps the earlier
                np.copyto(best, d2[r], where=better)
                np.copyto(j, r, where=better)
        else:
            j = np.argmin(d2, axis=0)
        flat = j * m
        flat += np.arange(m)
        k = np.take(s, flat)
        uk = np.take(u, flat)
        dk = np.take(d2, flat, out=d2k[lo:hi])
        d = np.sqrt(dk, out=dist[lo:hi])
        cross = path.sx[k] * (y - path.ay[k]) - path.sy[k] * (x - path.ax[k])
        np.multiply(np.sign(cross), d, out=lateral[lo:hi])
        g0 = gth[k]
        np.add(g0, uk * (gth[k + 1] - g0), out=tangent[lo:hi])
        np.take(turn_sign, k, out=turn[lo:hi])
    return out


def nearest_fast(reference, px, py, spacing_m=0.01):
    """reference.nearest(px, py, spacing_m), the same four arrays bit for bit, fast."""
    px = np.asarray(px, dtype=float).ravel()
    py = np.asarray(py, dtype=float).ravel()
    if px.shape != py.shape:
        raise ValueError(f'{px.size} x values for {py.size} y values')
    path = _path(reference, spacing_m)
    if path.degenerate or px.size == 0:
        return reference.nearest(px, py, spacing_m)
    n = px.size
    grid = _Grid(path, px, py, spacing_m)
    slot = grid.point_slot
    if kernels.AVAILABLE:
        out = tuple(np.empty(n) for _ in range(4))
        settled = np.empty(n, dtype=bool)
        start, count, cand = grid.csr()
        kernels.nearest_candidates(px, py, slot, start, count, cand, path.arrays(),
                                    out + (settled,))
        return _finish(path, reference, px, py, spacing_m, out, np.flatnonzero(~settled))
    unsettled = len(WIDTHS)
    code = np.full(n, unsettled, dtype=np.int8)
    pos = np.zeros(n, dtype=np.int64)
    has = np.flatnonzero(slot >= 0)
    code[has] = np.take(grid.code, slot[has])
    pos[has] = np.take(grid.pos, slot[has])
    out = dist, lateral, tangent, turn = tuple(np.empty(n) for _ in range(4))

    def piece(lo):
        """The points from lo, sorted there by the length of their lists (a sort that
        stays in cache); returns the unsettled ones."""
        c = code[lo:lo + CHUNK_POINTS]
        o = np.argsort(c, kind='stable')
        bounds = np.searchsorted(c[o], np.arange(unsettled + 2))
        for w in range(unsettled):
            a, b = bounds[w], bounds[w + 1]
            if a < b:
                idx = o[a:b] + lo
                got = _evaluate(path, px[idx], py[idx], grid.lists[w][pos[idx]])
                for arr, val in zip(out, got):
                    arr[idx] = val
        return o[bounds[unsettled]:] + lo

    starts = range(0, n, CHUNK_POINTS)
    if THREADS > 1 and len(starts) > 1:
        # Pieces write apart and numpy lets go of the GIL in its loops: on 2 idle
        # cores 10,000 x 1,601 points take 2.2 s instead of 3.6.
        with ThreadPoolExecutor(min(THREADS, len(starts))) as pool:
            rest = np.concatenate(list(pool.map(piece, starts)))
    else:
        rest = np.concatenate([piece(lo) for lo in starts])
    return _finish(path, reference, px, py, spacing_m, out, rest)


def _finish(path, reference, px, py, spacing_m, out, rest):
    """out completed at the points `rest` the grid left: their own k nearest vertices,
    the same check per point, and what is left after that, the scalar itself."""
    left = rest[np.isfinite(px[rest]) & np.isfinite(py[rest])]
    for k in POINT_K:
        if left.size == 0:
            break
        k = min(k, path.gx.size)
        dk, iv = path.tree.query(np.column_stack([px[left], py[left]]), k=k, workers=-1)
        dk, iv = dk.reshape(left.size, k), iv.reshape(left.size, k)
        got = _evaluate(path, px[left], py[left], np.sort(path.candidates_of(iv), axis=1))
        d2 = got[4]
        ok = (dk[:, -1] ** 2 - path.quarter_lmax2 > d2 + 1e-9 + 1e-9 * d2) | (k == path.gx.size)
        for arr, val in zip(out, got):
            arr[left[ok]] = val[ok]
        rest = np.setdiff1d(rest, left[ok], assume_unique=True)
        left = left[~ok]
    # What is left, or not finite: the scalar itself.
    if rest.size:
        for arr, val in zip(out, reference.nearest(px[rest], py[rest], spacing_m)):
            arr[rest] = val
    return out


def tracking_metrics_batch(t, x, y, theta, v, w, reference, settling_band_m=SETTLING_BAND_M):
    """[tracking_metrics(t, x[i], y[i], theta[i], v[i], w[i], reference)] for the L rows
    of the (L, n) arrays x .. w (wall_time_s and real_time_factor None)."""
    t = np.asarray(t, dtype=float)
    # C order: the row means then sum pairwise, as the scalar's 1-D means do.
    x, y, theta, v, w = (np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=float)))
                         for a in (x, y, theta, v, w))
    if t.size == 0:
        raise ValueError('no robot samples to analyse')
    lanes, n = x.shape
    if t.shape != (n,) or any(a.shape != (lanes, n) for a in (y, theta, v, w)):
        raise ValueError(f'expected (L, {t.size}) arrays for {t.size} times')
    rx, ry, _, rv, rw = reference.at_times(t)
    dist, lateral, tangent, turn = (a.reshape(lanes, n)
                                    for a in nearest_fast(reference, x.ravel(), y.ravel()))
    turn_start = reference.first_turn_time_s()
    t0 = t[0] if turn_start is None else turn_start
    duration = float(t[-1] - t[0])
    if kernels.AVAILABLE:
        m = kernels.lane_metrics(t, x, y, theta, v, w, *(np.ascontiguousarray(a, dtype=float)
                                                         for a in (rx, ry, rv, rw)),
                                  dist, lateral, tangent, turn, t0, settling_band_m)
        return [_metrics_dict(m[0, i], m[1, i], m[2, i], m[3, i], m[4, i], m[5, i],
                              None if m[6, i] < 0.0 else float(m[6, i]), m[7, i], m[8, i],
                              duration) for i in range(lanes)]
    pos_err = np.hypot(rx - x, ry - y)
    orient = np.abs(wrap_array(theta - tangent))
    outside = -turn * lateral
    turning = turn != 0.0
    has_turn = turning.any(axis=1)
    worst_outside = np.where(turning, outside, -np.inf).max(axis=1)
    # As max(0.0, m): 0 unless m > 0 (a NaN too).
    overshoot = np.where(has_turn, np.where(worst_outside > 0.0, worst_outside, 0.0),
                         dist.max(axis=1))
    after = t >= t0
    outside_band = after & (dist > settling_band_m)
    ever = outside_band.any(axis=1)
    last = n - 1 - np.argmax(outside_band[:, ::-1], axis=1)
    pos_max = pos_err.max(axis=1)
    pos_rms = np.sqrt(np.mean(pos_err ** 2, axis=1))
    cross_max = dist.max(axis=1)
    orient_max = orient.max(axis=1)
    v_rms = np.sqrt(np.mean((rv - v) ** 2, axis=1))
    w_rms = np.sqrt(np.mean((rw - w) ** 2, axis=1))
    out = []
    for i in range(lanes):
        if not ever[i]:
            settling = 0.0
        elif outside_band[i, -1]:
            settling = None   # never settled within the run
        else:
            settling = float(t[last[i] + 1] - t0)
        out.append(_metrics_dict(pos_max[i], pos_rms[i], cross_max[i], orient_max[i],
                                 pos_err[i, -1], overshoot[i], settling, v_rms[i], w_rms[i],
                                 duration))
    return out


def _metrics_dict(pos_max, pos_rms, cross_max, orient_max, final, overshoot, settling, v_rms,
                  w_rms, duration):
    m = {
        'max_position_error_m': float(pos_max),
        'rms_position_error_m': float(pos_rms),
        'max_cross_track_error_m': float(cross_max),
        'max_orientation_error_rad': float(orient_max),
        'final_position_error_m': float(final),
        'overshoot_m': float(overshoot),
        'settling_time_s': settling,
        'v_rms_error_mps': float(v_rms),
        'w_rms_error_radps': float(w_rms),
        'sim_duration_s': duration,
        'wall_time_s': None,
        'real_time_factor': None,
    }
    return {key: m[key] for key in METRIC_KEYS}
