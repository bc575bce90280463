"""Identification of the plant's parameters from a record of applied wheel
voltages and measured wheel motion (and, when present, wheel efforts).

The model is the plant itself (sim_plant.dynamics.DiffDrivePlant, stepped
at robot.plant_step_s), started at rest and driven by the recorded voltages
held over each sample interval. scipy.optimize.least_squares fits the chosen
keys on the first part of the record; the rest validates the fit.

Parameters are fitted in relative units, p = p0 + s (theta), s = |p0| (or a
typical scale when p0 = 0), so the columns of the Jacobian are comparable.
Its SVD names the directions the data cannot determine (relative 95 %
half-width above `identifiability_tol`, or numerically null): those are held
at the start values and only the complementary subspace is fitted; the
report names which physical combinations are then still determined (e.g.
without effort, r_g K / R per motor and r_g^2 K^2 / R + c_v per wheel, but
not K, R and c_v separately).
"""
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from sim_plant.dynamics import DiffDrivePlant

MOTOR_KEYS = ('armature_resistance_ohm', 'armature_inductance_H', 'back_emf_constant_Vs_per_rad')
DEFAULT_KEYS = ('left_motor.armature_resistance_ohm', 'right_motor.armature_resistance_ohm',
                'left_motor.back_emf_constant_Vs_per_rad', 'right_motor.back_emf_constant_Vs_per_rad',
                'payload_kg', 'viscous_friction_Nms_per_rad', 'coulomb_friction_Nm')
FITTABLE_KEYS = (tuple(f'{side}_motor.{k}' for side in ('left', 'right') for k in MOTOR_KEYS)
                 + ('payload_kg', 'viscous_friction_Nms_per_rad', 'coulomb_friction_Nm',
                    'body_mass_kg', 'body_inertia_kgm2', 'wheel_axle_inertia_kgm2',
                    'com_offset_m', 'wheel_mass_kg', 'wheel_diameter_inertia_kgm2'))
# Scale of a key whose start value is 0 (relative units would be undefined).
ZERO_SCALES = {'payload_kg': 10.0, 'com_offset_m': 0.05, 'viscous_friction_Nms_per_rad': 0.05,
               'coulomb_friction_Nm': 0.5}
MIN_SAMPLES = 100
MIN_DURATION_S = 2.0
RANK_RCOND = 1e-4


@dataclass
class Record:
    """Samples at t_s (N,); volts (N-1, 2): left/right V applied over [t_k, t_k+1);
    angles_rad or speeds_radps (N, 2) of the wheels; efforts_Nm (N, 2) or None:
    motor torque at each wheel, r_g K_t i."""
    t_s: np.ndarray
    volts: np.ndarray
    angles_rad: np.ndarray = None
    speeds_radps: np.ndarray = None
    efforts_Nm: np.ndarray = None


@dataclass
class Combination:
    name: str
    value: float
    ci95: float           # half-width, same unit
    unit: str = ''


