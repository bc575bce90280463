"""Reference trajectories: paths built from line and arc segments with a
trapezoidal speed law (position mode), velocity profiles (velocity mode),
and the sampled form both reduce to, which metrics and the ROS Path use."""
import bisect
import math

import numpy as np

from hfuzzy_nav.core.dead_reckoning import chord_factor
from hfuzzy_nav.core.nearest import PathGrid


class Segment:
    """A line (curvature 0) or an arc of signed curvature; positive turns left."""

    def __init__(self, length_m, curvature_1pm):
        self.length_m = length_m
        self.curvature_1pm = curvature_1pm

    def pose_at(self, x0, y0, th0, s):
        k = self.curvature_1pm
        if k == 0.0:
            return x0 + s * math.cos(th0), y0 + s * math.sin(th0), th0
        th = th0 + k * s
        return x0 + (math.sin(th) - math.sin(th0)) / k, y0 - (math.cos(th) - math.cos(th0)) / k, th


def line(length_m):
    return Segment(length_m, 0.0)


def arc(radius_m, angle_rad):
    return Segment(radius_m * abs(angle_rad), math.copysign(1.0 / radius_m, angle_rad))


class SegmentPath:
    """Segments joined end to end from a start pose."""

    def __init__(self, segments, x_m=0.0, y_m=0.0, theta_rad=0.0):
        if not segments:
            raise ValueError('a path needs at least one segment')
        self.segments = list(segments)
        self.starts = []  # (s_start, x, y, theta) of each segment
        s, x, y, th = 0.0, x_m, y_m, theta_rad
        for seg in self.segments:
            self.starts.append((s, x, y, th))
            x, y, th = seg.pose_at(x, y, th, seg.length_m)
            s += seg.length_m
        self.length_m = s
        self._s_starts = [st[0] for st in self.starts]

    def locate(self, s):
        s = min(max(s, 0.0), self.length_m)
        i = max(0, bisect.bisect_right(self._s_starts, s) - 1)
        return i, s - self._s_starts[i]

    def pose_at(self, s):
        i, ds = self.locate(s)
        _, x, y, th = self.starts[i]
        return self.segments[i].pose_at(x, y, th, ds)

    def curvature_at(self, s):
        return self.segments[self.locate(s)[0]].curvature_1pm


class TrapezoidSpeed:
    """s(t) that accelerates at `accel` to `speed`, cruises, and brakes to a
    stop at `length`: the reference never jumps in speed."""

    def __init__(self, length_m, speed_mps, accel_mps2, start_time_s=0.0):
        self.length_m, self.start_time_s = length_m, start_time_s
        ramp_len = speed_mps ** 2 / accel_mps2
        if ramp_len > length_m:  # too short to reach the speed: triangle
            speed_mps = math.sqrt(length_m * accel_mps2)
            ramp_len = length_m
        self.speed, self.accel = speed_mps, accel_mps2
        self.t_ramp = speed_mps / accel_mps2
        self.t_cruise = (length_m - ramp_len) / speed_mps
        self.duration_s = 2.0 * self.t_ramp + self.t_cruise

    def at(self, t):
        """(s, ds/dt) at time t."""
        t -= self.start_time_s
        a, vmax, tr, tc = self.accel, self.speed, self.t_ramp, self.t_cruise
        if t <= 0.0:
            return 0.0, 0.0
        if t < tr:
            return 0.5 * a * t * t, a * t
        if t < tr + tc:
            return 0.5 * a * tr * tr + vmax * (t - tr), vmax
        if t < self.duration_s:
            tb = self.duration_s - t
            return self.length_m - 0.5 * a * tb * tb, a * tb
        return self.length_m, 0.0


class PathReference:
    """Position mode: where the robot should be at time t."""

    mode = 'position'

    def __init__(self, path, speed):
        self.path, self.speed = path, speed
        self.end_time_s = speed.start_time_s + speed.duration_s

    def at(self, t):
        """(x, y, theta, v, w) of the reference at time t."""
        s, v = self.speed.at(t)
        x, y, th = self.path.pose_at(s)
        return x, y, th, v, self.path.curvature_at(s) * v


class PiecewiseLinear:
    """y(t) through the points [(t, y), ...], held constant outside them."""

    def __init__(self, points):
        self.t = [float(p[0]) for p in points]
        self.y = [float(p[1]) for p in points]

    def __call__(self, t):
        ts = self.t
        if t <= ts[0]:
            return self.y[0]
        if t >= ts[-1]:
            return self.y[-1]
        i = bisect.bisect_right(ts, t) - 1
        u = (t - ts[i]) / (ts[i + 1] - ts[i])
        return self.y[i] + u * (self.y[i + 1] - self.y[i])


