"""N plants of sim_plant/dynamics.py stepped in lockstep on numpy arrays.

`BatchPlant(robots, states).step(left_V, right_V)` is N `DiffDrivePlant.step`
calls with zero-order-hold voltages: the same exact linear step, the same
predictor-corrector over the nonlinear inputs (m_c d terms, Coulomb tanh,
slope, disturbance at each lane's own time), the same chord update of x, y
and the same wheel angles, to rounding (test_batch_plant pins 1e-9 over
thousands of steps). Lanes may be different robots; they share plant_step_s.

Where the time goes, all of it on (N,) arrays with no per-lane loop:
- the linear step, as a matrix of inputs: with few runs of adjacent
  identical robots, one dgemm per run, the m_c d and Coulomb terms folded
  into its columns (w v, w^2, tanh_l, tanh_r) and the tanh arguments among
  its rows; with many distinct robots, one einsum over per-lane coefficients
  and the nonlinear force computed lane-wise;
- cos and sin of the heading and of the disturbance phase are unit phasors
  rotated each step (a complex multiply, not two trig calls) and recomputed
  from theta and t every SYNC_STEPS steps; the rotation by half the step's
  turn comes from the Taylor series of sin(x)/x, to as many terms as the
  step's largest angle needs for full double precision.
The state arrays are read-only views, because the phasors and the Coulomb
arguments are caches of the state: change a lane through `set_state`.
"""
import math

import numpy as np

from sim_plant.dynamics import GRAVITY_MPS2, PlantState, continuous_model, discretise
from hfuzzy_nav.core.robot import RobotStack

SYNC_STEPS = 64     # phasors recomputed exactly this often: their drift stays near 1e-14
MAX_RUNS = 32       # up to this many runs of identical robots: a dgemm each, else einsum
# Rows of the input matrix: state, voltages, then the nonlinear inputs (their number
# depends on the batch), then theta. Rows of the output: the next v, w, i_l, i_r, the
# step's distance and turn, then (with Coulomb friction, dgemm mode) the tanh arguments.
V, W, IL, IR, UL, UR = range(6)
DS, DTH, XL, XR = 4, 5, 6, 7
# sin(x)/x = sum_k c_k x^2k, c_k = (-1)^k / (2k+1)!: the terms c_0 .. c_(m-1) leave an
# error below |x|^2m / (2m+1)!, under 2^-56 while max x^2 <= _SINC_REACH2[m].
_SINC_COEF = [(-1.0) ** k / math.factorial(2 * k + 1) for k in range(8)]
_SINC_REACH2 = [0.0] + [(2.0 ** -56 * math.factorial(2 * k + 1)) ** (1.0 / k)
                        for k in range(1, 8)]     # of max(x^2)


_EXACT = {}              # robot -> (Phi, Gamma0, Gamma1)
_EXACT_MAX = 1 << 15     # a Monte-Carlo batch of distinct plants, run per preset


def exact_steps(robots):
    """[(Phi, Gamma0, Gamma1)] of each robot, as DiffDrivePlant builds them: those not
    cached from one continuous_model of their RobotStack and one stacked expm
    (bit for bit the per-robot numbers, about twice as fast)."""
    missing = list({r: None for r in robots if r not in _EXACT})
    if missing:
        a, bm = continuous_model(RobotStack(missing))
        phi, g0, g1 = discretise(a, bm, np.array([r.plant_step_s for r in missing]))
        if len(_EXACT) + len(missing) > _EXACT_MAX:
            _EXACT.clear()
        for k, r in enumerate(missing):
            _EXACT[r] = (phi[k], g0[k], g1[k])
    return [_EXACT[r] for r in robots]


def _column(values):
    """A per-lane coefficient: one float when every lane has the same, else an array."""
    arr = np.asarray(values, dtype=float)
    return float(arr[0]) if np.all(arr == arr[0]) else arr


