"""The nearest point of a path to each of many points, exactly: the contour
errors of the metrics (distance, signed lateral offset, tangent, most recent
turn) and what the plots read.

The path's segments are binned into a square grid (each segment in every
cell its bounding box touches). A point searches rings of cells around its
own, nearest first, and stops once the nearest segment found is closer than
any segment outside the rings can be (nearer than the border of the box the
rings cover); a point outside the grid looks at every segment. Each segment
is judged by the same formula, and the lowest index wins a tie, so the
result equals a search over every segment, bit for bit.
"""
import math

import numpy as np

from hfuzzy_nav.core.formula import fastest, formula

GRID_MARGIN_M = 1.0        # the grid covers the path's box grown by this
MIN_CELL_M = 0.05          # cells at least this wide
MAX_CELLS = 1 << 22        # the cells grow to keep the grid this small


@formula
def segment_distance2(qx, qy, ax, ay, sx, sy, inv_len2):
    """(squared distance, u) from (qx, qy) to the segment from (ax, ay) along
    (sx, sy), u in [0, 1] the fraction along it of the nearest point; inv_len2
    is 1 / (sx^2 + sy^2), 0 for a segment of length 0."""
    u = ((qx - ax) * sx + (qy - ay) * sy) * inv_len2
    u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
    dx = qx - (ax + u * sx)
    dy = qy - (ay + u * sy)
    return dx * dx + dy * dy, u


@formula(inline=False)
def nearest_segment(qx, qy, ax, ay, sx, sy, inv_len2, nseg, x0, y0, h, nx, ny, cell_start,
                    cell_segments):
    """(index, squared distance, u) of the segment nearest to (qx, qy), the lowest
    index on a tie: a ring search of the grid (origin x0, y0, cells h wide, nx by
    ny, cell c = i * ny + j holding cell_segments[cell_start[c]:cell_start[c + 1]]),
    every segment for a point outside it."""
    best, best_d2, best_u = -1, math.inf, 0.0
    fx, fy = (qx - x0) / h, (qy - y0) / h
    if not (0.0 <= fx < nx and 0.0 <= fy < ny):
        for k in range(nseg):
            d2, u = segment_distance2(qx, qy, ax[k], ay[k], sx[k], sy[k], inv_len2[k])
            if d2 < best_d2 or best < 0:
                best, best_d2, best_u = k, d2, u
        return best, best_d2, best_u
    ci, cj = int(fx), int(fy)
    r = 0
    rings = max(nx, ny)
    while r <= rings:
        for i in range(ci - r, ci + r + 1):
            if i < 0 or i >= nx:
                continue
            edge = i == ci - r or i == ci + r
            step = 1 if edge else 2 * r
            j = cj - r
            while j <= cj + r:
                if 0 <= j < ny:
                    c = i * ny + j
                    for m in range(cell_start[c], cell_start[c + 1]):
                        k = cell_segments[m]
                        d2, u = segment_distance2(qx, qy, ax[k], ay[k], sx[k], sy[k],
                                                  inv_len2[k])
                        if d2 < best_d2 or (d2 == best_d2 and k < best):
                            best, best_d2, best_u = k, d2, u
                j += step if step > 0 else 1
        # Nothing outside the rings is nearer than the border of the box they cover
        # (less a margin for rounding): the point's own cell alone often suffices.
        if best >= 0:
            bx, by = fx - ci, fy - cj
            room = min(bx, 1.0 - bx, by, 1.0 - by) + r
            if math.sqrt(best_d2) < room * h * (1.0 - 1e-9):
                break
        r += 1
    return best, best_d2, best_u


