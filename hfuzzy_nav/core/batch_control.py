"""The hierarchy's controllers over N lanes at once (numpy, lanes in
lockstep): odometry, the steering laws and the velocity loops of a batch
of presets that share a structure and may differ in every value.

Each class mirrors its scalar original formula for formula (dead_reckoning,
fuzzy, steering, baselines, velocity_control), so a lane agrees with the
scalar run to rounding; test_batch_sim pins whole runs to 1e-6 m. Where
numba is there, the fuzzy systems' evaluation and dead reckoning run as
compiled loops over the lanes (core/batch_kernels.py), the same numbers.
"""
import math

import numpy as np

from hfuzzy_nav.core import batch_kernels as kernels

TWO_PI = 2.0 * math.pi


def wrap_angles(a):
    """dead_reckoning.wrap_angle over an array: into (-pi, pi]."""
    a = np.fmod(a + math.pi, TWO_PI)
    a = np.where(a <= 0.0, a + TWO_PI, a)
    return a - math.pi


SMALL_ANGLE_RAD = 0.05     # below it, the series below are exact to rounding (next term < 1e-17)
RESYNC_STEPS = 50          # rotated cos/sin are recomputed exactly this often


def small_angle_cos_sin(u):
    """(cos u, sin u): Taylor series where every |u| < SMALL_ANGLE_RAD (numpy's
    cos and sin cost ten times a multiply-add here), np.cos/np.sin otherwise."""
    if np.max(np.abs(u)) >= SMALL_ANGLE_RAD:
        return np.cos(u), np.sin(u)
    q = u * u
    c = 1.0 - q * (0.5 - q * (1.0 / 24.0 - q * (1.0 / 720.0 - q * (1.0 / 40320.0))))
    s = u * (1.0 - q * (1.0 / 6.0 - q * (1.0 / 120.0 - q * (1.0 / 5040.0))))
    return c, s


def chord_factor(half):
    """sin(half) / half (1 at 0): the chord of an arc over its length."""
    if np.max(np.abs(half)) >= SMALL_ANGLE_RAD:
        with np.errstate(divide='ignore', invalid='ignore'):
            return np.where(np.abs(half) > 1e-9, np.sin(half) / half, 1.0)
    q = half * half
    return 1.0 - q * (1.0 / 6.0 - q * (1.0 / 120.0 - q * (1.0 / 5040.0)))


def rotate(c, s, dc, ds):
    """cos and sin of (a + d) from those of a and d."""
    return c * dc - s * ds, s * dc + c * ds


def structure_key(preset):
    """What lanes of one batch must share: everything but the values."""
    def system(s):
        return (len(s.rows.abc), len(s.columns.abc), len(s.centres), s.inference,
                s.rows.is_partition and s.columns.is_partition)
    return (preset.steering_algorithm, preset.velocity_loop_type, preset.odometry_integration,
            preset.sample_time_s, system(preset.steering_system), system(preset.loop_system))


