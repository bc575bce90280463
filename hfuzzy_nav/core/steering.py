"""Posture error (eq 24) and the fuzzy steering FS (eqs 25-26, Table 2):
where the reference is, seen from the robot, to desired (v_d, w_d)."""
import math

from hfuzzy_nav.core.dead_reckoning import wrap_angle


def posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad):
    """(e_x, e_y, e_theta): the reference pose in the robot's frame, eq 24."""
    dx, dy = ref_x_m - x_m, ref_y_m - y_m
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(ref_theta_rad - theta_rad)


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
        self._nominal = system.evaluate(0.0, lookahead_m) if feedforward else (0.0, 0.0)

    def set_reference(self, sampled):
        """Not needed: the FS sees only the reference point."""

    def command(self, x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad,
                ref_v_mps=0.0, ref_w_radps=0.0):
        """(v_d, w_d) for the robot at (x, y, theta) and the reference pose."""
        if self.lookahead_m:
            ref_x_m += self.lookahead_m * math.cos(ref_theta_rad)
            ref_y_m += self.lookahead_m * math.sin(ref_theta_rad)
        e_x, e_y, _ = posture_error(x_m, y_m, theta_rad, ref_x_m, ref_y_m, ref_theta_rad)
        d_e, phi = math.hypot(e_x, e_y), math.atan2(e_y, e_x)
        v_d, w_d = self.system.evaluate(phi, d_e)
        if self.feedforward:
            v_d += ref_v_mps - self._nominal[0]
            w_d += ref_w_radps - self._nominal[1]
        return v_d, w_d
