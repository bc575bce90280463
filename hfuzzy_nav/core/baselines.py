"""Classic controllers a roboticist would pick instead, on the same
interfaces as the fuzzy ones: two steering laws and PI wheel-velocity loops."""
import math

import numpy as np

from hfuzzy_nav.core.steering import posture_error


class KanayamaSteering:
    """Kanayama, Kimura, Miyazaki & Noguchi (1990) tracking law:
    v = v_r cos e_theta + K_x e_x,  w = w_r + v_r (K_y e_y + K_theta sin e_theta)."""

    def __init__(self, k_x_per_s, k_y_per_m2, k_theta_per_m):
        self.kx, self.ky, self.kth = k_x_per_s, k_y_per_m2, k_theta_per_m

    def set_reference(self, sampled):
        """Not needed: the law uses only the reference point."""

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad,
                ref_v_mps=0.0, ref_w_radps=0.0):
        e_x, e_y, e_th = posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad)
        v = ref_v_mps * math.cos(e_th) + self.kx * e_x
        w = ref_w_radps + ref_v_mps * (self.ky * e_y + self.kth * math.sin(e_th))
        return v, w


class PurePursuitSteering:
    """Regulated pure pursuit in the manner of Nav2's RPP: a lookahead that
    grows with speed, the speed cut on tight curvature, and (so it keeps to
    a timed reference) the speed of the reference plus a correction of the
    along-track error."""

    def __init__(self, lookahead_time_s, min_lookahead_m, max_lookahead_m, regulated_min_radius_m,
                 along_track_gain_per_s, max_speed_mps):
        self.lookahead_time_s = lookahead_time_s
        self.min_lookahead_m, self.max_lookahead_m = min_lookahead_m, max_lookahead_m
        self.min_radius_m = regulated_min_radius_m
        self.k_s = along_track_gain_per_s
        self.max_speed = max_speed_mps
        self.px = self.py = self.s = None
        self._last = 0

    def set_reference(self, sampled):
        self.spacing_m = 0.02
        gx, gy, _, _ = sampled.path_points(self.spacing_m)
        self.px, self.py = gx.tolist(), gy.tolist()
        self.s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(gx), np.diff(gy)))]).tolist()
        self._last = 0

    SEARCH_M = 1.0  # how far ahead of the last nearest point to look

    def _nearest_index(self, x, y):
        """Nearest path point within SEARCH_M ahead of the last one: the path is
        followed in order, and a path that crosses or closes on itself (figure
        eight, square) must not make the robot skip a lap."""
        px, py = self.px, self.py
        best, best_d = self._last, math.inf
        end = min(len(px), self._last + int(self.SEARCH_M / self.spacing_m) + 1)
        for i in range(self._last, end):
            d = (px[i] - x) ** 2 + (py[i] - y) ** 2
            if d < best_d:
                best, best_d = i, d
        self._last = best
        return best

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad,
                ref_v_mps=0.0, ref_w_radps=0.0):
        if self.px is None:
            raise RuntimeError('pure pursuit needs set_reference() with the path first')
        e_x, _, _ = posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad)
        speed = min(self.max_speed, max(0.0, ref_v_mps + self.k_s * e_x))
        lookahead = min(self.max_lookahead_m,
                        max(self.min_lookahead_m, abs(speed) * self.lookahead_time_s))
        i = self._nearest_index(x_m, y_m)
        target = self.s[i] + lookahead
        j = i
        while j + 1 < len(self.s) and self.s[j] < target:
            j += 1
        gx, gy = self.px[j], self.py[j]
        c, s = math.cos(theta_rad), math.sin(theta_rad)
        lx = c * (gx - x_m) + s * (gy - y_m)
        ly = -s * (gx - x_m) + c * (gy - y_m)
        dist2 = lx * lx + ly * ly
        if dist2 < 1e-9:
            return 0.0, 0.0
        curvature = 2.0 * ly / dist2
        if abs(curvature) > 1e-9 and 1.0 / abs(curvature) < self.min_radius_m:
            speed *= (1.0 / abs(curvature)) / self.min_radius_m  # curvature-regulated speed
        return speed, speed * curvature


class PIWheelController:
    """One PI loop per wheel over the wheel speeds that (v_d, w_d) ask for,
    with a back-EMF feed-forward and anti-windup; same interface as the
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
        dt = self.ts if dt_s is None else dt_s
        r, b = self.r, self.b
        wanted = ((v_d - b * w_d) / r, (v_d + b * w_d) / r)
        measured = ((v - b * w) / r, (v + b * w) / r)
        out = []
        s = self.supply_V
        self.saturated = False
        for k in range(2):
            e = wanted[k] - measured[k]
            integral = self.integral_V[k] + self.ki * e * dt
            u = self.kff * wanted[k] + self.kp * e + integral
            clipped = -s if u < -s else s if u > s else u
            if clipped != u:
                self.saturated = True
                integral -= u - clipped  # anti-windup: keep only what fits
            self.integral_V[k] = -s if integral < -s else s if integral > s else integral
            out.append(clipped)
        if not (math.isfinite(out[0]) and math.isfinite(out[1])):
            # Inputs are bounded upstream; should the state still overflow, start again at 0 V.
            self.reset()
            self.resets += 1
            self.saturated = False
            return 0.0, 0.0
        return out[0], out[1]