@formula
def nearest_points(px, py, n, ax, ay, sx, sy, inv_len2, gth, turn_sign, nseg, x0, y0, h, nx,
                   ny, cell_start, cell_segments, dist, lateral, tangent, turn):
    """For each of the n points: the distance to the path, the signed lateral
    offset (left +), the path's tangent there (interpolated along the segment)
    and its most recent turn sign, into dist, lateral, tangent, turn. A point
    that is not finite gets NaN (and the first segment's turn sign)."""
    for i in range(n):
        qx, qy = px[i], py[i]
        if not (math.isfinite(qx) and math.isfinite(qy)):
            dist[i] = lateral[i] = tangent[i] = math.nan
            turn[i] = turn_sign[0]
            continue
        k, d2, u = nearest_segment(qx, qy, ax, ay, sx, sy, inv_len2, nseg, x0, y0, h, nx, ny,
                                   cell_start, cell_segments)
        d = math.sqrt(d2)
        cross = sx[k] * (qy - ay[k]) - sy[k] * (qx - ax[k])
        dist[i] = d
        lateral[i] = (1.0 if cross > 0.0 else -1.0 if cross < 0.0 else 0.0) * d
        tangent[i] = gth[k] + u * (gth[k + 1] - gth[k])
        turn[i] = turn_sign[k]


class PathGrid:
    """A polyline (x, y, tangent, turn sign at each vertex) binned for nearest()."""

    def __init__(self, gx, gy, gth, turn_sign):
        gx, gy = np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)
        if gx.size < 2:   # a single point: one segment of length 0
            gx, gy = np.repeat(gx, 2), np.repeat(gy, 2)
            gth, turn_sign = np.repeat(gth, 2), np.repeat(turn_sign, 2)
        self.gth = np.ascontiguousarray(gth, dtype=float)
        self.turn_sign = np.ascontiguousarray(turn_sign, dtype=float)
        self.ax, self.ay = gx[:-1].copy(), gy[:-1].copy()
        self.sx, self.sy = np.diff(gx), np.diff(gy)
        len2 = self.sx * self.sx + self.sy * self.sy
        self.inv_len2 = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0.0)
        self.nseg = self.ax.size
        self.x0, self.y0 = gx.min() - GRID_MARGIN_M, gy.min() - GRID_MARGIN_M
        w, hgt = gx.max() + GRID_MARGIN_M - self.x0, gy.max() + GRID_MARGIN_M - self.y0
        self.h = max(MIN_CELL_M, math.sqrt(w * hgt / MAX_CELLS))
        self.nx, self.ny = int(w / self.h) + 1, int(hgt / self.h) + 1
        # Every cell each segment's bounding box touches.
        lo_i = np.floor((np.minimum(gx[:-1], gx[1:]) - self.x0) / self.h).astype(np.int64)
        hi_i = np.floor((np.maximum(gx[:-1], gx[1:]) - self.x0) / self.h).astype(np.int64)
        lo_j = np.floor((np.minimum(gy[:-1], gy[1:]) - self.y0) / self.h).astype(np.int64)
        hi_j = np.floor((np.maximum(gy[:-1], gy[1:]) - self.y0) / self.h).astype(np.int64)
        cells, segs = [], []
        for di in range(int((hi_i - lo_i).max()) + 1):
            for dj in range(int((hi_j - lo_j).max()) + 1):
                keep = (lo_i + di <= hi_i) & (lo_j + dj <= hi_j)
                cells.append(((lo_i + di) * self.ny + lo_j + dj)[keep])
                segs.append(np.nonzero(keep)[0])
        cells, segs = np.concatenate(cells), np.concatenate(segs)
        order = np.lexsort((segs, cells))
        self.cell_segments = segs[order].astype(np.int64)
        counts = np.bincount(cells, minlength=self.nx * self.ny)
        self.cell_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    def nearest(self, px, py):
        """(distance, lateral offset, tangent, turn sign) arrays for points px, py."""
        px = np.ascontiguousarray(px, dtype=float).ravel()
        py = np.ascontiguousarray(py, dtype=float).ravel()
        n = px.size
        out = tuple(np.empty(n) for _ in range(4))
        fastest(nearest_points)(px, py, n, self.ax, self.ay, self.sx, self.sy, self.inv_len2,
                                self.gth, self.turn_sign, self.nseg, self.x0, self.y0, self.h,
                                self.nx, self.ny, self.cell_start, self.cell_segments, *out)
        return out
