"""Rigid-body dynamics (eqs 13-16) and DC motors (eqs 17-18) of the
differential-drive robot, stepped exactly over its linear part.

State: body velocities v (m/s), w (rad/s), armature currents i_l, i_r (A),
distance travelled s (m) and heading theta (rad), plus x, y and the wheel
angles. The linear part (inertia, back-EMF, resistance, inductance, viscous
friction) is integrated by its matrix exponential, with the voltages
linear over a step (first-order hold; a zero-order hold is the special case
of equal end voltages). The rest (the m_c d terms of Cbar, Coulomb
friction, slope, disturbance) enters as a force input that is linear over
the step too, from a predictor-corrector pass: second-order accurate, and
stable at any step however stiff the motors' L_a/R_a.
"""
import contextlib
import ctypes
import functools
import glob
import math
import os
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from hfuzzy_nav.core.dead_reckoning import chord_factor
from hfuzzy_nav.core.formula import formula
from hfuzzy_nav.core.velocity_control import saturate

GRAVITY_MPS2 = 9.80665


@dataclass(slots=True)
class PlantState:
    t_s: float = 0.0
    x_m: float = 0.0
    y_m: float = 0.0
    theta_rad: float = 0.0
    v_mps: float = 0.0
    w_radps: float = 0.0
    left_A: float = 0.0
    right_A: float = 0.0
    left_wheel_rad: float = 0.0
    right_wheel_rad: float = 0.0


def continuous_model(robot):
    """(A, B) of z' = A z + B q, z = [v, w, i_l, i_r, s, theta],
    q = [u_l, u_r, F_n, T_n] (voltages, then nonlinear force and torque)."""
    r, b = robot.wheel_radius_m, robot.half_track_m
    m1 = robot.total_mass_kg + 2.0 * robot.wheel_axle_inertia_kgm2 / r ** 2
    m2 = robot.total_inertia_kgm2 + 2.0 * b ** 2 * robot.wheel_axle_inertia_kgm2 / r ** 2
    beta = robot.bbar_factor / r
    rho_l = 1.0 / (r * (1.0 - robot.left_slip_ratio))   # wheel rad per m of ground travel
    rho_r = 1.0 / (r * (1.0 - robot.right_slip_ratio))
    kl = robot.gear_ratio * robot.left_motor.back_emf_constant_Vs_per_rad
    kr = robot.gear_ratio * robot.right_motor.back_emf_constant_Vs_per_rad
    cv = robot.viscous_friction_Nms_per_rad
    ll, lr = robot.left_motor.armature_inductance_H, robot.right_motor.armature_inductance_H
    rl, rr = robot.left_motor.armature_resistance_ohm, robot.right_motor.armature_resistance_ohm
    # Wheel speeds as rows over (v, w): phi_l' = rho_l (v - b w), phi_r' = rho_r (v + b w).
    pl = np.array([rho_l, -rho_l * b])
    pr = np.array([rho_r, rho_r * b])
    a = np.zeros((6, 6))
    # Wheel torques tau = r_g K i - c_v phi'; F = beta (tau_l + tau_r), T = beta b (tau_r - tau_l).
    a[0, :2] = -beta * cv * (pl + pr) / m1
    a[0, 2], a[0, 3] = beta * kl / m1, beta * kr / m1
    a[1, :2] = -beta * b * cv * (pr - pl) / m2
    a[1, 2], a[1, 3] = -beta * b * kl / m2, beta * b * kr / m2
    a[2, :2] = -kl * pl / ll
    a[2, 2] = -rl / ll
    a[3, :2] = -kr * pr / lr
    a[3, 3] = -rr / lr
    a[4, 0] = 1.0
    a[5, 1] = 1.0
    bm = np.zeros((6, 4))
    bm[2, 0], bm[3, 1] = 1.0 / ll, 1.0 / lr
    bm[0, 2], bm[1, 3] = 1.0 / m1, 1.0 / m2
    return a, bm


@functools.cache
def _scipy_openblas():
    """scipy's bundled OpenBLAS (ctypes), or None where scipy links another BLAS."""
    try:
        import scipy
        for path in sorted(glob.glob(os.path.join(os.path.dirname(scipy.__file__), os.pardir,
                                                  'scipy.libs', '*openblas*'))):
            lib = ctypes.CDLL(path)
            if hasattr(lib, 'scipy_openblas_set_num_threads'):
                return lib
    except (ImportError, OSError):
        pass
    return None