class _Feature:
    """The lanes a nonlinear input is computed for, with its per-lane coefficients: all
    lanes (zero coefficients where it is off) when most have it, else only those."""

    def __init__(self, mask):
        self.all = bool(mask.mean() > 0.5)
        self.sel = slice(None) if self.all else np.nonzero(mask)[0]
        self.k = mask.size if self.all else self.sel.size
        self.tmp = np.empty(self.k)

    @classmethod
    def of(cls, mask):
        return cls(mask) if mask.any() else None

    def pick(self, values):
        return np.asarray(values, dtype=float)[self.sel]

    def buffer(self, dtype=float):
        return np.empty(self.k, dtype=dtype)

    def take(self, arr, out):
        """arr on these lanes: a view when all lanes, else gathered into out."""
        return arr if self.all else np.take(arr, self.sel, out=out)

    def add(self, target, values):
        if self.all:
            target += values
        else:
            target[self.sel] += values


class _Linear:
    """out = coefficients @ inputs, lane by lane: a dgemm per run of identical robots,
    or with many runs an einsum over per-lane coefficients."""

    def __init__(self, blocks, group, runs):
        if runs is not None:
            self.blocks = [np.ascontiguousarray(blocks[g]) for g, _ in runs]
            self.slices = [s for _, s in runs]
            self.coef = None
        else:
            # (inputs, outputs, N): einsum's fastest layout for 'crn,cn->rn'.
            self.coef = np.ascontiguousarray(np.stack(blocks)[group].transpose(2, 1, 0))

    def __call__(self, inputs, out):
        if self.coef is not None:
            np.einsum('crn,cn->rn', self.coef, inputs, out=out)
        elif len(self.blocks) == 1:
            np.matmul(self.blocks[0], inputs, out=out)
        else:
            for block, sl in zip(self.blocks, self.slices):
                np.matmul(block, inputs[:, sl], out=out[:, sl])


def check_lanes(robots, states=None):
    """(robots, states, plant_step_s) of a batch of plants, or ValueError: at least
    one robot, a state (or None) per robot, one plant step for all."""
    robots = list(robots)
    n = len(robots)
    if n == 0:
        raise ValueError('a batch needs at least one robot')
    states = [None] * n if states is None else list(states)
    if len(states) != n:
        raise ValueError(f'{len(states)} states for {n} robots')
    steps = {r.plant_step_s for r in robots}
    if len(steps) != 1:
        raise ValueError(f'all lanes must share plant_step_s, got {sorted(steps)}')
    return robots, states, steps.pop()


