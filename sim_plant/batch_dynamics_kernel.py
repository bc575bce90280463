"""N plants of sim_plant/dynamics.py stepped by one compiled loop over the lanes.

`CompiledBatchPlant` has BatchPlant's interface and DiffDrivePlant.step's
formulas, written out per lane in a numba kernel: each lane's coefficients
are loaded once per control step and its substeps run in registers, where
the numpy BatchPlant makes some sixty passes over all the lanes per
substep. It departs from the scalar's arithmetic only in rounding:
multiply-adds fused, constant factors multiplied out, tanh from one exp
where it is not +-1, the heading's cos and sin rotated through a call's
substeps. A lane follows DiffDrivePlant within 1e-9 over thousands of
steps (test_batch_plant, as for BatchPlant).

numba is what makes it compiled (core/batch_kernels.jit); without numba
(`AVAILABLE` False) the batch simulator uses the numpy BatchPlant.
"""
import math

import numpy as np

from hfuzzy_nav.core import batch_kernels
from sim_plant.batch_dynamics import check_lanes, exact_steps
from sim_plant.dynamics import GRAVITY_MPS2, PlantState

# numba and HFUZZY_NAV_COMPILED=0 as for the core's kernels; False: the numpy BatchPlant.
AVAILABLE = batch_kernels.AVAILABLE

# Rows of the state array and of the per-lane parameter array.
V, W, IL, IR, TH, X, Y, WL, WR, T = range(10)
(B, RHO_L, RHO_R, BETA, MCD, COULOMB, EPS, SLOPE_F, SLOPE_T, DOWNHILL, DIST_F, DIST_T,
 DIST_OMEGA, SUPPLY) = range(14)

SMALL_ANGLE_RAD = 0.05   # half turns below it: the series are exact to rounding (next term < 1e-17)
TANH_ONE = 22.0          # tanh is 1 to double precision beyond (glibc's tanh returns 1 there)


def _tanh(x):
    """tanh: +-1 where it is (the wheels turn fast: most Coulomb arguments), else from
    one exp: 6 ns here against math.tanh's 19, within 2.3e-16 of it (measured)."""
    a = abs(x)
    if a >= TANH_ONE:
        return math.copysign(1.0, x)
    e = math.exp(-2.0 * a)
    return math.copysign((1.0 - e) / (1.0 + e), x)


def _nonlinear(v, w, th, t, nl):
    """DiffDrivePlant.nonlinear_inputs(v, w, th, t): (F_n, T_n), term for term, with the
    lane's constants nl (its constant factors multiplied out, see _step_lanes)."""
    mcd, coulomb, targ_l, targ_r, bc, bbc, b, slope_f, slope_t, downhill, dist_f, dist_t, omega = nl
    force = mcd * w * w
    torque = -mcd * w * v
    if coulomb != 0.0:
        cl = _tanh(targ_l * (v - b * w))
        cr = _tanh(targ_r * (v + b * w))
        force -= bc * (cl + cr)
        torque -= bbc * (cr - cl)
    if slope_f != 0.0:
        rel = downhill - th
        force += slope_f * math.cos(rel)
        torque += slope_t * math.sin(rel)
    if dist_f != 0.0 or dist_t != 0.0:
        phase = omega * t
        force += dist_f * math.sin(phase)
        torque += dist_t * math.sin(phase + 1.0)
    return force, torque


