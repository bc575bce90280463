"""The PFLC and PFAC (eqs 27-28, Table 1): desired and measured velocity to
a drive signal, and the mixing of the two signals into wheel voltages."""
import math

from hfuzzy_nav.core.formula import formula, hypot
from hfuzzy_nav.core.fuzzy import fuzzy_evaluate


@formula
def velocity_loop_step(desired, measured, prev_error, has_prev, integral_V, dt_s, sample_time_s,
                       gains, integral_limit_V, rows, columns, centres, product, mu_r, mu_c,
                       out):
    """Eqs 27-28: u = K i_d + C f(r, theta) [+ integral], with e and De scaled by
    1/E and 1/D, r = hypot(e/E, De/D), theta = atan2(De/D, e/E); De rescaled to a
    change per sample_time_s when the interval dt_s differs. gains = [1/E, 1/D,
    K, C, K_i]; the loop's fuzzy system (one output) as fuzzy_evaluate takes it.
    Returns (u_V, error, integral_V)."""
    e = desired - measured
    de = e - prev_error if has_prev else 0.0
    if dt_s != sample_time_s and dt_s > 0.0:
        de *= sample_time_s / dt_s
    en, den = e * gains[0], de * gains[1]
    fuzzy_evaluate(math.atan2(den, en), hypot(en, den), rows, columns, centres, 1, product,
                   mu_r, mu_c, out)
    if gains[4] != 0.0:
        i = integral_V + gains[4] * e * dt_s
        integral_V = -integral_limit_V if i < -integral_limit_V else (
            integral_limit_V if i > integral_limit_V else i)
    return gains[2] * desired + gains[3] * out[0] + integral_V, e, integral_V


@formula
def unwind(integral_V, integral_gain, excess_V):
    """Anti-windup: the integral less what pushed the output excess_V past saturation."""
    if integral_gain != 0.0 and excess_V != 0.0 and excess_V * integral_V > 0.0:
        integral_V -= math.copysign(min(abs(excess_V), abs(integral_V)), integral_V)
    return integral_V


@formula
def saturate(volts, supply_V):
    """volts clipped to [-supply_V, supply_V]."""
    return -supply_V if volts < -supply_V else supply_V if volts > supply_V else volts


@formula
def mix_and_saturate(u_v, u_w, supply_V):
    """u_l = u_v - u_w, u_r = u_v + u_w (the paper does not print it), each clipped
    to the supply. Returns (left_V, right_V, left excess, right excess): what the
    clipping took off each wheel (not finite when the mix was not)."""
    left, right = u_v - u_w, u_v + u_w
    left_c, right_c = saturate(left, supply_V), saturate(right, supply_V)
    return left_c, right_c, left - left_c, right - right_c


@formula(inline=False)
def fuzzy_wheel_voltages(v_d, w_d, v, w, dt_s, sample_time_s, supply_V, state, linear, angular,
                         rows, columns, centres, product, mu_r, mu_c, out):
    """PFLC + PFAC + mixing: (v_d, w_d, v, w) to wheel voltages at the supply.
    state = [previous e_v, has one (1.0), integral_v, previous e_w, has one,
    integral_w], updated in place; linear, angular = [1/E, 1/D, K, C, K_i]; the
    loops' fuzzy system follows as fuzzy_evaluate takes it. The integrals are
    unwound by what saturation clipped; a mix that is not finite resets both
    loops and gives 0 V. Returns (left_V, right_V, saturated, reset)."""
    u_v, e_v, i_v = velocity_loop_step(v_d, v, state[0], state[1] != 0.0, state[2], dt_s,
                                       sample_time_s, linear, supply_V, rows, columns, centres,
                                       product, mu_r, mu_c, out)
    u_w, e_w, i_w = velocity_loop_step(w_d, w, state[3], state[4] != 0.0, state[5], dt_s,
                                       sample_time_s, angular, supply_V, rows, columns, centres,
                                       product, mu_r, mu_c, out)
    left, right, ex_l, ex_r = mix_and_saturate(u_v, u_w, supply_V)
    if not (math.isfinite(ex_l) and math.isfinite(ex_r)):
        for k in range(6):
            state[k] = 0.0
        return 0.0, 0.0, False, True
    saturated = ex_l != 0.0 or ex_r != 0.0
    if saturated:
        i_v = unwind(i_v, linear[4], 0.5 * (ex_l + ex_r))
        i_w = unwind(i_w, angular[4], 0.5 * (ex_r - ex_l))
    state[0], state[1], state[2] = e_v, 1.0, i_v
    state[3], state[4], state[5] = e_w, 1.0, i_w
    return left, right, saturated, False


class VelocityLoop:
    """The numbers of one of the PFLC (linear) and PFAC (angular) loops.

    The error e and its change De are divided by their scales E and D
    (the paper gives none; without them r mixes units), then
    r = hypot(e/E, De/D) and theta = atan2(De/D, e/E), four-quadrant as
    Table 1's equal PB and NB rows require.
    """

    def __init__(self, system, feedforward_gain, output_scale_V, error_scale,
                 error_change_scale, integral_gain=0.0, sample_time_s=0.01):
        self.system = system
        self.ts = sample_time_s
        self.gains = [1.0 / error_scale, 1.0 / error_change_scale, feedforward_gain,
                      output_scale_V, integral_gain]


class VelocityController:
    """PFLC + PFAC + mixing (fuzzy_wheel_voltages): (v_d, w_d, v, w) to saturated
    (left_V, right_V). Both loops share one fuzzy system (Table 1)."""

    def __init__(self, linear, angular, supply_V):
        if linear.system is not angular.system or linear.ts != angular.ts:
            raise ValueError('the PFLC and PFAC share one fuzzy system and sample time')
        self.linear, self.angular = linear, angular
        self.supply_V = supply_V
        self.ts = linear.ts
        system = linear.system
        self._rows, self._columns, self._centres, _, self._product = system.arguments
        self._mu_r = [0.0] * len(system.rows.abc)
        self._mu_c = [0.0] * len(system.columns.abc)
        self._out = [0.0] * system.n_out
        self.state = [0.0] * 6
        self.saturated = False
        self.resets = 0      # non-finite internal states met (each reset the loops)

    def reset(self):
        self.state = [0.0] * 6

    def memory(self):
        return tuple(self.state)

    def restore(self, memory):
        self.state = list(memory)

    def step(self, v_d, w_d, v, w, dt_s=None):
        left, right, self.saturated, reset = fuzzy_wheel_voltages(
            v_d, w_d, v, w, self.ts if dt_s is None else dt_s, self.ts, self.supply_V, self.state,
            self.linear.gains, self.angular.gains, self._rows, self._columns, self._centres,
            self._product, self._mu_r, self._mu_c, self._out)
        self.resets += reset
        return left, right