@dataclass
class Identification:
    robot: object                     # RobotParams with the fitted values
    keys: tuple
    start: dict
    values: dict                      # key -> fitted value (held keys: the start value)
    ci95: dict                        # key -> half-width (None for held keys)
    held: tuple                       # keys the data does not determine alone
    null_directions: list             # [{key: component}] in relative units
    combinations: list                # Combination determined although their parts are held
    fit_rms_pct: float                # wheel speeds, % of their range, fitted part
    validation_rms_pct: float         # same on the held-out part
    validation_rms_pct_wheels: tuple
    effort_fit_rms_pct: float = None
    used_effort: bool = False
    fit_samples: int = 0
    validation_samples: int = 0
    duration_s: float = 0.0
    elapsed_s: float = 0.0
    evaluations: int = 0
    singular_values: list = field(default_factory=list)
    validation_excited: bool = True   # False: the held-out voltages are flat: it tests nothing

    def table(self):
        lines = [f'{"parameter":42s} {"start":>11s} {"fitted":>11s} {"95% CI":>11s}']
        for k in self.keys:
            if k in self.held:
                lines.append(f'{k:42s} {self.start[k]:11.5g} {self.values[k]:11.5g} '
                             f'{"held":>11s}')
            else:
                lines.append(f'{k:42s} {self.start[k]:11.5g} {self.values[k]:11.5g} '
                             f'{"+-" + format(self.ci95[k], ".3g"):>11s}')
        if self.held:
            lines.append('not identifiable from this record (held at their start values): '
                         + ', '.join(self.held) + '; the other values and intervals are '
                         'conditional on those held values')
            for d in self.null_directions:
                parts = ' '.join(f'{v:+.2f} {k}' for k, v in sorted(d.items(), key=lambda kv: -abs(kv[1]))
                                 if abs(v) > 0.05)
                lines.append(f'  undetermined direction (relative units): {parts}')
            if self.combinations:
                lines.append('  determined combinations:')
                for c in self.combinations:
                    lines.append(f'    {c.name} = {c.value:.5g} +- {c.ci95:.2g} {c.unit}'.rstrip())
        lines.append(f'wheel-speed RMS: fit {self.fit_rms_pct:.2f} % of range ({self.fit_samples} '
                     f'samples), validation {self.validation_rms_pct:.2f} % ({self.validation_samples}'
                     f' held-out samples)' + (f'; effort RMS (fit) {self.effort_fit_rms_pct:.2f} %'
                                             if self.effort_fit_rms_pct is not None else
                                             '; no effort recorded'))
        if not self.validation_excited:
            lines.append('warning: the held-out part has (almost) no voltage change: its '
                         'validation RMS tests nothing; record a longer excitation')
        lines.append(f'identification time {self.elapsed_s:.2f} s for a {self.duration_s:.1f} s '
                     f'record ({self.evaluations} model runs)')
        return '\n'.join(lines)

    def as_dict(self):
        return {'keys': list(self.keys), 'start': self.start, 'values': self.values,
                'ci95': self.ci95, 'held': list(self.held),
                'null_directions': self.null_directions,
                'combinations': [c.__dict__ for c in self.combinations],
                'fit_rms_pct': self.fit_rms_pct, 'validation_rms_pct': self.validation_rms_pct,
                'validation_rms_pct_wheels': list(self.validation_rms_pct_wheels),
                'effort_fit_rms_pct': self.effort_fit_rms_pct, 'used_effort': self.used_effort,
                'fit_samples': self.fit_samples, 'validation_samples': self.validation_samples,
                'duration_s': self.duration_s, 'elapsed_s': self.elapsed_s,
                'evaluations': self.evaluations, 'singular_values': self.singular_values}


# --- parameters -------------------------------------------------------------

def get_value(robot, key):
    if '.' in key:
        motor, name = key.split('.', 1)
        return float(getattr(getattr(robot, motor), name))
    return float(getattr(robot, key))


def with_values(robot, values):
    """RobotParams with {dotted key: value} replaced."""
    top, motors = {}, {'left_motor': {}, 'right_motor': {}}
    for key, value in values.items():
        if '.' in key:
            motor, name = key.split('.', 1)
            motors[motor][name] = float(value)
        else:
            top[key] = float(value)
    for motor, changes in motors.items():
        if changes:
            top[motor] = replace(getattr(robot, motor), **changes)
    return replace(robot, **top)


def _scale(robot, key, value):
    if key == 'payload_kg':     # relative to what the body weighs: 0 kg is a usual start
        return robot.total_mass_kg
    return abs(value) if value else ZERO_SCALES.get(key, 1.0)


# --- the record -------------------------------------------------------------

