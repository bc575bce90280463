"""The PFLC and PFAC (eqs 27-28, Table 1): desired and measured velocity to
a drive signal, and the mixing of the two signals into wheel voltages."""
import math


class VelocityLoop:
    """u(k) = K i_d(k) + C f(r(k), theta(k)) [+ integral, enhanced preset].

    The error e and its change De are divided by their scales E and D
    (the paper gives none; without them r mixes units), then
    r = hypot(e/E, De/D) and theta = atan2(De/D, e/E), four-quadrant as
    Table 1's equal PB and NB rows require.
    """

    def __init__(self, system, feedforward_gain, output_scale_V, error_scale,
                 error_change_scale, integral_gain=0.0, sample_time_s=0.01,
                 integral_limit_V=math.inf):
        self.system = system
        self.k, self.c = feedforward_gain, output_scale_V
        self.inv_e, self.inv_de = 1.0 / error_scale, 1.0 / error_change_scale
        self.ki = integral_gain
        self.ts = sample_time_s
        self.integral_limit_V = integral_limit_V   # a bounded state: no windup past the supply
        self.reset()

    def reset(self):
        self.prev_error = None
        self.integral_V = 0.0

    def memory(self):
        return (self.prev_error, self.integral_V)

    def restore(self, memory):
        self.prev_error, self.integral_V = memory

    def step(self, desired, measured, dt_s=None):
        """Drive signal in volts (before mixing and saturation). dt_s, the
        measured interval since the last step (sample_time_s when None),
        rescales De to a change per sample_time_s and weights the integral."""
        e = desired - measured
        de = 0.0 if self.prev_error is None else e - self.prev_error
        dt = self.ts if dt_s is None else dt_s
        if dt != self.ts and dt > 0.0:
            de *= self.ts / dt
        self.prev_error = e
        en, den = e * self.inv_e, de * self.inv_de
        f = self.system.evaluate(math.atan2(den, en), math.hypot(en, den))[0]
        if self.ki:
            lim = self.integral_limit_V
            i = self.integral_V + self.ki * e * dt
            self.integral_V = -lim if i < -lim else lim if i > lim else i
        return self.k * desired + self.c * f + self.integral_V

    def unwind(self, excess_V):
        """Anti-windup: take back integral that pushed the output past saturation."""
        if self.ki and excess_V:
            if excess_V * self.integral_V > 0.0:
                self.integral_V -= math.copysign(min(abs(excess_V), abs(self.integral_V)),
                                                 self.integral_V)


class VelocityController:
    """PFLC + PFAC + mixing: (v_d, w_d, v, w) to saturated (left_V, right_V).

    Mixing is u_l = u_v - u_w, u_r = u_v + u_w (the paper does not print it).
    Saturation clips each wheel to the supply; the integral parts are
    unwound by the amount clipped, so they do not wind up at the limit.
    """

    def __init__(self, linear, angular, supply_V):
        self.linear, self.angular = linear, angular
        self.supply_V = supply_V
        self.saturated = False
        self.resets = 0      # non-finite internal states met (each reset the loops)
        for loop in (linear, angular):
            loop.integral_limit_V = supply_V

    def reset(self):
        self.linear.reset()
        self.angular.reset()

    def memory(self):
        return (self.linear.memory(), self.angular.memory())

    def restore(self, memory):
        self.linear.restore(memory[0])
        self.angular.restore(memory[1])

    def step(self, v_d, w_d, v, w, dt_s=None):
        u_v = self.linear.step(v_d, v, dt_s)
        u_w = self.angular.step(w_d, w, dt_s)
        left, right = u_v - u_w, u_v + u_w
        if not (math.isfinite(left) and math.isfinite(right)):
            # Inputs are bounded upstream; should the state still overflow, start again at 0 V.
            self.reset()
            self.resets += 1
            self.saturated = False
            return 0.0, 0.0
        s = self.supply_V
        left_c = -s if left < -s else s if left > s else left
        right_c = -s if right < -s else s if right > s else right
        self.saturated = left_c != left or right_c != right
        if self.saturated:
            ex_l, ex_r = left - left_c, right - right_c
            self.linear.unwind(0.5 * (ex_l + ex_r))
            self.angular.unwind(0.5 * (ex_r - ex_l))
        return left_c, right_c
