"""Tracking metrics of a run, shared by `sim`, `launch` and bag analysis.

Inputs are the robot's ground-truth samples and a SampledReference; the
README defines each key.
"""
import math

import numpy as np

from hfuzzy_nav.core.reference import wrap_array

SETTLING_BAND_M = 0.05
METRIC_KEYS = ('max_position_error_m', 'rms_position_error_m', 'max_cross_track_error_m',
               'max_orientation_error_rad', 'final_position_error_m', 'overshoot_m',
               'settling_time_s', 'v_rms_error_mps', 'w_rms_error_radps', 'sim_duration_s',
               'wall_time_s', 'real_time_factor')


def tracking_metrics(t, x, y, theta, v, w, reference, wall_time_s=None,
                     settling_band_m=SETTLING_BAND_M):
    """A dict with METRIC_KEYS (the timing ones None when wall time is unknown)."""
    t = np.asarray(t, dtype=float)
    x, y, theta, v, w = (np.asarray(a, dtype=float) for a in (x, y, theta, v, w))
    if t.size == 0:
        raise ValueError('no robot samples to analyse')
    rx, ry, _, rv, rw = reference.at_times(t)
    pos_err = np.hypot(rx - x, ry - y)
    dist, lateral, tangent, turn = reference.nearest(x, y)
    orient = np.abs(wrap_array(theta - tangent))
    # Outside of the most recent turn is the side opposite its direction.
    outside = -turn * lateral
    has_turn = np.any(turn != 0.0)
    overshoot = float(max(0.0, outside[turn != 0.0].max())) if has_turn else float(dist.max())
    turn_start = reference.first_turn_time_s()
    t0 = t[0] if turn_start is None else turn_start
    after = t >= t0
    outside_band = after & (dist > settling_band_m)
    if not outside_band.any():
        settling = 0.0
    elif outside_band[-1]:
        settling = None  # never settled within the run
    else:
        last = np.nonzero(outside_band)[0][-1]
        settling = float(t[last + 1] - t0)
    duration = float(t[-1] - t[0])
    out = {
        'max_position_error_m': float(pos_err.max()),
        'rms_position_error_m': float(math.sqrt(np.mean(pos_err ** 2))),
        'max_cross_track_error_m': float(dist.max()),
        'max_orientation_error_rad': float(orient.max()),
        'final_position_error_m': float(pos_err[-1]),
        'overshoot_m': overshoot,
        'settling_time_s': settling,
        'v_rms_error_mps': float(math.sqrt(np.mean((rv - v) ** 2))),
        'w_rms_error_radps': float(math.sqrt(np.mean((rw - w) ** 2))),
        'sim_duration_s': duration,
        'wall_time_s': None if wall_time_s is None else float(wall_time_s),
        'real_time_factor': (duration / wall_time_s) if wall_time_s else None,
    }
    return out


def format_table(metrics, title=None):
    """The metrics as an aligned two-column text table."""
    lines = [title] if title else []
    width = max(len(k) for k in METRIC_KEYS)
    for key in METRIC_KEYS:
        value = metrics.get(key)
        text = 'n/a' if value is None else f'{value:.4f}' if isinstance(value, float) else str(value)
        lines.append(f'  {key:<{width}}  {text}')
    return '\n'.join(lines)