def check_record(record, min_samples=MIN_SAMPLES, min_duration_s=MIN_DURATION_S):
    """The record as float arrays, or a ValueError naming what is wrong with it."""
    t = np.asarray(record.t_s, float).reshape(-1)
    volts = np.asarray(record.volts, float)
    if volts.shape == (t.size, 2):
        volts = volts[:-1]
    if volts.ndim != 2 or volts.shape != (max(t.size - 1, 0), 2):
        raise ValueError(f'voltages must be {max(t.size - 1, 0)} x 2 (one per sample interval), '
                         f'got {volts.shape}')
    channels = {'time': t, 'voltages': volts}
    motion = None
    for name in ('angles_rad', 'speeds_radps', 'efforts_Nm'):
        a = getattr(record, name)
        if a is None:
            continue
        a = np.asarray(a, float)
        if a.shape != (t.size, 2):
            raise ValueError(f'{name} must be {t.size} x 2, got {a.shape}')
        channels[name] = a
    if 'angles_rad' not in channels and 'speeds_radps' not in channels:
        raise ValueError('no wheel angles or speeds in the record')
    for name, a in channels.items():
        bad = ~np.isfinite(a)
        if bad.any():
            row = int(np.argwhere(bad.reshape(a.shape[0], -1).any(axis=1))[0, 0])
            at = t[min(row, t.size - 1)] if np.isfinite(t[min(row, t.size - 1)]) else float('nan')
            raise ValueError(f'NaN samples: {int(bad.sum())} non-finite value(s) in {name} '
                             f'(first at t = {at:.3f} s)')
    if t.size < min_samples or t[-1] - t[0] < min_duration_s:
        raise ValueError(f'record too short: {t.size} samples over {t[-1] - t[0] if t.size else 0:.2f} '
                         f's (need at least {min_samples} samples and {min_duration_s:g} s)')
    dt = np.diff(t)
    if (dt <= 0).any():
        raise ValueError('sample times must increase strictly')
    for j, side in enumerate(('left', 'right')):
        if np.ptp(volts[:, j]) < 1e-6:
            raise ValueError(f'too little excitation: the {side} voltage is constant '
                             f'({volts[0, j]:g} V) over the record')
    if np.ptp(volts[:, 0] - volts[:, 1]) < 1e-6 or np.ptp(volts[:, 0] + volts[:, 1]) < 1e-6:
        raise ValueError('too little excitation: the voltages need both common-mode and '
                         'differential variation (to excite v and w)')
    motion = channels.get('angles_rad')
    return Record(t, volts, motion, channels.get('speeds_radps'), channels.get('efforts_Nm'))


def _measured_speeds(rec):
    """Wheel speeds per interval (from angles, the mean over the interval), or at
    the samples 1..N-1 (from recorded speeds)."""
    if rec.angles_rad is not None:
        return np.diff(rec.angles_rad, axis=0) / np.diff(rec.t_s)[:, None]
    return rec.speeds_radps[1:]


# --- the model ----------------------------------------------------------------

def simulate_record(robot, rec, n_intervals=None, substeps=None):
    """Run the plant at rest from t_0 through the record's voltages: (speeds, efforts),
    each (n, 2) for the intervals 1..n: the mean wheel speed over each interval
    when the record has angles (else the speed at its end), and the wheel
    torque r_g K i at its end."""
    n = rec.volts.shape[0] if n_intervals is None else n_intervals
    if substeps is None:
        substeps = _substeps(robot, rec)
    plant = DiffDrivePlant(robot)
    st = plant.state
    step = plant.step
    gl = robot.gear_ratio * robot.left_motor.back_emf_constant_Vs_per_rad
    gr = robot.gear_ratio * robot.right_motor.back_emf_constant_Vs_per_rad
    volts = rec.volts.tolist()
    subs = substeps.tolist()
    rows = []
    append = rows.append
    if rec.angles_rad is not None:
        for k in range(n):
            ul, ur = volts[k]
            a0, b0 = st.left_wheel_rad, st.right_wheel_rad
            for _ in range(subs[k]):
                step(ul, ur)
            append((st.left_wheel_rad - a0, st.right_wheel_rad - b0, st.left_A, st.right_A))
        out = np.array(rows).reshape(-1, 4)
        dt = np.diff(rec.t_s)[:n, None]
        speeds = out[:, :2] / dt
    else:
        for k in range(n):
            ul, ur = volts[k]
            for _ in range(subs[k]):
                step(ul, ur)
            wl, wr = plant.wheel_speeds_radps()
            append((wl, wr, st.left_A, st.right_A))
        out = np.array(rows).reshape(-1, 4)
        speeds = out[:, :2]
    efforts = out[:, 2:] * np.array([gl, gr])
    return speeds, efforts


def _substeps(robot, rec):
    """Plant steps per interval (the interval rounded to whole plant steps)."""
    return np.maximum(1, np.rint(np.diff(rec.t_s) / robot.plant_step_s)).astype(int)


# --- identification -------------------------------------------------------------