@contextlib.contextmanager
def _one_blas_thread():
    """scipy's OpenBLAS on one thread, so that the result does not depend on the
    thread count (threads split expm's 14x14 products and may round them
    differently), and a busy machine does not slow a tiny product down."""
    lib = _scipy_openblas()
    before = lib.scipy_openblas_get_num_threads() if lib is not None else None
    if lib is not None:
        lib.scipy_openblas_set_num_threads(1)
    try:
        yield
    finally:
        if lib is not None:
            lib.scipy_openblas_set_num_threads(before)


def discretise(a, bm, step_s):
    """Phi, Gamma0, Gamma1 of z(h) = Phi z0 + Gamma0 q0 + Gamma1 (q1 - q0)
    for an input q linear over the step (one expm of the augmented matrix).
    a, bm and step_s may be stacks (L, n, n), (L, n, m), (L,): one expm call
    for all, each matrix's result as if alone."""
    a, bm, h = np.asarray(a), np.asarray(bm), np.asarray(step_s, dtype=float)
    n, m = bm.shape[-2:]
    big = np.zeros(a.shape[:-2] + (n + 2 * m, n + 2 * m))
    big[..., :n, :n] = a * h[..., None, None]
    big[..., :n, n:n + m] = bm * h[..., None, None]
    big[..., n:n + m, n + m:] = np.eye(m)
    with _one_blas_thread():
        e = expm(big)
    return e[..., :n, :n], e[..., :n, n:n + m], e[..., :n, n + m:]


@formula
def saturating_tanh(z):
    """math.tanh(z), with the +-1 it rounds to beyond |z| = 22 taken without the
    call (most Coulomb arguments: a wheel turning at all saturates it)."""
    return 1.0 if z >= 22.0 else -1.0 if z <= -22.0 else math.tanh(z)


@formula
def nonlinear_inputs(v, w, theta, t, half_track_m, rho_l, rho_r, beta, mcd, coulomb_Nm,
                     coulomb_eps_radps, slope_force_N, slope_torque_Nm, downhill_rad,
                     disturbance_force_N, disturbance_torque_Nm, disturbance_omega_radps):
    """(F_n, T_n), the inputs of eqs 13-16 outside their linear part: the m_c d
    terms of Cbar, Coulomb friction at each wheel (smoothed by tanh over
    coulomb_eps_radps), the slope and a sinusoidal disturbance."""
    force = mcd * w * w
    torque = -mcd * w * v
    if coulomb_Nm != 0.0:
        b = half_track_m
        cl = coulomb_Nm * saturating_tanh(rho_l * (v - b * w) / coulomb_eps_radps)
        cr = coulomb_Nm * saturating_tanh(rho_r * (v + b * w) / coulomb_eps_radps)
        force -= beta * (cl + cr)
        torque -= beta * b * (cr - cl)
    if slope_force_N != 0.0:
        rel = downhill_rad - theta
        force += slope_force_N * math.cos(rel)
        torque += slope_torque_Nm * math.sin(rel)
    if disturbance_force_N != 0.0 or disturbance_torque_Nm != 0.0:
        phase = disturbance_omega_radps * t
        force += disturbance_force_N * math.sin(phase)
        torque += disturbance_torque_Nm * math.sin(phase + 1.0)
    return force, torque


