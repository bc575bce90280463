"""Tracking metrics of a run, shared by `sim`, `launch` and bag analysis.

Inputs are the robot's ground-truth samples and a SampledReference; the
README defines each key.
"""
import math

import numpy as np

from hfuzzy_nav.core.formula import fastest, formula, hypot

SETTLING_BAND_M = 0.05
METRIC_KEYS = ('max_position_error_m', 'rms_position_error_m', 'max_cross_track_error_m',
               'max_orientation_error_rad', 'final_position_error_m', 'overshoot_m',
               'settling_time_s', 'v_rms_error_mps', 'w_rms_error_radps', 'sim_duration_s',
               'wall_time_s', 'real_time_factor')


@formula
def nan_max(m, x):
    """max(m, x) where a NaN wins, as numpy's maximum."""
    if m != m:
        return m
    return x if (x != x or x > m) else m


@formula
def run_metrics(t, x, y, theta, v, w, rx, ry, rv, rw, dist, lateral, tangent, turn, n, t0_s,
                band_m, out):
    """One run's n samples against the reference at the same times (rx .. rw) and
    the nearest path points (dist .. turn): into out the maximum, rms and final
    position errors, the maximum cross-track and orientation errors (against the
    tangent), the overshoot (the furthest outside of the most recent turn; the
    maximum cross-track error on a path with no turn), the settling time (from
    t0_s to the last exit from the band_m band; -1: never settled), and the v and
    w rms errors. A NaN sample makes the maxima NaN."""
    pos_max = cross_max = orient_max = worst_out = -math.inf
    has_turn = False
    pos2 = v2 = w2 = 0.0
    last = -1
    pe = 0.0
    for j in range(n):
        pe = hypot(rx[j] - x[j], ry[j] - y[j])
        pos_max = nan_max(pos_max, pe)
        pos2 += pe * pe
        d = dist[j]
        cross_max = nan_max(cross_max, d)
        orient_max = nan_max(orient_max, abs((theta[j] - tangent[j] + math.pi) % (2.0 * math.pi)
                                             - math.pi))
        if turn[j] != 0.0:
            has_turn = True
            worst_out = nan_max(worst_out, -turn[j] * lateral[j])
        if t[j] >= t0_s and d > band_m:
            last = j
        e = rv[j] - v[j]
        v2 += e * e
        e = rw[j] - w[j]
        w2 += e * e
    out[0] = pos_max
    out[1] = math.sqrt(pos2 / n)
    out[2] = cross_max
    out[3] = orient_max
    out[4] = pe
    out[5] = (worst_out if worst_out > 0.0 else 0.0) if has_turn else cross_max
    out[6] = 0.0 if last < 0 else -1.0 if last == n - 1 else t[last + 1] - t0_s
    out[7] = math.sqrt(v2 / n)
    out[8] = math.sqrt(w2 / n)


def tracking_metrics(t, x, y, theta, v, w, reference, wall_time_s=None,
                     settling_band_m=SETTLING_BAND_M):
    """A dict with METRIC_KEYS (the timing ones None when wall time is unknown)."""
    m = tracking_metrics_lanes(t, [x], [y], [theta], [v], [w], reference, settling_band_m)[0]
    if wall_time_s is not None:
        m['wall_time_s'] = float(wall_time_s)
        m['real_time_factor'] = m['sim_duration_s'] / wall_time_s if wall_time_s else None
    return m


def tracking_metrics_lanes(t, x, y, theta, v, w, reference, settling_band_m=SETTLING_BAND_M):
    """[tracking_metrics of each row] of the (L, n) robot samples x .. w, every run
    against `reference` at the times t (wall_time_s and real_time_factor None)."""
    t = np.ascontiguousarray(t, dtype=float)
    # Rows are read in place: the lanes of a batch's log need not be copied.
    x, y, theta, v, w = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (x, y, theta, v, w))
    if t.size == 0:
        raise ValueError('no robot samples to analyse')
    lanes, n = x.shape
    if t.shape != (n,) or any(a.shape != (lanes, n) for a in (y, theta, v, w)):
        raise ValueError(f'expected (L, {t.size}) arrays for {t.size} times')
    rx, ry, _, rv, rw = (np.ascontiguousarray(a) for a in reference.at_times(t))
    turn_start = reference.first_turn_time_s()
    t0 = float(t[0] if turn_start is None else turn_start)
    duration = float(t[-1] - t[0])
    reduce = fastest(run_metrics)
    out = np.empty(9)
    results = []
    for i in range(lanes):
        xi, yi = np.ascontiguousarray(x[i]), np.ascontiguousarray(y[i])
        dist, lateral, tangent, turn = reference.nearest(xi, yi)
        reduce(t, xi, yi, np.ascontiguousarray(theta[i]), np.ascontiguousarray(v[i]),
               np.ascontiguousarray(w[i]), rx, ry, rv, rw, dist, lateral, tangent, turn, n, t0,
               float(settling_band_m), out)
        m = dict(zip(METRIC_KEYS, (float(a) for a in out)))
        m['settling_time_s'] = None if out[6] < 0.0 else float(out[6])  # None: never settled
        m.update(sim_duration_s=duration, wall_time_s=None, real_time_factor=None)
        results.append(m)
    return results


def format_table(metrics, title=None):
    """The metrics as an aligned two-column text table."""
    lines = [title] if title else []
    width = max(len(k) for k in METRIC_KEYS)
    for key in METRIC_KEYS:
        value = metrics.get(key)
        text = 'n/a' if value is None else f'{value:.4f}' if isinstance(value, float) else str(value)
        lines.append(f'  {key:<{width}}  {text}')
    return '\n'.join(lines)
