"""A time law for an untimed path (a planner's or RViz's nav_msgs/Path,
stamps zero or all equal): the speed along the arc length limited by
`max_speed_mps`, by a lateral acceleration over the path's curvature (as
Nav2's Regulated Pure Pursuit regulates speed by curvature), and by
`max_accel_mps2` forward and backward, from the robot's speed at the path
point nearest it to a stop at the end. Plain numpy: no ROS."""
import math
from dataclasses import dataclass

import numpy as np

from hfuzzy_nav.core.reference import SampledReference

SPACING_M = 0.02            # the path is resampled to this arc-length step (or coarser:)
MAX_SAMPLES = 20_000        # a long path gets a coarser step: bounded work and a bounded followed path
CURVATURE_WINDOW_M = 0.2    # curvature is the heading change over this much arc: grid paths are jagged
MIN_LENGTH_M = 1e-3
MAX_LENGTH_M = 10_000.0     # as scenario paths


@dataclass(frozen=True)
class SpeedLimits:
    max_speed_mps: float
    max_accel_mps2: float
    max_lateral_accel_mps2: float
    max_rate_radps: float = math.inf      # curves are also slowed so that v |k| stays below it

    def __post_init__(self):
        for name in ('max_speed_mps', 'max_accel_mps2', 'max_lateral_accel_mps2', 'max_rate_radps'):
            value = getattr(self, name)
            if not (value > 0.0 and (math.isfinite(value) or name == 'max_rate_radps')):
                raise ValueError(f'{name} must be finite and > 0, got {value}')


def is_untimed(stamps_s):
    """True when every pose stamp is the same (zero, or the planner's one time)."""
    return len(stamps_s) > 0 and all(t == stamps_s[0] for t in stamps_s)


def resample(xs, ys, spacing_m=SPACING_M):
    """(s, x, y) at a uniform arc-length step, repeated points dropped."""
    x, y = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    step = np.hypot(np.diff(x), np.diff(y))
    keep = np.concatenate([[True], step > 1e-9])
    x, y = x[keep], y[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    if s[-1] < MIN_LENGTH_M:
        raise ValueError(f'the path is {s[-1]:.2g} m long: nothing to follow')
    if s[-1] > MAX_LENGTH_M:
        raise ValueError(f'the path is {s[-1]:.0f} m long: at most {MAX_LENGTH_M:g} m')
    spacing_m = max(spacing_m, s[-1] / MAX_SAMPLES)
    grid = np.linspace(0.0, s[-1], max(2, int(math.ceil(s[-1] / spacing_m)) + 1))
    return grid, np.interp(grid, s, x), np.interp(grid, s, y)


def headings_and_curvature(s, x, y, window_m=CURVATURE_WINDOW_M):
    """Tangent heading (unwrapped) at each point, and the curvature as the
    heading change over `window_m` of arc centred on the point."""
    heading = np.unwrap(np.arctan2(np.gradient(y), np.gradient(x)))
    half = 0.5 * window_m
    lo = np.interp(np.clip(s - half, s[0], s[-1]), s, heading)
    hi = np.interp(np.clip(s + half, s[0], s[-1]), s, heading)
    span = np.clip(s + half, s[0], s[-1]) - np.clip(s - half, s[0], s[-1])
    curvature = np.where(span > 0.0, (hi - lo) / np.maximum(span, 1e-12), 0.0)
    return heading, curvature


def curvature_speed_limit(curvature_1pm, limits):
    """The fastest speed at each point: max_speed, and in curves sqrt(a_lat / |k|)
    and max_rate / |k|."""
    k = np.maximum(np.abs(np.asarray(curvature_1pm, dtype=float)), 1e-12)
    lateral = np.sqrt(limits.max_lateral_accel_mps2 / k)
    return np.minimum(np.minimum(limits.max_speed_mps, lateral), limits.max_rate_radps / k)


def speed_profile(s, ceiling_mps, start_speed_mps, max_accel_mps2):
    """Speeds along s under the ceiling: from start_speed (clipped to the
    ceiling) accelerating at most max_accel, braking at most max_accel into
    every lower ceiling ahead and to a stop at the end."""
    v = np.array(ceiling_mps, dtype=float)
    ds = np.diff(s)
    v[0] = min(v[0], max(0.0, start_speed_mps))
    v[-1] = 0.0
    for i in range(len(ds)):        # forward: accelerate no faster than a_max
        v[i + 1] = min(v[i + 1], math.sqrt(v[i] * v[i] + 2.0 * max_accel_mps2 * ds[i]))
    for i in range(len(ds) - 1, -1, -1):   # backward: brake no harder than a_max
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + 2.0 * max_accel_mps2 * ds[i]))
    return v


def nearest_index(x, y, px, py):
    return int(np.argmin((x - px) ** 2 + (y - py) ** 2))


def timed_reference(xs, ys, limits, robot_xy=None, robot_speed_mps=0.0):
    """A SampledReference (t from 0) for the path through (xs, ys), starting at
    the point nearest `robot_xy` (the path's start when None) at the robot's
    speed. Headings are the path's tangents; the poses' own orientations are
    not used (planners leave them zero or along the path)."""
    s, x, y = resample(xs, ys)
    heading, curvature = headings_and_curvature(s, x, y)
    if robot_xy is not None:
        i = nearest_index(x, y, *robot_xy)
        if i >= len(s) - 1:
            i = len(s) - 2       # at the end already: still a two-pose reference to stop on
        s, x, y, heading, curvature = (a[i:] for a in (s - s[i], x, y, heading, curvature))
    v = speed_profile(s, curvature_speed_limit(curvature, limits), robot_speed_mps,
                      limits.max_accel_mps2)
    ds = np.diff(s)
    mean = 0.5 * (v[:-1] + v[1:])
    # A step from rest to rest (a path of one step, or the robot at its end)
    # is crossed accelerating then braking at a_max: 2 sqrt(ds / a).
    rest_to_rest = 2.0 * np.sqrt(ds / limits.max_accel_mps2)
    dt = np.where(mean > 1e-9, ds / np.maximum(mean, 1e-9), rest_to_rest)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return SampledReference(t, x, y, heading, v, v * curvature)
