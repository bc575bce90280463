"""Classic controllers a roboticist would pick instead, on the same
interfaces as the fuzzy ones: two steering laws and PI wheel-velocity loops."""
import math

import numpy as np

from hfuzzy_nav.core.formula import formula
from hfuzzy_nav.core.steering import posture_error
from hfuzzy_nav.core.velocity_control import saturate


@formula(inline=False)
def kanayama_command(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps,
                     ref_w_radps, k_x_per_s, k_y_per_m2, k_theta_per_m):
    """Kanayama et al. (1990): v = v_r cos e_theta + K_x e_x,
    w = w_r + v_r (K_y e_y + K_theta sin e_theta), errors by eq 24."""
    e_x, e_y, e_th = posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad)
    v = ref_v_mps * math.cos(e_th) + k_x_per_s * e_x
    w = ref_w_radps + ref_v_mps * (k_y_per_m2 * e_y + k_theta_per_m * math.sin(e_th))
    return v, w


@formula
def nearest_path_index(px, py, n, x_m, y_m, start, search_points):
    """Index of the nearest of the path points start .. start + search_points - 1
    to (x, y) (the lowest on a tie): a path that crosses or closes on itself
    (figure eight, square) is followed in order, no lap skipped."""
    best, best_d = start, math.inf
    end = min(n, start + search_points)
    for i in range(start, end):
        d = (px[i] - x_m) ** 2 + (py[i] - y_m) ** 2
        if d < best_d:
            best, best_d = i, d
    return best


@formula(inline=False)
def pure_pursuit_command(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps,
                         lookahead_time_s, min_lookahead_m, max_lookahead_m, min_radius_m,
                         along_track_gain_per_s, max_speed_mps, px, py, s, n, last, search_points):
    """Regulated pure pursuit: speed = the reference's plus K_s e_x (in [0, max]),
    a lookahead of speed x time in [min, max] along the path points (px, py) at
    arc lengths s from the nearest one, curvature 2 l_y / l^2 of the lookahead
    point, the speed cut below min_radius_m. Returns (v, w, nearest index)."""
    e_x, _, _ = posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad)
    speed = min(max_speed_mps, max(0.0, ref_v_mps + along_track_gain_per_s * e_x))
    lookahead = min(max_lookahead_m, max(min_lookahead_m, abs(speed) * lookahead_time_s))
    i = nearest_path_index(px, py, n, x_m, y_m, last, search_points)
    target = s[i] + lookahead
    j = i
    while j + 1 < n and s[j] < target:
        j += 1
    c, sn = math.cos(theta_rad), math.sin(theta_rad)
    lx = c * (px[j] - x_m) + sn * (py[j] - y_m)
    ly = -sn * (px[j] - x_m) + c * (py[j] - y_m)
    dist2 = lx * lx + ly * ly
    if dist2 < 1e-9:
        return 0.0, 0.0, i
    curvature = 2.0 * ly / dist2
    if abs(curvature) > 1e-9 and 1.0 / abs(curvature) < min_radius_m:
        speed *= (1.0 / abs(curvature)) / min_radius_m  # curvature-regulated speed
    return speed, speed * curvature, i


@formula(inline=False)
def pi_wheel_voltages(v_d, w_d, v, w, dt_s, kp, ki, kff, wheel_radius_m, half_track_m, supply_V,
                      integral_V):
    """A PI loop per wheel over the wheel speeds (v_d, w_d) ask for, with a
    back-EMF feed-forward; the integral (integral_V = [left, right], updated in
    place) keeps only what fits the supply. Returns (left_V, right_V, saturated, reset)."""
    r, b = wheel_radius_m, half_track_m
    saturated = False
    left = right = 0.0
    for k in range(2):
        sign = -1.0 if k == 0 else 1.0
        wanted = (v_d + sign * b * w_d) / r
        e = wanted - (v + sign * b * w) / r
        integral = integral_V[k] + ki * e * dt_s
        u = kff * wanted + kp * e + integral
        clipped = saturate(u, supply_V)
        if clipped != u:
            saturated = True
            integral -= u - clipped  # anti-windup: keep only what fits
        integral_V[k] = saturate(integral, supply_V)
        if k == 0:
            left = clipped
        else:
            right = clipped
    if not (math.isfinite(left) and math.isfinite(right)):
        integral_V[0] = integral_V[1] = 0.0
        return 0.0, 0.0, False, True
    return left, right, saturated, False