@formula(inline=False)
def plant_steps(c, substeps, t, x, y, th, v, w, il, ir, lw, rw, left_V, right_V, left_end_V,
                right_end_V, ramp):
    """`substeps` plant steps of eqs 13-18, each: the linear part exactly, z1 = Phi z0 + G0 q0
    (+ G1 (q1 - q0) for the voltage ramped to the end voltages when `ramp`), the
    nonlinear inputs by a predictor-corrector pass (taken linear between the
    start and the predicted end), the position along the step's arc and the
    wheel angles from the distance and turn. c: the coefficients of
    plant_coefficients(). The voltages are held over the substeps (ramped only
    with ramp and one substep). Returns the new (t, x, y, theta, v, w, i_l, i_r,
    left wheel angle, right wheel angle)."""
    (p00, p01, p02, p03, p05, p10, p11, p12, p13, p15, p20, p21, p22, p23, p25,
     p30, p31, p32, p33, p35, p40, p41, p42, p43, p45, p50, p51, p52, p53, p55,
     g00, g01, g02, g03, g10, g11, g12, g13, g20, g21, g22, g23,
     g30, g31, g32, g33, g40, g41, g42, g43, g50, g51, g52, g53,
     h00, h01, h02, h03, h10, h11, h12, h13, h20, h21, h22, h23,
     h30, h31, h32, h33, h40, h41, h42, h43, h50, h51, h52, h53,
     b, rho_l, rho_r, beta, mcd, coulomb, eps, slope_f, slope_t, downhill,
     dist_f, dist_t, omega, supply, h) = c
    for _ in range(substeps):
        ul, ur = saturate(left_V, supply), saturate(right_V, supply)
        f0, t0 = nonlinear_inputs(v, w, th, t, b, rho_l, rho_r, beta, mcd, coulomb, eps,
                                  slope_f, slope_t, downhill, dist_f, dist_t, omega)
        v1 = p00 * v + p01 * w + p02 * il + p03 * ir + p05 * th + g00 * ul + g01 * ur + g02 * f0 + g03 * t0
        w1 = p10 * v + p11 * w + p12 * il + p13 * ir + p15 * th + g10 * ul + g11 * ur + g12 * f0 + g13 * t0
        il1 = p20 * v + p21 * w + p22 * il + p23 * ir + p25 * th + g20 * ul + g21 * ur + g22 * f0 + g23 * t0
        ir1 = p30 * v + p31 * w + p32 * il + p33 * ir + p35 * th + g30 * ul + g31 * ur + g32 * f0 + g33 * t0
        ds = p40 * v + p41 * w + p42 * il + p43 * ir + p45 * th + g40 * ul + g41 * ur + g42 * f0 + g43 * t0
        th1 = p50 * v + p51 * w + p52 * il + p53 * ir + p55 * th + g50 * ul + g51 * ur + g52 * f0 + g53 * t0
        if ramp:
            dl = saturate(left_end_V, supply) - ul
            dr = saturate(right_end_V, supply) - ur
            v1 += h00 * dl + h01 * dr
            w1 += h10 * dl + h11 * dr
            il1 += h20 * dl + h21 * dr
            ir1 += h30 * dl + h31 * dr
            ds += h40 * dl + h41 * dr
            th1 += h50 * dl + h51 * dr
        f1, t1 = nonlinear_inputs(v1, w1, th1, t + h, b, rho_l, rho_r, beta, mcd, coulomb,
                                  eps, slope_f, slope_t, downhill, dist_f, dist_t, omega)
        df, dt = f1 - f0, t1 - t0
        v1 += h02 * df + h03 * dt
        w1 += h12 * df + h13 * dt
        il1 += h22 * df + h23 * dt
        ir1 += h32 * df + h33 * dt
        ds += h42 * df + h43 * dt
        th1 += h52 * df + h53 * dt
        dth = th1 - th
        half = 0.5 * dth
        chord = chord_factor(half)
        heading = th + half
        x += ds * chord * math.cos(heading)
        y += ds * chord * math.sin(heading)
        lw += rho_l * (ds - b * dth)
        rw += rho_r * (ds + b * dth)
        t, th, v, w, il, ir = t + h, th1, v1, w1, il1, ir1
    return t, x, y, th, v, w, il, ir, lw, rw


PLANT_COEFFICIENTS = 93    # the length of plant_coefficients()


def plant_coefficients(robot):
    """The numbers plant_step reads for `robot`, as a tuple: the used entries of
    Phi (column 4, the distance, feeds nothing back), Gamma0, Gamma1, then the
    nonlinear inputs' constants, the supply and the step."""
    return tuple(float(v) for v in plant_coefficients_of(robot))