class BatchTerms:
    """A TermSet per lane, same number of terms: vertices as (terms, N) arrays."""

    def __init__(self, termsets):
        abc = np.array([ts.abc for ts in termsets], dtype=float)   # (N, T, 3)
        self.n = len(termsets)
        self.count = abc.shape[1]
        self.a, self.b, self.c = (np.ascontiguousarray(abc[:, :, k].T) for k in range(3))
        self.lo = np.array([ts.lo for ts in termsets])
        self.hi = np.array([ts.hi for ts in termsets])
        self.lanes = np.arange(self.n)
        self._flat = [arr.ravel() for arr in (self.a, self.b, self.c)]
        # Lanes that all share one term set (the usual case) take a cheaper path.
        self.shared = bool(np.all(abc == abc[:1]) and np.all(self.lo == self.lo[0])
                           and np.all(self.hi == self.hi[0]))
        if self.shared:
            self._a1, self._b1, self._c1 = abc[0, :, 0].copy(), abc[0, :, 1].copy(), abc[0, :, 2].copy()
            self._lo1, self._hi1 = float(self.lo[0]), float(self.hi[0])
            self._fall = self._c1[:-1] - self._b1[:-1]          # c - b of the lower term
            self._rise_next = self._b1[1:] - self._a1[1:]       # b - a of the upper term
            self._a_next = self._a1[1:].copy()
            self._clampable = bool(np.all(self._fall > 0.0) and np.all(self._rise_next > 0.0))
            self._b_next = self._b1[1:].copy()
            self._ruspini = self._clampable and bool(np.all(self._c1[:-1] == self._b1[1:])
                                                     and np.all(self._a1[1:] == self._b1[:-1]))

    def adjacent(self, x):
        """TermSet.adjacent_memberships per lane: (i, mu of term i, mu of term i+1)."""
        if self.shared:
            return self._adjacent_shared(x)
        x = np.minimum(np.maximum(x, self.lo), self.hi)
        i = np.zeros(self.n, dtype=np.intp)
        for t in range(self.count):
            i += self.b[t] <= x                 # searchsorted(b, x, 'right')
        i -= 1
        np.clip(i, 0, self.count - 2, out=i)
        at = i * self.n + self.lanes
        a, b, c = self._flat
        b_lo, c_lo = b.take(at), c.take(at)
        a_hi, b_hi = a.take(at + self.n), b.take(at + self.n)
        with np.errstate(divide='ignore', invalid='ignore'):
            mu_lo = np.where(x < c_lo, (c_lo - x) / (c_lo - b_lo), 0.0)
            mu_hi = np.where(x > a_hi, (x - a_hi) / (b_hi - a_hi), 0.0)
        mu_lo = np.where(x < b_lo, 1.0, mu_lo)
        mu_hi = np.where(x > b_hi, 1.0, mu_hi)
        return i, mu_lo, mu_hi

    def _adjacent_shared(self, x):
        """adjacent() for one term set: the same values, fewer operations. With
        every falling and rising side of nonzero width, the where()s of the
        scalar formulas are clamps of the ratio to [0, 1]."""
        x = np.maximum(x, self._lo1)
        np.minimum(x, self._hi1, out=x)
        i = (self._b1[:, None] <= x).sum(axis=0)      # searchsorted(b, x, 'right')
        i -= 1
        np.clip(i, 0, self.count - 2, out=i)
        if not self._clampable:
            b_lo, c_lo = self._b1.take(i), self._c1.take(i)
            a_hi, b_hi = self._a1.take(i + 1), self._b1.take(i + 1)
            with np.errstate(divide='ignore', invalid='ignore'):
                mu_lo = np.where(x < c_lo, (c_lo - x) / (c_lo - b_lo), 0.0)
                mu_hi = np.where(x > a_hi, (x - a_hi) / (b_hi - a_hi), 0.0)
            return i, np.where(x < b_lo, 1.0, mu_lo), np.where(x > b_hi, 1.0, mu_hi)
        if self._ruspini:
            # Each term's feet at its neighbours' vertices: c_i = b_i+1, a_i+1 = b_i, so the
            # widths are b_i+1 - b_i, the same numbers the scalar subtracts.
            b_lo, b_hi = self._b1.take(i), self._b_next.take(i)
            width = np.subtract(b_hi, b_lo)
            mu_lo = np.subtract(b_hi, x, out=b_hi)
            np.divide(mu_lo, width, out=mu_lo)
            mu_hi = np.subtract(x, b_lo, out=b_lo)
            np.divide(mu_hi, width, out=mu_hi)
            np.maximum(mu_lo, 0.0, out=mu_lo)
            np.minimum(mu_lo, 1.0, out=mu_lo)
            np.maximum(mu_hi, 0.0, out=mu_hi)
            np.minimum(mu_hi, 1.0, out=mu_hi)
            return i, mu_lo, mu_hi
        mu_lo = self._c1.take(i)
        np.subtract(mu_lo, x, out=mu_lo)
        np.divide(mu_lo, self._fall.take(i), out=mu_lo)
        np.maximum(mu_lo, 0.0, out=mu_lo)
        np.minimum(mu_lo, 1.0, out=mu_lo)
        mu_hi = np.subtract(x, self._a_next.take(i))
        np.divide(mu_hi, self._rise_next.take(i), out=mu_hi)
        np.maximum(mu_hi, 0.0, out=mu_hi)
        np.minimum(mu_hi, 1.0, out=mu_hi)
        return i, mu_lo, mu_hi

    def all_memberships(self, x):
        """TermSet.memberships per lane: (terms, N)."""
        x = np.minimum(np.maximum(x, self.lo), self.hi)
        mu = np.empty((self.count, self.n))
        last = self.count - 1
        with np.errstate(divide='ignore', invalid='ignore'):
            for t in range(self.count):
                a, b, c = self.a[t], self.b[t], self.c[t]
                rise = 1.0 if t == 0 else np.where((x > a) & (b > a), (x - a) / (b - a), 0.0)
                fall = 1.0 if t == last else np.where((x < c) & (c > b), (c - x) / (c - b), 0.0)
                mu[t] = np.where(x < b, rise, np.where(x > b, fall, 1.0))
        return mu


class BatchFuzzySystem:
    """FuzzySystem.evaluate per lane, one system per lane of the same shape."""

    def __init__(self, systems):
        s0 = systems[0]
        self.rows = BatchTerms([s.rows for s in systems])
        self.columns = BatchTerms([s.columns for s in systems])
        self.product = s0.inference == 'product'
        self.partitions = all(s.rows.is_partition and s.columns.is_partition for s in systems)
        self.n = len(systems)
        self.ncols = self.columns.count
        cells = self.rows.count * self.ncols
        # grids[o]: (N * cells,) lane-major, so lane k's cell q sits at k * cells + q.
        self.grids = [np.array([np.asarray(s.centres[o], dtype=float).ravel() for s in systems]).ravel()
                      for o in range(len(s0.centres))]
        self.base = np.arange(self.n) * cells
        self.shared = (self.rows.shared and self.columns.shared
                       and all(np.all(g.reshape(self.n, cells) == g[:cells]) for g in self.grids))
        if self.shared:
            self.base = 0
            self.grids = [g[:cells].copy() for g in self.grids]
        self.centres = [np.array([np.asarray(s.centres[o], dtype=float) for s in systems])
                        for o in range(len(s0.centres))]      # (N, R, C) for the general path
        self._compiled = None
        if kernels.AVAILABLE and self.partitions:
            # The kernel's arrays: a column per lane, or one that all lanes share.
            def terms(t):
                m = 1 if t.shared else self.n
                return tuple(np.ascontiguousarray(arr[..., :m])
                             for arr in (t.lo, t.hi, t.a, t.b, t.c))

            def clampable(a, b, c):    # every falling and rising side of nonzero width
                return bool(np.all(c[:-1] - b[:-1] > 0.0) and np.all(b[1:] - a[1:] > 0.0))
            rows, cols = terms(self.rows), terms(self.columns)
            if clampable(*rows[2:]) and clampable(*cols[2:]):
                m = 1 if self.shared else self.n
                grids = np.stack(self.grids).reshape(len(self.grids), m, cells)
                self._compiled = (rows, cols, np.ascontiguousarray(grids))

    def _weight(self, mi, mj):
        return mi * mj if self.product else np.minimum(mi, mj)

    def evaluate(self, row_values, column_values):
        """Crisp outputs, one array per output."""
        if not self.partitions:
            return self._evaluate_all(row_values, column_values)
        if self._compiled is not None:
            rows, cols, grids = self._compiled
            out = np.empty((grids.shape[0], self.n))
            return tuple(kernels.fuzzy_partitions(row_values, column_values, rows, cols, grids,
                                                   self.product, out))
        ir, r0, r1 = self.rows.adjacent(row_values)
        ic, c0, c1 = self.columns.adjacent(column_values)
        flat = ir * self.ncols
        flat += ic
        flat += self.base
        nums = den = None
        tmp = np.empty(self.n)
        # The scalar path's order: rows ascending, then columns ascending.
        for offset_r, mi in ((0, r0), (self.ncols, r1)):
            for offset_c, mj in ((0, c0), (1, c1)):
                w = mi * mj if self.product else np.minimum(mi, mj)
                index = flat + (offset_r + offset_c) if offset_r + offset_c else flat
                if nums is None:
                    nums = [w * grid.take(index) for grid in self.grids]
                    den = w.copy()
                    continue
                for num, grid in zip(nums, self.grids):
                    np.multiply(w, grid.take(index), out=tmp)
                    num += tmp
                den += w
        for num in nums:
            num /= den
        return tuple(nums)

    def _evaluate_all(self, row_values, column_values):
        mu_r = self.rows.all_memberships(row_values)
        mu_c = self.columns.all_memberships(column_values)
        nums = [np.zeros(self.n) for _ in self.centres]
        den = np.zeros(self.n)
        for i in range(mu_r.shape[0]):
            for j in range(mu_c.shape[0]):
                w = self._weight(mu_r[i], mu_c[j])
                for num, centres in zip(nums, self.centres):
                    num += w * centres[:, i, j]
                den += w
        return tuple(num / den for num in nums)


def lane_array(values):
    return np.array(values, dtype=float)


class BatchDeadReckoning:
    """DeadReckoning.update per lane (one integration per batch). Keeps
    cos and sin of the heading (cos_th, sin_th) for the steering, rotated
    by each step's turn and recomputed exactly every RESYNC_STEPS."""

    def __init__(self, wheel_radius_m, half_track_m, integration, x_m, y_m, theta_rad):
        self.r, self.b = lane_array(wheel_radius_m), lane_array(half_track_m)
        self.two_b = 2.0 * self.b
        self.exact = integration == 'exact_arc'
        self.x_m, self.y_m, self.theta_rad = lane_array(x_m), lane_array(y_m), lane_array(theta_rad)
        self.cos_th, self.sin_th = np.cos(self.theta_rad), np.sin(self.theta_rad)
        self.v_mps = np.zeros_like(self.r)
        self.w_radps = np.zeros_like(self.r)
        self._last = None
        self._steps = 0

    def update(self, left_rad, right_rad, dt_s):
        """(v, w) arrays; the first reading only sets the reference angles."""
        last, self._last = self._last, (left_rad, right_rad)
        if last is None:
            return self.v_mps, self.w_radps
        if kernels.AVAILABLE:
            self._steps += 1
            v, w = kernels.dead_reckoning(self, last, left_rad, right_rad, dt_s,
                                           self._steps % RESYNC_STEPS == 0)
            self.v_mps, self.w_radps = v, w
            return v, w
        lr = (left_rad - last[0]) / dt_s
        rr = (right_rad - last[1]) / dt_s
        v = self.r * (lr + rr) * 0.5
        w = self.r * (rr - lr) / self.two_b
        dth = w * dt_s
        c, s = self.cos_th, self.sin_th
        if self.exact:
            half = 0.5 * dth
            ds = v * dt_s * chord_factor(half)
            ch, sh = small_angle_cos_sin(half)
            c_mid, s_mid = rotate(c, s, ch, sh)
            self.x_m += ds * c_mid
            self.y_m += ds * s_mid
            c1, s1 = rotate(c_mid, s_mid, ch, sh)
        else:
            step = dt_s * v
            self.x_m += step * c
            self.y_m += step * s
            c1, s1 = rotate(c, s, *small_angle_cos_sin(dth))
        self.theta_rad = wrap_angles(self.theta_rad + dth)
        self._steps += 1
        if self._steps % RESYNC_STEPS == 0:
            c1, s1 = np.cos(self.theta_rad), np.sin(self.theta_rad)
        self.cos_th, self.sin_th = c1, s1
        self.v_mps, self.w_radps = v, w
        return v, w


class RefSample:
    """The reference of every lane at one control sample, with cos and sin
    of its heading (from the scenario's table: computed once per scenario)."""

    __slots__ = ('x', 'y', 'theta', 'v', 'w', 'cos', 'sin')

    def __init__(self, x, y, theta, v, w, cos, sin):
        self.x, self.y, self.theta, self.v, self.w, self.cos, self.sin = x, y, theta, v, w, cos, sin