class BatchPlant:
    """N robots: voltages in, (N,) arrays of pose, velocities, currents and wheel angles."""

    def __init__(self, robots, states=None):
        robots, states, h = check_lanes(robots, states)
        n = self.n = len(robots)
        self.robots = robots
        self.step_s = h
        # Identical robots share one discretisation (RobotParams is frozen, so hashable).
        ids = {}
        group = np.array([ids.setdefault(r, len(ids)) for r in robots])
        unique = list(ids)
        exact = exact_steps(unique)
        bounds = np.flatnonzero(np.diff(group)) + 1
        starts, ends = np.concatenate([[0], bounds]), np.concatenate([bounds, [n]])
        runs = [(group[s], slice(s, e)) for s, e in zip(starts, ends)]
        self._folded = len(runs) <= MAX_RUNS

        def lane(fn):
            return np.array([fn(r) for r in robots], dtype=float)

        rho = np.array([lane(lambda r: 1.0 / (r.wheel_radius_m * (1.0 - r.left_slip_ratio))),
                        lane(lambda r: 1.0 / (r.wheel_radius_m * (1.0 - r.right_slip_ratio)))])
        beta = lane(lambda r: r.bbar_factor / r.wheel_radius_m)
        b = lane(lambda r: r.half_track_m)
        mcd = lane(lambda r: r.carried_mass_kg * r.com_offset_m)
        coulomb = lane(lambda r: r.coulomb_friction_Nm)
        sin_slope = lane(lambda r: math.sin(r.slope_rad))
        dist_f = lane(lambda r: r.disturbance_force_N)
        dist_t = lane(lambda r: r.disturbance_torque_Nm)
        self._b = _column(b)
        self._rho = rho
        self._supply = _column(lane(lambda r: r.supply_voltage_V))
        self._neg_supply = -self._supply
        self._has_mcd = bool(mcd.any())
        self._has_coulomb = bool(coulomb.any())
        self._slope = _Feature.of(sin_slope != 0.0)
        self._dist = _Feature.of((dist_f != 0.0) | (dist_t != 0.0))
        # Nonlinear inputs as columns: folded, (w v, w^2) for m_c d, (tanh_l, tanh_r) for
        # Coulomb and (F, -T) of slope and disturbance; lane-wise, the whole (F, -T).
        if self._folded:
            names = ((['wv', 'ww'] if self._has_mcd else [])
                     + (['tl', 'tr'] if self._has_coulomb else [])
                     + (['fx', 'nx'] if self._slope or self._dist else []))
        else:
            names = ['fx', 'nx']
        k = len(names)
        self._nl = slice(6, 6 + k)
        self._th = 6 + k
        self._args = self._folded and self._has_coulomb
        rows = 8 if self._args else 6

        def matrices(robot, phi, g0, g1):
            """(M, H): outputs = M @ inputs + H @ (end - start of the nonlinear inputs)."""
            r, bb = robot.wheel_radius_m, robot.half_track_m
            rm = robot.carried_mass_kg * robot.com_offset_m
            be = robot.bbar_factor / r
            bc, bbc = be * robot.coulomb_friction_Nm, be * bb * robot.coulomb_friction_Nm
            m = np.zeros((rows, 7 + k))
            hh = np.zeros((rows, k))
            m[:6, V:IR + 1] = phi[:, :4]
            m[:6, UL], m[:6, UR] = g0[:, 0], g0[:, 1]
            m[:6, self._th] = phi[:, 5]
            m[DTH, self._th] -= 1.0     # dth = theta1 - theta (s restarts at 0: column 4 unused)
            for g, out in ((g0, m[:6, 6:6 + k]), (g1, hh[:6])):
                gf, gn = g[:, 2], -g[:, 3]      # per unit F and per unit -T
                col = {'fx': gf, 'nx': gn, 'wv': rm * gn, 'ww': rm * gf,
                       'tl': -bc * gf - bbc * gn, 'tr': -bc * gf + bbc * gn}
                for j, name in enumerate(names):
                    out[:, j] = col[name]
            if self._args:
                # tanh arguments rho (v -+ b w) / eps, linear in the outputs v and w.
                kl = 1.0 / (r * (1.0 - robot.left_slip_ratio)) / robot.coulomb_smoothing_radps
                kr = 1.0 / (r * (1.0 - robot.right_slip_ratio)) / robot.coulomb_smoothing_radps
                for mat in (m, hh):
                    mat[XL] = kl * (mat[V] - bb * mat[W])
                    mat[XR] = kr * (mat[V] + bb * mat[W])
            return m, hh

        mats = [matrices(r, *e) for r, e in zip(unique, exact)]
        self._th_col = any(np.any(m[:, self._th] != 0.0) for m, _ in mats)
        self._cols = self._th + 1 if self._th_col else self._th
        folded_runs = runs if self._folded else None
        self._pred = _Linear([m[:, :self._cols] for m, _ in mats], group, folded_runs)
        self._corr = _Linear([hh for _, hh in mats], group, folded_runs)

        self._z = np.zeros((self._th + 1, n))   # the inputs of the step; theta last
        self._p = np.zeros((rows, n))           # the predicted, then corrected, step
        self._q = np.empty((rows, n))           # the corrector's share
        self._d = np.empty((k, n))              # end minus start of the nonlinear inputs
        self._xy = np.zeros((2, n))
        self._wheels = np.zeros((2, n))
        self._t = np.zeros(n)
        self._tmp = np.empty((2, n))
        self._tmp1 = np.empty(n)
        self._x2 = np.empty(n)
        self._half = np.empty(n)
        self._chord = np.empty(n)
        self._rot = np.empty(n, dtype=complex)       # exp(i half)
        self._head = np.empty(n, dtype=complex)      # exp(i (theta + half))
        self._e = np.empty(n, dtype=complex)         # exp(i theta)
        self._mcd = _column(mcd)
        eps = lane(lambda r: r.coulomb_smoothing_radps)
        self._targ = rho / eps                       # tanh argument per m/s of the wheel
        self._bc, self._bbc = _column(beta * coulomb), _column(beta * b * coulomb)
        self._x = np.empty((2, n))
        # Slope: F += m g sin(a) cos(psi - theta), T += m_c d g sin(a) sin(psi - theta).
        f = self._slope
        if f:
            f.force = f.pick(lane(lambda r: r.total_mass_kg * GRAVITY_MPS2)) * f.pick(sin_slope)
            f.neg_torque = -(f.pick(mcd) * GRAVITY_MPS2 * f.pick(sin_slope))
            f.down = np.exp(1j * f.pick(lane(lambda r: r.slope_downhill_direction_rad)))
            f.head = f.buffer(complex)       # exp(i theta) at the start, then at the end
            f.rel = f.buffer(complex)        # exp(i (psi - theta))
            f.rot = f.buffer(complex)
            f.x, f.x2, f.sinc = f.buffer(), f.buffer(), f.buffer()
        # Disturbance: F += f sin(omega t), T += tau sin(omega t + 1), phasors of t.
        f = self._dist
        if f:
            f.force, f.neg_torque = f.pick(dist_f), -f.pick(dist_t)
            f.omega = f.pick(lane(lambda r: 2.0 * math.pi * r.disturbance_frequency_hz))
            f.turn = np.exp(1j * f.omega * h)
            f.now = np.empty((2, f.k), dtype=complex)    # exp(i omega t), exp(i (omega t + 1))
            f.end = np.empty((2, f.k), dtype=complex)    # the same at t + h
        for i, st in enumerate(states):
            self._write(i, st or PlantState())
        self._view()
        self._sync()

    # -- state -----------------------------------------------------------------

    def _view(self):
        def ro(a):
            a = a.view()
            a.flags.writeable = False
            return a
        z = self._z
        self.v_mps, self.w_radps = ro(z[V]), ro(z[W])
        self.left_A, self.right_A = ro(z[IL]), ro(z[IR])
        self.theta_rad = ro(z[self._th])
        self.x_m, self.y_m = ro(self._xy[0]), ro(self._xy[1])
        self.left_wheel_rad, self.right_wheel_rad = ro(self._wheels[0]), ro(self._wheels[1])
        self.t_s = ro(self._t)

    def _write(self, i, st):
        z = self._z
        z[V, i], z[W, i], z[IL, i], z[IR, i], z[self._th, i] = (
            st.v_mps, st.w_radps, st.left_A, st.right_A, st.theta_rad)
        self._xy[:, i] = st.x_m, st.y_m
        self._wheels[:, i] = st.left_wheel_rad, st.right_wheel_rad
        self._t[i] = st.t_s

    def set_state(self, lane, state):
        """Put lane `lane` in PlantState `state`."""
        self._write(lane, state)
        self._sync()

    def state(self, lane):
        """Lane `lane` as a PlantState."""
        z = self._z
        return PlantState(
            t_s=float(self._t[lane]), x_m=float(self._xy[0, lane]), y_m=float(self._xy[1, lane]),
            theta_rad=float(z[self._th, lane]), v_mps=float(z[V, lane]),
            w_radps=float(z[W, lane]), left_A=float(z[IL, lane]), right_A=float(z[IR, lane]),
            left_wheel_rad=float(self._wheels[0, lane]),
            right_wheel_rad=float(self._wheels[1, lane]))

    def wheel_speeds_radps(self):
        z = self._z
        bw = self._b * z[W]
        return self._rho[0] * (z[V] - bw), self._rho[1] * (z[V] + bw)

    def _sync(self):
        """The caches recomputed from the state: the phasors, as the scalar plant takes
        cos and sin of theta and of omega t, and the Coulomb arguments."""
        th = self._z[self._th]
        np.cos(th, out=self._e.real)
        np.sin(th, out=self._e.imag)
        f = self._dist
        if f:
            phase = f.omega * f.take(self._t, f.tmp)
            np.cos(phase, out=f.now[0].real)
            np.sin(phase, out=f.now[0].imag)
            phase += 1.0
            np.cos(phase, out=f.now[1].real)
            np.sin(phase, out=f.now[1].imag)
        if self._args:
            self._coulomb_args(self._z[V], self._z[W], self._p[XL:XR + 1])
        self._since_sync = 0

    # -- the step --------------------------------------------------------------

    def _coulomb_args(self, v, w, out):
        """rho (v -+ b w) / eps of each wheel into out (2, N)."""
        bw = np.multiply(self._b, w, out=self._tmp1)
        np.subtract(v, bw, out=out[0])
        np.add(v, bw, out=out[1])
        out *= self._targ

    def _nonlinear(self, vw, args, dist, out):
        """The nonlinear inputs at state vw = [v, w] (2, N) into out, in the order of the
        input rows; args: the Coulomb arguments (folded); dist: the disturbance phasors.
        The slope reads the heading phasor self._slope.head."""
        v, w = vw[0], vw[1]
        r = 0
        if self._folded:
            if self._has_mcd:
                np.multiply(vw, w, out=out[0:2])             # w v, w^2
                r = 2
            if self._has_coulomb:
                np.tanh(args, out=out[r:r + 2])
                r += 2
            if not (self._slope or self._dist):
                return
            force, neg_torque = out[r], out[r + 1]
            fresh = True
        else:
            force, neg_torque = out[0], out[1]
            fresh = not self._has_mcd
            if self._has_mcd:
                mw = np.multiply(self._mcd, w, out=self._tmp1)
                np.multiply(mw, w, out=force)
                np.multiply(mw, v, out=neg_torque)
            if self._has_coulomb:
                x = self._x
                self._coulomb_args(v, w, x)
                np.tanh(x, out=x)
                s = self._tmp1
                np.add(x[0], x[1], out=s)
                s *= self._bc
                if fresh:
                    np.negative(s, out=force)
                else:
                    force -= s
                np.subtract(x[1], x[0], out=s)
                s *= self._bbc
                if fresh:
                    neg_torque[:] = s
                else:
                    neg_torque += s
                fresh = False
        slope, dist_f = self._slope, self._dist
        if fresh and not (slope and slope.all):
            force.fill(0.0)
            neg_torque.fill(0.0)
            fresh = False
        if slope:
            rel = np.conjugate(slope.head, out=slope.rel)
            rel *= slope.down                                # exp(i (psi - theta))
            if fresh:
                np.multiply(rel.real, slope.force, out=force)
                np.multiply(rel.imag, slope.neg_torque, out=neg_torque)
            else:
                slope.add(force, np.multiply(rel.real, slope.force, out=slope.tmp))
                slope.add(neg_torque, np.multiply(rel.imag, slope.neg_torque, out=slope.tmp))
        if dist_f:
            dist_f.add(force, np.multiply(dist[0].imag, dist_f.force, out=dist_f.tmp))
            dist_f.add(neg_torque, np.multiply(dist[1].imag, dist_f.neg_torque, out=dist_f.tmp))

    @staticmethod
    def _expi(x, out, x2, sinc):
        """exp(i x) into the complex array out and sin(x)/x into sinc: the Taylor series
        of sin(x)/x to as many terms as max|x| needs, cos from sin (|x| < 0.5). When some
        |x| is larger (or NaN), np.cos and np.sin, and False."""
        np.multiply(x, x, out=x2)
        reach2 = float(x2.max())
        if not reach2 <= _SINC_REACH2[-1]:
            np.cos(x, out=out.real)
            np.sin(x, out=out.imag)
            # As the scalar: sin(half) / half, 1 within 1e-9 of zero.
            with np.errstate(invalid='ignore', divide='ignore'):
                np.divide(out.imag, x, out=sinc)
            sinc[np.abs(x) <= 1e-9] = 1.0
            return False
        m = next(k for k in range(1, len(_SINC_REACH2)) if reach2 <= _SINC_REACH2[k])
        if m == 1:
            sinc.fill(1.0)
        else:
            # Horner: 1 + x2 (c_1 + x2 (c_2 + ... + x2 c_(m-1))).
            np.multiply(x2, _SINC_COEF[m - 1], out=sinc)
            for c in _SINC_COEF[m - 2:0:-1]:
                sinc += c
                sinc *= x2
            sinc += 1.0
        sin = np.multiply(x, sinc, out=out.imag)
        cos = np.multiply(sin, sin, out=out.real)
        np.subtract(1.0, cos, out=cos)
        np.sqrt(cos, out=cos)
        return True

    def _saturate(self, left_V, right_V):
        """The voltages into their input rows, clipped to each lane's supply (when some
        is beyond it: the bounds check is cheaper than the clip)."""
        u = self._z[UL:UR + 1]
        np.copyto(u[0], left_V)
        np.copyto(u[1], right_V)
        s = self._supply
        if isinstance(s, float) and u.max() <= s and u.min() >= -s:
            return
        np.clip(u, self._neg_supply, s, out=u)

    def step(self, left_V, right_V, substeps=1):
        """Advance every lane one plant step with its voltages (saturated to its supply);
        `substeps` steps with the same voltages are that many calls, a little cheaper."""
        self._saturate(left_V, right_V)
        for _ in range(substeps):
            self._step()

    def _step(self):
        z, p, q, d, tmp = self._z, self._p, self._q, self._d, self._tmp
        if self._since_sync >= SYNC_STEPS:
            self._sync()
        slope, dist = self._slope, self._dist
        if slope:
            if slope.all:
                np.copyto(slope.head, self._e)
            else:
                np.take(self._e, slope.sel, out=slope.head)
        self._nonlinear(z[V:W + 1], p[XL:XR + 1] if self._args else None,
                        dist.now if dist else None, z[self._nl])
        self._pred(z[:self._cols], p)
        # Corrector: the nonlinear inputs at the predicted end of the step.
        if slope:
            self._expi(slope.take(p[DTH], slope.x), slope.rot, slope.x2, slope.sinc)
            slope.head *= slope.rot
        if dist:
            np.multiply(dist.now, dist.turn, out=dist.end)
        self._nonlinear(p[V:W + 1], p[XL:XR + 1] if self._args else None,
                        dist.end if dist else None, d)
        d -= z[self._nl]
        self._corr(d, q)
        np.add(p[:DS], q[:DS], out=z[:DS])
        np.add(p[DS:], q[DS:], out=p[DS:])
        # Chord: x += ds sin(half)/half cos(theta + half), the heading as a phasor.
        half = np.multiply(p[DTH], 0.5, out=self._half)
        chord = self._chord
        small = self._expi(half, self._rot, self._x2, chord)
        head = np.multiply(self._e, self._rot, out=self._head)
        dsc = np.multiply(p[DS], chord, out=self._tmp1)
        np.multiply(head.view(float).reshape(-1, 2).T, dsc, out=tmp)
        self._xy += tmp
        np.multiply(head, self._rot, out=self._e)
        z[self._th] += p[DTH]
        # Wheels: rho (ds -+ b dth).
        bd = np.multiply(self._b, p[DTH], out=self._tmp1)
        np.subtract(p[DS], bd, out=tmp[0])
        np.add(p[DS], bd, out=tmp[1])
        tmp *= self._rho
        self._wheels += tmp
        self._t += self.step_s
        if dist:
            dist.now, dist.end = dist.end, dist.now
        self._since_sync += 1
        if not small:
            self._sync()