def plant_coefficients_of(*robots):
    """plant_coefficients of each robot, as rows of an (L, 93) array: one
    stacked expm for all (each robot's numbers as if alone)."""
    models = [continuous_model(robot) for robot in robots]
    phi, g0, g1 = discretise(np.array([a for a, _ in models]), np.array([b for _, b in models]),
                             np.array([robot.plant_step_s for robot in robots]))
    out = np.empty((len(robots), PLANT_COEFFICIENTS))
    out[:, :30] = phi[:, :, [0, 1, 2, 3, 5]].reshape(len(robots), 30)
    out[:, 30:54] = g0.reshape(len(robots), 24)
    out[:, 54:78] = g1.reshape(len(robots), 24)
    for k, robot in enumerate(robots):
        r = robot.wheel_radius_m
        mcd = robot.carried_mass_kg * robot.com_offset_m
        out[k, 78:] = (robot.half_track_m, 1.0 / (r * (1.0 - robot.left_slip_ratio)),
                       1.0 / (r * (1.0 - robot.right_slip_ratio)), robot.bbar_factor / r, mcd,
                       robot.coulomb_friction_Nm, robot.coulomb_smoothing_radps,
                       robot.total_mass_kg * GRAVITY_MPS2 * math.sin(robot.slope_rad),
                       mcd * GRAVITY_MPS2 * math.sin(robot.slope_rad),
                       robot.slope_downhill_direction_rad, robot.disturbance_force_N,
                       robot.disturbance_torque_Nm,
                       2.0 * math.pi * robot.disturbance_frequency_hz,
                       robot.supply_voltage_V, robot.plant_step_s)
    return out if len(robots) != 1 else out[0]


class DiffDrivePlant:
    """The robot: voltages in, pose, velocities, currents and wheel angles out."""

    def __init__(self, robot, state=None):
        self.robot = robot
        self.state = state or PlantState()
        self.step_s = robot.plant_step_s
        self._a, self._bm = continuous_model(robot)
        self.coefficients = plant_coefficients(robot)
        self._nonlinear = self.coefficients[78:91]    # nonlinear_inputs' constants
        self._b, self._rho_l, self._rho_r = self.coefficients[78:81]
        self.supply_V = robot.supply_voltage_V

    def saturate(self, volts):
        return saturate(volts, self.supply_V)

    def nonlinear_inputs(self, v, w, theta, t):
        """(F_n, T_n): the Cbar terms, Coulomb friction, slope and disturbance."""
        return nonlinear_inputs(v, w, theta, t, *self._nonlinear)

    def step(self, left_V, right_V, left_end_V=None, right_end_V=None, substeps=1):
        """Advance `substeps` plant steps with the voltages (saturated to the supply)
        held; with end voltages given (one step), the voltage ramps over the step."""
        st = self.state
        ramp = left_end_V is not None or right_end_V is not None
        if ramp and substeps != 1:
            raise ValueError('a voltage ramp spans one plant step')
        (st.t_s, st.x_m, st.y_m, st.theta_rad, st.v_mps, st.w_radps, st.left_A, st.right_A,
         st.left_wheel_rad, st.right_wheel_rad) = plant_steps(
            self.coefficients, substeps, st.t_s, st.x_m, st.y_m, st.theta_rad, st.v_mps,
            st.w_radps, st.left_A, st.right_A, st.left_wheel_rad, st.right_wheel_rad, left_V,
            right_V, left_V if left_end_V is None else left_end_V,
            right_V if right_end_V is None else right_end_V, ramp)
        return st

    def wheel_speeds_radps(self):
        st = self.state
        b = self._b
        return self._rho_l * (st.v_mps - b * st.w_radps), self._rho_r * (st.v_mps + b * st.w_radps)

    def derivatives(self, t, y, voltage_fn):
        """Right-hand side of the full model for an independent integrator
        (tests): y = [v, w, i_l, i_r, s, theta, x, y]."""
        v, w, _, _, _, th = y[:6]
        ul, ur = voltage_fn(t)
        f, tq = self.nonlinear_inputs(v, w, th, t)
        dz = self._a @ np.asarray(y[:6]) + self._bm @ np.array([self.saturate(ul), self.saturate(ur), f, tq])
        return np.concatenate([dz, [v * math.cos(th), v * math.sin(th)]])


def wheel_torques_Nm(robot, state):
    """(left, right) motor torque at each wheel, r_g K_t i (K_t = K_e in SI):
    what a driver that measures current reports as JointState.effort."""
    g = robot.gear_ratio
    return (g * robot.left_motor.back_emf_constant_Vs_per_rad * state.left_A,
            g * robot.right_motor.back_emf_constant_Vs_per_rad * state.right_A)