def robot_frame(odom, rx, ry):
    """The point (rx, ry) in the robot's frame (eq 24's e_x, e_y)."""
    dx, dy = rx - odom.x_m, ry - odom.y_m
    c, s = odom.cos_th, odom.sin_th
    return c * dx + s * dy, c * dy - s * dx


class BatchFuzzySteering:
    """FuzzySteering per lane."""

    def __init__(self, presets):
        self.system = BatchFuzzySystem([p.steering_system for p in presets])
        self.lookahead_m = lane_array([p.lookahead_m for p in presets])
        self.has_lookahead = bool(np.any(self.lookahead_m))
        self.feedforward = np.array([bool(p.steering_feedforward) for p in presets])
        nominal = [p.steering_system.evaluate(0.0, p.lookahead_m) if p.steering_feedforward
                   else (0.0, 0.0) for p in presets]
        self.nominal_v = lane_array([n[0] for n in nominal])
        self.nominal_w = lane_array([n[1] for n in nominal])
        self.any_feedforward = bool(self.feedforward.any())

    def command(self, odom, ref):
        rx, ry = ref.x, ref.y
        if self.has_lookahead:
            rx = rx + self.lookahead_m * ref.cos
            ry = ry + self.lookahead_m * ref.sin
        e_x, e_y = robot_frame(odom, rx, ry)
        d_e = np.sqrt(e_x * e_x + e_y * e_y)
        v, w = self.system.evaluate(np.arctan2(e_y, e_x), d_e)
        if self.any_feedforward:
            v = np.where(self.feedforward, v + (ref.v - self.nominal_v), v)
            w = np.where(self.feedforward, w + (ref.w - self.nominal_w), w)
        return v, w


class BatchKanayamaSteering:
    def __init__(self, presets):
        g = [p.baselines['kanayama'] for p in presets]
        self.kx = lane_array([k['k_x_per_s'] for k in g])
        self.ky = lane_array([k['k_y_per_m2'] for k in g])
        self.kth = lane_array([k['k_theta_per_m'] for k in g])

    def command(self, odom, ref):
        e_x, e_y = robot_frame(odom, ref.x, ref.y)
        # cos and sin of e_theta = theta_r - theta, by the difference formulas.
        c, s = odom.cos_th, odom.sin_th
        cos_e = ref.cos * c + ref.sin * s
        sin_e = ref.sin * c - ref.cos * s
        return (ref.v * cos_e + self.kx * e_x,
                ref.w + ref.v * (self.ky * e_y + self.kth * sin_e))