class VelocityProfileReference:
    """Velocity mode: (v, w) profiles; the pose they imply, integrated
    exactly, serves as the position reference for metrics and plots."""

    mode = 'velocity'

    def __init__(self, v_points, w_points, x_m=0.0, y_m=0.0, theta_rad=0.0, step_s=0.001):
        self.v, self.w = PiecewiseLinear(v_points), PiecewiseLinear(w_points)
        self.end_time_s = max(self.v.t[-1], self.w.t[-1])
        self._step = step_s
        n = int(math.ceil(self.end_time_s / step_s)) + 2
        poses = np.empty((n, 3))
        x, y, th = x_m, y_m, theta_rad
        for k in range(n):
            poses[k] = (x, y, th)
            t = k * step_s
            v = 0.5 * (self.v(t) + self.v(t + step_s))
            w = 0.5 * (self.w(t) + self.w(t + step_s))
            half = 0.5 * w * step_s
            chord = chord_factor(half)
            x += v * step_s * chord * math.cos(th + half)
            y += v * step_s * chord * math.sin(th + half)
            th += w * step_s
        self._poses = poses

    def at(self, t):
        k = min(max(t / self._step, 0.0), len(self._poses) - 1.000001)
        i = int(k)
        u = k - i
        p0, p1 = self._poses[i], self._poses[i + 1]
        return (p0[0] + u * (p1[0] - p0[0]), p0[1] + u * (p1[1] - p0[1]),
                p0[2] + u * (p1[2] - p0[2]), self.v(t), self.w(t))


class SampledReference:
    """A reference as arrays over time: what a nav_msgs/Path carries.

    Interpolates in time for the position error, and finds the nearest path
    point (with the tangent there, interpolated) for contour errors.
    """

    def __init__(self, t, x, y, theta, v=None, w=None):
        self.t = np.asarray(t, dtype=float)
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.theta = np.unwrap(np.asarray(theta, dtype=float))
        if self.t.size < 2:
            raise ValueError('a sampled reference needs at least two poses')
        if np.any(np.diff(self.t) <= 0.0):
            raise ValueError('reference times must increase strictly')
        if v is None or w is None:
            # Central differences of the signed distance and the heading.
            step = np.hypot(np.diff(self.x), np.diff(self.y))
            fwd = np.cos(self.theta[:-1]) * np.diff(self.x) + np.sin(self.theta[:-1]) * np.diff(self.y)
            s = np.concatenate([[0.0], np.cumsum(np.where(fwd < 0.0, -step, step))])
            v = np.gradient(s, self.t)
            w = np.gradient(self.theta, self.t)
        self.v = np.asarray(v, dtype=float)
        self.w = np.asarray(w, dtype=float)
        self._points = {}   # spacing -> path_points(spacing): metrics and plots ask again
        self._grids = {}    # spacing -> PathGrid of those points

    @classmethod
    def from_reference(cls, reference, step_s=0.05, end_time_s=None):
        end = reference.end_time_s if end_time_s is None else end_time_s
        times = np.arange(0.0, end + 0.5 * step_s, step_s)
        rows = np.array([reference.at(t) for t in times])
        return cls(times, rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4])

    @property
    def end_time_s(self):
        return float(self.t[-1])

    def at_times(self, times):
        """(x, y, theta, v, w) arrays interpolated at `times` (held past the ends)."""
        times = np.asarray(times, dtype=float)
        return tuple(np.interp(times, self.t, arr) for arr in
                     (self.x, self.y, self.theta, self.v, self.w))

    def at(self, t):
        return tuple(float(a[0]) for a in self.at_times([t]))

    def path_points(self, spacing_m=0.01):
        """The path resampled by arc length: (x, y, theta, turn_sign) arrays,
        stationary stretches removed."""
        if spacing_m not in self._points:
            self._points[spacing_m] = self._resample(spacing_m)
        return self._points[spacing_m]

    def _resample(self, spacing_m):
        ds = np.hypot(np.diff(self.x), np.diff(self.y))
        keep = np.concatenate([[True], ds > 1e-9])
        x, y, th = self.x[keep], self.y[keep], self.theta[keep]
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
        if s[-1] <= 0.0:
            return x[:1], y[:1], th[:1], np.zeros(1)
        grid = np.linspace(0.0, s[-1], max(2, int(math.ceil(s[-1] / spacing_m)) + 1))
        gx, gy, gth = (np.interp(grid, s, a) for a in (x, y, th))
        curvature = np.gradient(gth, grid)
        # Sign of the most recent turn at each point (0 before any turn).
        sign = np.where(np.abs(curvature) > 0.05, np.sign(curvature), 0.0)
        idx = np.where(sign != 0.0, np.arange(sign.size), -1)
        idx = np.maximum.accumulate(idx)
        turn_sign = np.where(idx >= 0, sign[np.maximum(idx, 0)], 0.0)
        return gx, gy, gth, turn_sign

    def nearest(self, px, py, spacing_m=0.01):
        """For each point: (distance, signed lateral offset (left +), path
        tangent angle, most recent turn sign) of the nearest path point."""
        if spacing_m not in self._grids:
            self._grids[spacing_m] = PathGrid(*self.path_points(spacing_m))
        return self._grids[spacing_m].nearest(px, py)

    def first_turn_time_s(self):
        """When the reference first curves (None for a straight path)."""
        moving = np.abs(self.v) > 1e-6
        curving = moving & (np.abs(self.w) > 0.05 * np.maximum(np.abs(self.v), 1e-6))
        if not curving.any():
            return None
        return float(self.t[np.argmax(curving)])


def wrap_array(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi
