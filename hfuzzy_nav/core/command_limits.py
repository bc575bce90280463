"""Speed and acceleration limits on body velocity commands, like
diff_drive_controller's SpeedLimiter: every command is clamped to |v|, |w|
and then moved from the previous command by at most the acceleration
limits times the interval. No ROS."""
import math


def _clamp(value, limit):
    return -limit if value < -limit else limit if value > limit else value


class CommandLimiter:
    def __init__(self, max_speed_mps, max_rate_radps, max_accel_mps2, max_angular_accel_radps2):
        self.max_v, self.max_w = max_speed_mps, max_rate_radps
        self.max_a, self.max_alpha = max_accel_mps2, max_angular_accel_radps2
        self.last = (0.0, 0.0)
        self.limited = False     # whether the last command was changed

    def reset(self, v_mps=0.0, w_radps=0.0):
        """Start from this (measured) velocity: the next command ramps from it."""
        self.last = (_clamp(v_mps, self.max_v), _clamp(w_radps, self.max_w))

    def limit(self, v_mps, w_radps, dt_s):
        """(v, w) within the limits, at most max_accel * dt_s from the last command.
        Non-finite inputs raise ValueError; dt_s is bounded to [0, 1] s."""
        if not (math.isfinite(v_mps) and math.isfinite(w_radps)):
            raise ValueError('command not finite')
        dt = min(max(dt_s, 0.0), 1.0) if math.isfinite(dt_s) else 0.0
        v, w = _clamp(v_mps, self.max_v), _clamp(w_radps, self.max_w)
        v = self.last[0] + _clamp(v - self.last[0], self.max_a * dt)
        w = self.last[1] + _clamp(w - self.last[1], self.max_alpha * dt)
        self.limited = (v, w) != (v_mps, w_radps)
        self.last = (v, w)
        return v, w