class BatchPurePursuit:
    """PurePursuitSteering per lane; lanes of one path share its arrays.

    `paths` is one SampledReference per lane (lanes of a scenario share the object)."""

    SPACING_M = 0.02
    SEARCH_M = 1.0

    def __init__(self, presets, paths):
        g = [p.baselines['pure_pursuit'] for p in presets]
        self.la_time = lane_array([k['lookahead_time_s'] for k in g])
        self.la_min = lane_array([k['min_lookahead_m'] for k in g])
        self.la_max = lane_array([k['max_lookahead_m'] for k in g])
        self.min_radius = lane_array([k['regulated_min_radius_m'] for k in g])
        self.k_s = lane_array([k['along_track_gain_per_s'] for k in g])
        self.max_speed = lane_array([k['max_speed_mps'] for k in g])
        n = len(presets)
        self.window = int(self.SEARCH_M / self.SPACING_M) + 1
        groups = {}
        for lane, ref in enumerate(paths):
            groups.setdefault(id(ref), (ref, []))[1].append(lane)
        self.groups = []
        for ref, lanes in groups.values():
            gx, gy, _, _ = ref.path_points(self.SPACING_M)
            s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(gx), np.diff(gy)))])
            self.groups.append((np.array(lanes), gx, gy, s))
        self.last = np.zeros(n, dtype=np.intp)
        self.steps = np.arange(self.window)

    def command(self, odom, ref):
        x, y = odom.x_m, odom.y_m
        e_x, _ = robot_frame(odom, ref.x, ref.y)
        speed = np.minimum(self.max_speed, np.maximum(0.0, ref.v + self.k_s * e_x))
        lookahead = np.minimum(self.la_max, np.maximum(self.la_min, np.abs(speed) * self.la_time))
        gx_t = np.empty_like(x)
        gy_t = np.empty_like(x)
        for lanes, gx, gy, s in self.groups:
            size = gx.size
            last = self.last[lanes]
            idx = last[:, None] + self.steps[None, :]
            inside = idx < size
            idx = np.minimum(idx, size - 1)
            d = (gx[idx] - x[lanes, None]) ** 2 + (gy[idx] - y[lanes, None]) ** 2
            d[~inside] = np.inf
            best = idx[np.arange(lanes.size), np.argmin(d, axis=1)]
            self.last[lanes] = best
            j = np.minimum(np.maximum(np.searchsorted(s, s[best] + lookahead[lanes], 'left'), best),
                           size - 1)
            gx_t[lanes], gy_t[lanes] = gx[j], gy[j]
        c, s_ = odom.cos_th, odom.sin_th
        lx = c * (gx_t - x) + s_ * (gy_t - y)
        ly = -s_ * (gx_t - x) + c * (gy_t - y)
        dist2 = lx * lx + ly * ly
        with np.errstate(divide='ignore', invalid='ignore'):
            curvature = 2.0 * ly / dist2
            radius = 1.0 / np.abs(curvature)
            regulate = (np.abs(curvature) > 1e-9) & (radius < self.min_radius)
            speed = np.where(regulate, speed * (radius / self.min_radius), speed)
        close = dist2 < 1e-9
        return np.where(close, 0.0, speed), np.where(close, 0.0, speed * curvature)


def make_batch_steering(presets, paths):
    algorithm = presets[0].steering_algorithm
    if algorithm == 'kanayama':
        return BatchKanayamaSteering(presets)
    if algorithm == 'pure_pursuit':
        return BatchPurePursuit(presets, paths)
    return BatchFuzzySteering(presets)


class BatchVelocityLoop:
    """VelocityLoop.step per lane at the nominal sample time."""

    def __init__(self, system, loops, sample_time_s, integral_limit_V):
        self.system = system
        self.k = lane_array([lp['feedforward_gain'] for lp in loops])
        self.c = lane_array([lp['output_scale_V'] for lp in loops])
        self.inv_e = 1.0 / lane_array([lp['error_scale'] for lp in loops])
        self.inv_de = 1.0 / lane_array([lp['error_change_scale'] for lp in loops])
        self.ki = lane_array([lp['integral_gain'] for lp in loops])
        self.has_integral = bool(np.any(self.ki))
        self.ts = sample_time_s
        self.limit = integral_limit_V
        n = self.k.size
        self.prev_error = np.zeros(n)
        self.has_prev = np.zeros(n, dtype=bool)
        self.integral_V = np.zeros(n)

    def reset(self, mask):
        self.has_prev &= ~mask
        self.integral_V[mask] = 0.0

    def step(self, desired, measured):
        e = desired - measured
        de = np.where(self.has_prev, e - self.prev_error, 0.0)
        self.prev_error = e
        self.has_prev[:] = True
        en, den = e * self.inv_e, de * self.inv_de
        f = self.system.evaluate(np.arctan2(den, en), np.sqrt(en * en + den * den))[0]
        if self.has_integral:
            i = self.integral_V + self.ki * e * self.ts
            self.integral_V = np.minimum(np.maximum(i, -self.limit), self.limit)
        return self.k * desired + self.c * f + self.integral_V

    def unwind(self, excess_V):
        if self.has_integral:
            i = self.integral_V
            take = (self.ki != 0.0) & (excess_V != 0.0) & (excess_V * i > 0.0)
            cut = np.copysign(np.minimum(np.abs(excess_V), np.abs(i)), i)
            self.integral_V = np.where(take, i - cut, i)