def _combination_candidates(keys):
    """Physical combinations worth reporting when their parts are not determined
    alone: (name, unit, function of {key: value} -> value, keys used)."""
    out = []
    for side in ('left', 'right'):
        k, r = f'{side}_motor.back_emf_constant_Vs_per_rad', f'{side}_motor.armature_resistance_ohm'
        cv = 'viscous_friction_Nms_per_rad'
        if k in keys and r in keys:
            out.append((f'{side}: r_g K / R (wheel torque per volt)', 'N m/V',
                        lambda p, g, k=k, r=r: g * p[k] / p[r], (k, r)))
            if cv in keys:
                out.append((f'{side}: r_g^2 K^2 / R + c_v (total wheel damping)', 'N m s/rad',
                            lambda p, g, k=k, r=r: (g * p[k]) ** 2 / p[r] + p[cv], (k, r, cv)))
            else:
                out.append((f'{side}: r_g^2 K^2 / R (back-EMF damping)', 'N m s/rad',
                            lambda p, g, k=k, r=r: (g * p[k]) ** 2 / p[r], (k, r)))
            out.append((f'{side}: r_g K (back-EMF at the wheel)', 'V s/rad',
                        lambda p, g, k=k: g * p[k], (k,)))
    return out


def identify(record, start_robot, keys=DEFAULT_KEYS, fit_fraction=0.6,
             identifiability_tol=0.05, use_effort=True, max_nfev=60, speed_window_s=0.05):
    """Fit `keys` of `start_robot` to `record` (see the module doc); an Identification.
    ValueError for an unusable record (too short, NaN samples, too little excitation)
    or unknown keys."""
    wall0 = time.perf_counter()
    keys = tuple(keys)
    for k in keys:
        if k not in FITTABLE_KEYS:
            raise ValueError(f'cannot fit {k!r}: fittable keys are {", ".join(FITTABLE_KEYS)}')
    if len(set(keys)) != len(keys) or not keys:
        raise ValueError('give each key to fit once, and at least one')
    rec = check_record(record)
    if not 0.1 <= fit_fraction <= 0.9:
        raise ValueError('fit_fraction must be within 0.1 .. 0.9')
    n_all = rec.volts.shape[0]
    n_fit = int(round(fit_fraction * n_all))
    window = max(1, int(round(speed_window_s / float(np.median(np.diff(rec.t_s))))))
    meas = _smooth(_measured_speeds(rec), window)
    has_effort = use_effort and rec.efforts_Nm is not None
    meas_eff = rec.efforts_Nm[1:] if has_effort else None
    substeps = _substeps(start_robot, rec)
    speed_scale = max(float(np.ptp(meas[:n_fit])), 1e-9)
    eff_scale = max(float(np.ptp(meas_eff[:n_fit])), 1e-9) if has_effort else 1.0
    p0 = np.array([get_value(start_robot, k) for k in keys])
    scales = np.array([_scale(start_robot, k, v) for k, v in zip(keys, p0)])
    lower = np.array([(-v / s if k == 'payload_kg' or k == 'com_offset_m' else
                       (0.02 * v - v) / s if v > 0 else 0.0) for k, v, s in zip(keys, p0, scales)])
    lower = np.minimum(lower, -1e-12)
    upper = np.full(len(keys), 20.0)
    evaluations = [0]

    def params(theta):
        return dict(zip(keys, p0 + scales * theta))

    def residuals(theta):
        evaluations[0] += 1
        robot = with_values(start_robot, params(theta))
        sp, ef = simulate_record(robot, rec, n_fit, substeps)
        sp = _smooth(sp, window)
        parts = [((sp - meas[:n_fit]) / speed_scale).ravel() / math.sqrt(sp.size)]
        if has_effort:
            parts.append(((ef - meas_eff[:n_fit]) / eff_scale).ravel() / math.sqrt(ef.size))
        r = np.concatenate(parts)
        return np.where(np.isfinite(r), r, 1e3)

    def jacobian(theta, r0):
        jac = np.empty((r0.size, theta.size))
        for j in range(theta.size):
            h = 1e-4 * max(1.0, abs(theta[j]))
            t2 = theta.copy()
            t2[j] = min(t2[j] + h, upper[j]) if t2[j] + h <= upper[j] else t2[j] - h
            jac[:, j] = (residuals(t2) - r0) / (t2[j] - theta[j])
        return jac

    # Identifiability at the start: refuse a record that determines too little
    # (a rank test on the scaled Jacobian, independent of the misfit).
    theta = np.zeros(len(keys))
    r0 = residuals(theta)
    sv0 = np.linalg.svd(jacobian(theta, r0), compute_uv=False)
    rank = int(np.sum(sv0 > RANK_RCOND * sv0[0])) if sv0[0] > 0 else 0
    if rank < max(1, math.ceil(len(keys) / 2)):
        raise ValueError(f'too little excitation: the record determines only {rank} of '
                         f'{len(keys)} parameter directions (Jacobian rank)')
    # Fit every key; then the SVD at the solution (noise from its residuals) names
    # the undetermined directions; those go back to the start values and the
    # determined subspace is refitted.
    null = np.zeros((len(keys), 0))
    for _ in range(3):
        basis = _complement(null, len(keys))
        base = theta - null @ (null.T @ theta)
        base = np.clip(base, lower, upper)
        lo_z, hi_z = _box(basis, base, lower, upper)

        def sub_res(z, basis=basis, base=base):
            return residuals(np.clip(base + basis @ z, lower, upper))

        sol = least_squares(sub_res, np.clip(np.zeros(basis.shape[1]), lo_z + 1e-9, hi_z - 1e-9),
                            bounds=(lo_z, hi_z), method='trf', x_scale='jac', diff_step=1e-4,
                            max_nfev=max_nfev, xtol=1e-10, ftol=1e-12, gtol=1e-12)
        theta = np.clip(base + basis @ sol.x, lower, upper)
        r_fit = residuals(theta)
        jac = jacobian(theta, r_fit)
        new_null, sv = _null_space(jac, r_fit, identifiability_tol, len(keys))
        if new_null.shape[1] <= null.shape[1]:
            break
        null = new_null
    # Keys that lie mostly in the undetermined subspace are held at their start
    # values (theta 0), and the others refitted given them: the report's
    # "held at their start values" is then exactly true.
    held_idx = [j for j in range(len(keys)) if null.shape[1] and np.linalg.norm(null[j]) > 0.5]
    if held_idx:
        free = [j for j in range(len(keys)) if j not in held_idx]
        basis = np.eye(len(keys))[:, free]
        base = np.zeros(len(keys))
        sol = least_squares(lambda z: residuals(np.clip(base + basis @ z, lower, upper)),
                            np.clip(theta[free], lower[free] + 1e-9, upper[free] - 1e-9),
                            bounds=(lower[free], upper[free]), method='trf', x_scale='jac',
                            diff_step=1e-4, max_nfev=max_nfev, xtol=1e-10, ftol=1e-12, gtol=1e-12)
        theta = np.clip(base + basis @ sol.x, lower, upper)
        r_fit = residuals(theta)
        jac = jacobian(theta, r_fit)
        null = np.eye(len(keys))[:, held_idx]
    # Confidence intervals in the determined subspace.
    basis = _complement(null, len(keys))
    jz = jac @ basis
    dof = max(1, r_fit.size - basis.shape[1])
    s2 = float(r_fit @ r_fit) / dof
    cov_z = s2 * np.linalg.pinv(jz.T @ jz)
    cov = basis @ cov_z @ basis.T
    values = params(theta)
    for k in keys:   # a value bounded below by 0 comes out at 0, not at -1e-10
        if k != 'com_offset_m' and values[k] < 0.0:
            values[k] = 0.0
    # A key is held when it lies mostly in the undetermined subspace (its value
    # there is the start value); the others are determined given the held ones.
    held = tuple(k for j, k in enumerate(keys) if null.shape[1] and np.linalg.norm(null[j]) > 0.5)
    ci = {k: (None if k in held else float(1.96 * math.sqrt(max(cov[j, j], 0.0)) * scales[j]))
          for j, k in enumerate(keys)}
    # The undetermined components of theta stayed at 0: the held keys keep (about)
    # their start values, as the data supports no other number.
    final = dict(values)
    robot = with_values(start_robot, final)
    combos = []
    if held:
        g = start_robot.gear_ratio
        for name, unit, fn, used in _combination_candidates(keys):
            if not any(u in held for u in used):
                continue
            grad = np.zeros(len(keys))
            c0 = fn(values, g)
            for j, k in enumerate(keys):
                if k in used:
                    pv = dict(values)
                    pv[k] += 1e-6 * scales[j]
                    grad[j] = (fn(pv, g) - c0) / 1e-6
            rel = grad / abs(c0)
            if np.linalg.norm(null.T @ rel) > 0.02 * np.linalg.norm(rel):
                continue   # this combination moves along an undetermined direction
            combos.append(Combination(name, float(c0), float(1.96 * math.sqrt(max(grad @ cov @ grad, 0))),
                                      unit))
    # Validation: the whole record from rest, scored on the held-out part.
    sp, ef = simulate_record(robot, rec, None, substeps)
    sp = _smooth(sp, window)
    evaluations[0] += 1
    err = sp - meas
    rng = np.ptp(meas, axis=0)
    fit_pct = float(100 * np.sqrt(np.mean(err[:n_fit] ** 2)) / max(float(np.ptp(meas[:n_fit])), 1e-9))
    val_w = tuple(float(100 * np.sqrt(np.mean(err[n_fit:, j] ** 2)) / max(float(np.ptp(meas[n_fit:, j])), 1e-9))
                  for j in range(2))
    eff_pct = (float(100 * np.sqrt(np.mean((ef[:n_fit] - meas_eff[:n_fit]) ** 2)) / eff_scale)
               if has_effort else None)
    del rng
    nulls = [{k: float(null[j, i]) for j, k in enumerate(keys)} for i in range(null.shape[1])]
    return Identification(
        robot=robot, keys=keys, start=dict(zip(keys, map(float, p0))),
        values={k: float(v) for k, v in final.items()}, ci95=ci, held=held, null_directions=nulls,
        combinations=combos, fit_rms_pct=fit_pct, validation_rms_pct=max(val_w),
        validation_rms_pct_wheels=val_w, effort_fit_rms_pct=eff_pct, used_effort=has_effort,
        fit_samples=n_fit, validation_samples=n_all - n_fit,
        duration_s=float(rec.t_s[-1] - rec.t_s[0]), elapsed_s=time.perf_counter() - wall0,
        evaluations=evaluations[0], singular_values=[float(x) for x in sv],
        validation_excited=bool(np.ptp(rec.volts[n_fit:]) > 0.05 * max(float(np.ptp(rec.volts)), 1e-9)))