def _step_lanes(substeps, h, group, phi, g0, g1, par, s, left_V, right_V):
    """`substeps` DiffDrivePlant.step calls for every lane k, with lane k's
    coefficients phi/g0/g1[group[k]], parameters par[:, k] and state s[:, k]: the
    scalar's formulas, the state in registers through the substeps.
    Arrays are indexed, never sliced (a slice costs a reference count); helpers
    returning the state as a tuple measured 30 % slower than this one body."""
    for k in range(s.shape[1]):
        g = group[k]
        b, rho_l, rho_r, beta = par[B, k], par[RHO_L, k], par[RHO_R, k], par[BETA, k]
        mcd, coulomb, eps, supply = par[MCD, k], par[COULOMB, k], par[EPS, k], par[SUPPLY, k]
        # The scalar's coulomb * tanh(rho (v -+ b w) / eps) and beta (b) (cl +- cr) with
        # the constant factors multiplied out: a divide and two multiplies fewer on the
        # chain that each substep waits for.
        targ_l, targ_r = rho_l / eps, rho_r / eps
        bc, bbc = beta * coulomb, beta * b * coulomb
        nl = (mcd, coulomb, targ_l, targ_r, bc, bbc, b, par[SLOPE_F, k], par[SLOPE_T, k],
              par[DOWNHILL, k], par[DIST_F, k], par[DIST_T, k], par[DIST_OMEGA, k])
        ul, ur = left_V[k], right_V[k]
        ul = -supply if ul < -supply else supply if ul > supply else ul
        ur = -supply if ur < -supply else supply if ur > supply else ur
        v, w, il, ir, th = s[V, k], s[W, k], s[IL, k], s[IR, k], s[TH, k]
        x, y, wl, wr, t = s[X, k], s[Y, k], s[WL, k], s[WR, k], s[T, k]
        ec, es = math.cos(th), math.sin(th)
        for _ in range(substeps):
            f0, t0 = _nonlinear(v, w, th, t, nl)
            v1 = (phi[g, 0, 0] * v + phi[g, 0, 1] * w + phi[g, 0, 2] * il + phi[g, 0, 3] * ir + phi[g, 0, 5] * th
                  + g0[g, 0, 0] * ul + g0[g, 0, 1] * ur + g0[g, 0, 2] * f0 + g0[g, 0, 3] * t0)
            w1 = (phi[g, 1, 0] * v + phi[g, 1, 1] * w + phi[g, 1, 2] * il + phi[g, 1, 3] * ir + phi[g, 1, 5] * th
                  + g0[g, 1, 0] * ul + g0[g, 1, 1] * ur + g0[g, 1, 2] * f0 + g0[g, 1, 3] * t0)
            il1 = (phi[g, 2, 0] * v + phi[g, 2, 1] * w + phi[g, 2, 2] * il + phi[g, 2, 3] * ir + phi[g, 2, 5] * th
                   + g0[g, 2, 0] * ul + g0[g, 2, 1] * ur + g0[g, 2, 2] * f0 + g0[g, 2, 3] * t0)
            ir1 = (phi[g, 3, 0] * v + phi[g, 3, 1] * w + phi[g, 3, 2] * il + phi[g, 3, 3] * ir + phi[g, 3, 5] * th
                   + g0[g, 3, 0] * ul + g0[g, 3, 1] * ur + g0[g, 3, 2] * f0 + g0[g, 3, 3] * t0)
            ds = (phi[g, 4, 0] * v + phi[g, 4, 1] * w + phi[g, 4, 2] * il + phi[g, 4, 3] * ir + phi[g, 4, 5] * th
                  + g0[g, 4, 0] * ul + g0[g, 4, 1] * ur + g0[g, 4, 2] * f0 + g0[g, 4, 3] * t0)
            th1 = (phi[g, 5, 0] * v + phi[g, 5, 1] * w + phi[g, 5, 2] * il + phi[g, 5, 3] * ir + phi[g, 5, 5] * th
                   + g0[g, 5, 0] * ul + g0[g, 5, 1] * ur + g0[g, 5, 2] * f0 + g0[g, 5, 3] * t0)
            # Corrector: the nonlinear inputs at the predicted end of the step.
            f1, t1 = _nonlinear(v1, w1, th1, t + h, nl)
            df, dt = f1 - f0, t1 - t0
            v1 += g1[g, 0, 2] * df + g1[g, 0, 3] * dt
            w1 += g1[g, 1, 2] * df + g1[g, 1, 3] * dt
            il1 += g1[g, 2, 2] * df + g1[g, 2, 3] * dt
            ir1 += g1[g, 3, 2] * df + g1[g, 3, 3] * dt
            ds += g1[g, 4, 2] * df + g1[g, 4, 3] * dt
            th1 += g1[g, 5, 2] * df + g1[g, 5, 3] * dt
            dth = th1 - th
            half = 0.5 * dth
            if abs(half) < SMALL_ANGLE_RAD:
                # exp(i half) and sin(half)/half from their series, the heading's cos
                # and sin rotated by it (a complex multiply, not three trig calls).
                q = half * half
                chord = 1.0 - q * (1.0 / 6.0 - q * (1.0 / 120.0 - q * (1.0 / 5040.0)))
                rs = half * chord
                rc = 1.0 - q * (0.5 - q * (1.0 / 24.0 - q * (1.0 / 720.0 - q * (1.0 / 40320.0))))
                hc, hs = ec * rc - es * rs, es * rc + ec * rs
                ec, es = hc * rc - hs * rs, hs * rc + hc * rs
            else:
                chord = math.sin(half) / half
                hc, hs = math.cos(th + half), math.sin(th + half)
                ec, es = math.cos(th1), math.sin(th1)
            x += ds * chord * hc
            y += ds * chord * hs
            v, w, il, ir, th = v1, w1, il1, ir1, th1
            wl += rho_l * (ds - b * dth)
            wr += rho_r * (ds + b * dth)
            t += h
        s[V, k], s[W, k], s[IL, k], s[IR, k], s[TH, k] = v, w, il, ir, th
        s[X, k], s[Y, k], s[WL, k], s[WR, k], s[T, k] = x, y, wl, wr, t