class BatchVelocityController:
    """VelocityController (PFLC + PFAC + mixing + saturation) per lane."""

    def __init__(self, presets, supply_V):
        self.supply_V = lane_array(supply_V)
        system = BatchFuzzySystem([p.loop_system for p in presets])
        ts = presets[0].sample_time_s
        self.linear = BatchVelocityLoop(system, [p.loops['linear'] for p in presets], ts,
                                        self.supply_V)
        self.angular = BatchVelocityLoop(system, [p.loops['angular'] for p in presets], ts,
                                         self.supply_V)
        self.saturated = np.zeros(self.supply_V.size, dtype=bool)
        self.resets = np.zeros(self.supply_V.size, dtype=np.int64)

    def step(self, v_d, w_d, v, w):
        u_v = self.linear.step(v_d, v)
        u_w = self.angular.step(w_d, w)
        left, right = u_v - u_w, u_v + u_w
        bad = ~(np.isfinite(left) & np.isfinite(right))
        if bad.any():
            self.linear.reset(bad)
            self.angular.reset(bad)
            self.resets += bad
            left = np.where(bad, 0.0, left)
            right = np.where(bad, 0.0, right)
        s = self.supply_V
        left_c = np.minimum(np.maximum(left, -s), s)
        right_c = np.minimum(np.maximum(right, -s), s)
        self.saturated = (left_c != left) | (right_c != right)
        if self.saturated.any():
            ex_l, ex_r = left - left_c, right - right_c
            self.linear.unwind(0.5 * (ex_l + ex_r))
            self.angular.unwind(0.5 * (ex_r - ex_l))
        return left_c, right_c


class BatchPIWheelController:
    """PIWheelController per lane."""

    def __init__(self, presets, supply_V, wheel_radius_m, half_track_m):
        g = [p.baselines['pi'] for p in presets]
        self.kp = lane_array([k['proportional_gain_V_per_radps'] for k in g])
        self.ki = lane_array([k['integral_gain_V_per_rad'] for k in g])
        self.kff = lane_array([k['feedforward_gain_V_per_radps'] for k in g])
        self.r, self.b = lane_array(wheel_radius_m), lane_array(half_track_m)
        self.supply_V = lane_array(supply_V)
        self.ts = presets[0].sample_time_s
        self.integral_V = [np.zeros(self.r.size), np.zeros(self.r.size)]
        self.saturated = np.zeros(self.r.size, dtype=bool)
        self.resets = np.zeros(self.r.size, dtype=np.int64)

    def step(self, v_d, w_d, v, w):
        r, b, s, dt = self.r, self.b, self.supply_V, self.ts
        wanted = ((v_d - b * w_d) / r, (v_d + b * w_d) / r)
        measured = ((v - b * w) / r, (v + b * w) / r)
        out = []
        saturated = np.zeros(r.size, dtype=bool)
        for k in range(2):
            e = wanted[k] - measured[k]
            integral = self.integral_V[k] + self.ki * e * dt
            u = self.kff * wanted[k] + self.kp * e + integral
            clipped = np.minimum(np.maximum(u, -s), s)
            over = clipped != u
            saturated |= over
            integral = np.where(over, integral - (u - clipped), integral)
            self.integral_V[k] = np.minimum(np.maximum(integral, -s), s)
            out.append(clipped)
        bad = ~(np.isfinite(out[0]) & np.isfinite(out[1]))
        if bad.any():
            for k in range(2):
                self.integral_V[k] = np.where(bad, 0.0, self.integral_V[k])
                out[k] = np.where(bad, 0.0, out[k])
            self.resets += bad
            saturated &= ~bad
        self.saturated = saturated
        return out[0], out[1]


def make_batch_velocity_controller(presets, supply_V, wheel_radius_m, half_track_m):
    if presets[0].velocity_loop_type == 'pi':
        return BatchPIWheelController(presets, supply_V, wheel_radius_m, half_track_m)
    return BatchVelocityController(presets, supply_V)