def _null_space(jac, r, tol, n):
    """(orthonormal columns spanning the undetermined directions, singular values):
    directions whose 95 % half-width (relative units) exceeds `tol`, or that are
    numerically null."""
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    dof = max(1, r.size - n)
    s = math.sqrt(float(r @ r) / dof)
    weak = [i for i, x in enumerate(sv) if x <= 1e-8 * sv[0] or 1.96 * s / x > tol]
    return vt[weak].T.reshape(n, len(weak)), sv


def _smooth(speeds, window):
    """Mean wheel speed over `window` samples ending at each sample (the mean over
    a window of the angles' rate: encoder quantization / window)."""
    if window <= 1:
        return speeds
    c = np.cumsum(np.vstack([np.zeros((1, speeds.shape[1])), speeds]), axis=0)
    out = np.empty_like(speeds)
    k = np.arange(speeds.shape[0])
    lo = np.maximum(0, k + 1 - window)
    out[:] = (c[k + 1] - c[lo]) / (k + 1 - lo)[:, None]
    return out


def _box(basis, base, lower, upper):
    """Bounds on z for base + basis z within [lower, upper]: exact for an axis-aligned
    basis; for a rotated one, generous (the residuals clip anyway)."""
    n = basis.shape[1]
    if np.allclose(basis, np.eye(basis.shape[0])[:, :n]):
        return lower[:n] - base[:n], upper[:n] - base[:n]
    return np.full(n, -np.inf), np.full(n, np.inf)


def _complement(null, n):
    if null.shape[1] == 0:
        return np.eye(n)
    q, _ = np.linalg.qr(np.hstack([null, np.eye(n)]))
    return q[:, null.shape[1]:n]