if AVAILABLE:
    # fastmath 'contract' only: multiply-adds fused (rounding differs from the scalar's
    # by an ulp per operation; 25 % faster here), no reassociation, no finite-math guesses.
    _tanh = batch_kernels.jit(_tanh, inline='always')
    _nonlinear = batch_kernels.jit(_nonlinear, inline='always', fastmath={'contract'})
    _step_lanes = batch_kernels.jit(_step_lanes, nogil=True, fastmath={'contract'})


class CompiledBatchPlant:
    """BatchPlant's interface over the compiled kernel: voltages in, (N,) arrays of
    pose, velocities, currents and wheel angles out (read-only views; change a lane
    through set_state)."""

    def __init__(self, robots, states=None):
        if not AVAILABLE:
            raise RuntimeError('CompiledBatchPlant needs numba; BatchPlant runs without it')
        robots, states, self.step_s = check_lanes(robots, states)
        n = self.n = len(robots)
        self.robots = robots
        ids = {}
        self._group = np.array([ids.setdefault(r, len(ids)) for r in robots], dtype=np.int64)
        exact = exact_steps(list(ids))
        self._phi, self._g0, self._g1 = (np.ascontiguousarray([e[i] for e in exact], dtype=float)
                                         for i in range(3))
        par = self._par = np.empty((14, n))
        for k, r in enumerate(robots):
            mcd = r.carried_mass_kg * r.com_offset_m
            par[:, k] = (
                r.half_track_m,
                1.0 / (r.wheel_radius_m * (1.0 - r.left_slip_ratio)),
                1.0 / (r.wheel_radius_m * (1.0 - r.right_slip_ratio)),
                r.bbar_factor / r.wheel_radius_m,
                mcd, r.coulomb_friction_Nm, r.coulomb_smoothing_radps,
                r.total_mass_kg * GRAVITY_MPS2 * math.sin(r.slope_rad),
                mcd * GRAVITY_MPS2 * math.sin(r.slope_rad),
                r.slope_downhill_direction_rad, r.disturbance_force_N, r.disturbance_torque_Nm,
                2.0 * math.pi * r.disturbance_frequency_hz, r.supply_voltage_V)
        self._s = np.zeros((10, n))
        for k, st in enumerate(states):
            self._write(k, st or PlantState())
        ro = self._s.view()
        ro.flags.writeable = False
        (self.v_mps, self.w_radps, self.left_A, self.right_A, self.theta_rad, self.x_m, self.y_m,
         self.left_wheel_rad, self.right_wheel_rad, self.t_s) = ro

    def _write(self, k, st):
        self._s[:, k] = (st.v_mps, st.w_radps, st.left_A, st.right_A, st.theta_rad, st.x_m,
                         st.y_m, st.left_wheel_rad, st.right_wheel_rad, st.t_s)

    def set_state(self, lane, state):
        """Put lane `lane` in PlantState `state`."""
        self._write(lane, state)

    def state(self, lane):
        """Lane `lane` as a PlantState."""
        s = self._s[:, lane]
        return PlantState(t_s=float(s[T]), x_m=float(s[X]), y_m=float(s[Y]),
                          theta_rad=float(s[TH]), v_mps=float(s[V]), w_radps=float(s[W]),
                          left_A=float(s[IL]), right_A=float(s[IR]),
                          left_wheel_rad=float(s[WL]), right_wheel_rad=float(s[WR]))

    def wheel_speeds_radps(self):
        s, par = self._s, self._par
        bw = par[B] * s[W]
        return par[RHO_L] * (s[V] - bw), par[RHO_R] * (s[V] + bw)

    def step(self, left_V, right_V, substeps=1):
        """Advance every lane `substeps` plant steps with its voltages (saturated to its
        supply), held over them."""
        n = self.n
        left = np.ascontiguousarray(np.broadcast_to(np.asarray(left_V, dtype=float), (n,)))
        right = np.ascontiguousarray(np.broadcast_to(np.asarray(right_V, dtype=float), (n,)))
        _step_lanes(int(substeps), float(self.step_s), self._group, self._phi, self._g0,
                    self._g1, self._par, self._s, left, right)