class KanayamaSteering:
    """The Kanayama tracking law (kanayama_command) with its gains."""

    def __init__(self, k_x_per_s, k_y_per_m2, k_theta_per_m):
        self.kx, self.ky, self.kth = k_x_per_s, k_y_per_m2, k_theta_per_m

    def set_reference(self, sampled):
        """Not needed: the law uses only the reference point."""

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad,
                ref_v_mps=0.0, ref_w_radps=0.0):
        return kanayama_command(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps,
                                ref_w_radps, self.kx, self.ky, self.kth)


class PurePursuitSteering:
    """Regulated pure pursuit in the manner of Nav2's RPP (pure_pursuit_command):
    a lookahead that grows with speed, the speed cut on tight curvature, and (so
    it keeps to a timed reference) the speed of the reference plus a correction
    of the along-track error."""

    SPACING_M = 0.02   # path points this far apart
    SEARCH_M = 1.0     # how far ahead of the last nearest point to look

    def __init__(self, lookahead_time_s, min_lookahead_m, max_lookahead_m, regulated_min_radius_m,
                 along_track_gain_per_s, max_speed_mps):
        self.lookahead_time_s = lookahead_time_s
        self.min_lookahead_m, self.max_lookahead_m = min_lookahead_m, max_lookahead_m
        self.min_radius_m = regulated_min_radius_m
        self.k_s = along_track_gain_per_s
        self.max_speed = max_speed_mps
        self.search_points = int(self.SEARCH_M / self.SPACING_M) + 1
        self.px = self.py = self.s = None
        self._last = 0

    def set_reference(self, sampled):
        self.px, self.py, self.s = path_arrays(sampled, self.SPACING_M)
        self.px, self.py, self.s = self.px.tolist(), self.py.tolist(), self.s.tolist()
        self._last = 0

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad,
                ref_v_mps=0.0, ref_w_radps=0.0):
        if self.px is None:
            raise RuntimeError('pure pursuit needs set_reference() with the path first')
        v, w, self._last = pure_pursuit_command(
            x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps,
            self.lookahead_time_s, self.min_lookahead_m, self.max_lookahead_m, self.min_radius_m,
            self.k_s, self.max_speed, self.px, self.py, self.s, len(self.px), self._last,
            self.search_points)
        return v, w


def path_arrays(sampled, spacing_m):
    """(x, y, arc length) arrays of a SampledReference's path points spacing_m apart."""
    gx, gy, _, _ = sampled.path_points(spacing_m)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(gx), np.diff(gy)))])
    return gx, gy, s


class PIWheelController:
    """One PI loop per wheel (pi_wheel_voltages), same interface as the
    PFLC/PFAC pair: step(v_d, w_d, v, w) -> (left_V, right_V)."""

    def __init__(self, proportional_gain_V_per_radps, integral_gain_V_per_rad,
                 feedforward_gain_V_per_radps, wheel_radius_m, half_track_m, supply_V,
                 sample_time_s):
        self.kp, self.ki = proportional_gain_V_per_radps, integral_gain_V_per_rad
        self.kff = feedforward_gain_V_per_radps
        self.r, self.b = wheel_radius_m, half_track_m
        self.supply_V = supply_V
        self.ts = sample_time_s
        self.saturated = False
        self.resets = 0      # non-finite internal states met (each reset the loops)
        self.reset()

    def reset(self):
        self.integral_V = [0.0, 0.0]

    def memory(self):
        return tuple(self.integral_V)

    def restore(self, memory):
        self.integral_V = list(memory)

    def step(self, v_d, w_d, v, w, dt_s=None):
        left, right, self.saturated, reset = pi_wheel_voltages(
            v_d, w_d, v, w, self.ts if dt_s is None else dt_s, self.kp, self.ki, self.kff,
            self.r, self.b, self.supply_V, self.integral_V)
        self.resets += reset
        return left, right
