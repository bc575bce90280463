"""Posture error (eq 24) and the fuzzy steering FS (eqs 25-26, Table 2):
where the reference is, seen from the robot, to desired (v_d, w_d)."""
import math

from hfuzzy_nav.core.dead_reckoning import wrap_angle
from hfuzzy_nav.core.formula import formula, hypot
from hfuzzy_nav.core.fuzzy import fuzzy_evaluate


@formula
def posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad):
    """Eq 24: (e_x, e_y, e_theta), the reference pose in the robot's frame."""
    dx, dy = ref_x_m - x_m, ref_y_m - y_m
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(ref_theta_rad - theta_rad)


@formula(inline=False)
def fuzzy_steering_command(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps,
                           ref_w_radps, lookahead_m, feedforward, nominal_v_mps, nominal_w_radps,
                           rows, columns, centres, product, mu_r, mu_c, out):
    """Eqs 25-26: (v_d, w_d) = FS(phi, d_e), d_e and phi the distance and
    bearing of the reference point (moved lookahead_m ahead along the reference
    heading) in the robot's frame; with feedforward, plus (v_r, w_r) minus the
    FS's nominal output on the reference. The FS (two outputs) as
    fuzzy_evaluate takes it."""
    if lookahead_m != 0.0:
        ref_x_m += lookahead_m * math.cos(ref_theta_rad)
        ref_y_m += lookahead_m * math.sin(ref_theta_rad)
    e_x, e_y, _ = posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad)
    fuzzy_evaluate(math.atan2(e_y, e_x), hypot(e_x, e_y), rows, columns, centres, 2, product,
                   mu_r, mu_c, out)
    v_d, w_d = out[0], out[1]
    if feedforward:
        v_d += ref_v_mps - nominal_v_mps
        w_d += ref_w_radps - nominal_w_radps
    return v_d, w_d


class FuzzySteering:
    """The FS, optionally with the `enhanced` preset's additions.

    lookahead_m > 0 steers towards a point that far ahead of the reference
    point along the reference heading, so the bearing stays defined when the
    robot is on the reference. With feedforward on, the reference's own
    (v_r, w_r) are added and the FS's output for a robot exactly on the
    reference, FS(lookahead_m, 0), is subtracted: on the reference the
    command is (v_r, w_r), and the FS only corrects errors.
    """

    def __init__(self, system, lookahead_m=0.0, feedforward=False):
        self.system = system
        self.lookahead_m = lookahead_m
        self.feedforward = feedforward
        self.nominal = system.evaluate(0.0, lookahead_m) if feedforward else (0.0, 0.0)
        self._out = [0.0] * system.n_out
        self._rows, self._columns, self._centres, _, self._product = system.arguments
        self._mu_r = [0.0] * len(system.rows.abc)
        self._mu_c = [0.0] * len(system.columns.abc)

    def set_reference(self, sampled):
        """Not needed: the FS sees only the reference point."""

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad,
                ref_v_mps=0.0, ref_w_radps=0.0):
        """(v_d, w_d) for the robot at (x, y, theta) and the reference pose."""
        return fuzzy_steering_command(
            x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad, ref_v_mps, ref_w_radps,
            self.lookahead_m, self.feedforward, self.nominal[0], self.nominal[1],
            self._rows, self._columns, self._centres, self._product, self._mu_r, self._mu_c,
            self._out)
