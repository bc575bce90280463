"""The closed loop of `sim` over many cases at once: `simulate_batch`.

Each case is a RunInputs (scenario, preset, robot the controllers read,
plant). Cases whose presets share a structure (structure_key) run as the
lanes of one batch, each lane with its own scenario, plant and preset
values, sharing no state: per-lane arrays stepped by batch_lanes.run_steps,
the scalar loop's formulas compiled by numba (sim/compiled.py). Each lane's
metrics equal the scalar `sim` of the same case (test_batch_sim).
"""
import math
import time
from dataclasses import dataclass

import numpy as np

from hfuzzy_nav.core.baselines import PurePursuitSteering, path_arrays
from hfuzzy_nav.core.metrics import tracking_metrics_lanes
from hfuzzy_nav.core.reference import PathReference, SampledReference
from hfuzzy_nav.sim import batch_lanes
from hfuzzy_nav.sim.compiled import compiled as compiled_formula
from hfuzzy_nav.sim.simulate import RunInputs
from sim_plant.dynamics import plant_coefficients_of
from sim_plant.encoders import NormalStream, encoder_constants

__all__ = ['BatchResult', 'RunInputs', 'simulate_batch', 'saturated_fraction']

MAX_LANES = 10_000        # per lockstep batch: the logs take 40 bytes per lane and sample


@dataclass
class BatchResult:
    metrics: list               # one dict of core.metrics.METRIC_KEYS per case (timing keys None)
    saturated_fraction: np.ndarray   # per case: share of control samples with a wheel at the supply
    wall_time_s: float          # the whole call
    simulated_s: float          # sum over the cases of their simulated seconds

    @property
    def real_time_factor(self):
        """Aggregate simulated seconds per wall second."""
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else None


def structure_key(preset):
    """What lanes of one batch must share: everything but the values."""
    def system(s):
        return (len(s.rows.abc), len(s.columns.abc), len(s.centres), s.inference,
                s.rows.is_partition, s.columns.is_partition)
    return (preset.steering_algorithm, preset.velocity_loop_type, preset.odometry_integration,
            preset.sample_time_s, system(preset.steering_system), system(preset.loop_system))


def saturated_fraction(left_V, right_V, supply_V):
    """Share of samples where either wheel command sits at the supply (clipped)."""
    at = (np.abs(left_V) >= supply_V) | (np.abs(right_V) >= supply_V)
    return float(np.mean(at))


def scenario_fingerprint(scenario):
    """What makes two Scenario objects run alike: the reference's numbers,
    the duration and the start pose (files loaded twice compare equal)."""
    ref = scenario.reference
    if isinstance(ref, PathReference):
        p, s = ref.path, ref.speed
        body = ('path', tuple((g.length_m, g.curvature_1pm) for g in p.segments), p.starts[0][1:],
                s.length_m, s.speed, s.accel, s.start_time_s)
    else:
        body = ('velocity', tuple(ref.v.t), tuple(ref.v.y), tuple(ref.w.t), tuple(ref.w.y),
                ref._poses[0].tobytes(), ref._step)
    return (body, scenario.duration_s, tuple(scenario.initial_pose))


class ScenarioTable:
    """One scenario at one sample time: the reference at every control
    sample (what the scalar loop asks reference.at for) and the sampled
    reference the metrics and pure pursuit read."""

    def __init__(self, scenario, ts):
        ref = scenario.reference
        self.n = int(math.floor(scenario.duration_s / ts + 1e-9)) + 1
        self.rows = np.array([ref.at(k * ts) for k in range(self.n)])     # (n, 5)
        self.sampled = SampledReference.from_reference(
            ref, step_s=0.01, end_time_s=max(ref.end_time_s, scenario.duration_s))
        self.position_mode = ref.mode == 'position'
        self.times = np.arange(self.n) * ts


_TABLES = {}
_TABLES_MAX = 64


def scenario_table(scenario, ts):
    key = (scenario_fingerprint(scenario), ts)
    table = _TABLES.get(key)
    if table is None:
        if len(_TABLES) >= _TABLES_MAX:
            _TABLES.pop(next(iter(_TABLES)))
        table = _TABLES[key] = ScenarioTable(scenario, ts)
    return table


def plan_batches(cases, max_lanes=MAX_LANES, workers=1):
    """Lists of case indices, each one batch: cases grouped by structure and
    plant step, each group split into parts of at most max_lanes lanes and into
    at least `workers` parts of equal size."""
    groups = {}
    for i, case in enumerate(cases):
        groups.setdefault((structure_key(case.preset), case.plant.plant_step_s), []).append(i)
    batches = []
    for part in groups.values():
        size = min(max_lanes, -(-len(part) // workers))
        batches.extend(part[lo:lo + size] for lo in range(0, len(part), size))
    return batches


def simulate_batch(cases, max_lanes=MAX_LANES, workers=1):
    """BatchResult of every RunInputs in `cases`, in their order. With
    workers > 1 the batches run in that many processes: this one and
    workers - 1 children of a forkserver (started on the first such call), or
    `workers` children when there are more batches than processes."""
    t0 = time.perf_counter()
    cases = list(cases)
    metrics = [None] * len(cases)
    sat = np.zeros(len(cases))
    batches = plan_batches(cases, max_lanes, workers)
    jobs = [[cases[i] for i in b] for b in batches]
    if workers > 1 and len(jobs) > 1:
        # forkserver, not fork: the caller may hold threads (DDS, BLAS) whose locks a
        # plain fork copies held, and a forked child then hangs on them. The server
        # imports this module and loads the compiled formulas once (warm_kernels), so
        # its children start with them. With a job per process, this one runs the first.
        import multiprocessing
        context = multiprocessing.get_context('forkserver')
        context.set_forkserver_preload(['hfuzzy_nav.sim.batch_sim_worker'])
        if len(jobs) <= workers:
            with context.Pool(len(jobs) - 1) as pool:
                rest = pool.map_async(run_lanes, jobs[1:], chunksize=1)
                results = [run_lanes(jobs[0])] + rest.get()
        else:   # more jobs than processes: all in the pool, which balances them
            with context.Pool(workers) as pool:
                results = pool.map(run_lanes, jobs, chunksize=1)
    else:
        results = [run_lanes(job) for job in jobs]
    for part, (m, s) in zip(batches, results):
        for i, mi, si in zip(part, m, s):
            metrics[i], sat[i] = mi, si
    sim_s = sum(m['sim_duration_s'] for m in metrics)
    return BatchResult(metrics, sat, time.perf_counter() - t0, sim_s)


def _check_step(ts, plant_step_s):
    substeps = max(1, int(round(ts / plant_step_s)))
    if abs(substeps * plant_step_s - ts) > 1e-9:
        from hfuzzy_nav.core.errors import ConfigError
        raise ConfigError('plant', 'plant_step_s', f'{plant_step_s} must divide the '
                          f"controller's sample_time_s {ts}")
    return substeps


def _system_arrays(systems):
    """Per-lane (rows, columns, centres) arrays of fuzzy systems of one shape, as
    fuzzy_evaluate reads them."""
    return [np.array([s.rows.packed for s in systems]),
            np.array([s.columns.packed for s in systems]),
            np.array([s.flat_centres for s in systems])]


def _empty_fuzzy(lanes):
    """Stand-ins for the fuzzy arrays of a kind a batch does not run."""
    empty = np.zeros((lanes, 1))
    return [empty, empty, empty, False]


def _steering_arrays(presets, tables, lanes):
    """What run_steps reads of the steering laws (unused kinds as empty stand-ins)."""
    kind = {'fuzzy': batch_lanes.STEER_FUZZY, 'kanayama': batch_lanes.STEER_KANAYAMA,
            'pure_pursuit': batch_lanes.STEER_PURE_PURSUIT}[presets[0].steering_algorithm]
    fs = _empty_fuzzy(lanes) + [np.zeros(lanes), np.zeros(lanes, dtype=np.bool_),
                                np.zeros((lanes, 2))]
    kanayama = np.zeros((lanes, 3))
    pp = np.zeros((lanes, 6))
    pp_paths = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))
    pp_n = np.zeros((lanes, 2), dtype=np.int64)
    search = 1
    laws = [p.make_steering() for p in presets]
    if kind == batch_lanes.STEER_FUZZY:
        fs = _system_arrays([p.steering_system for p in presets]) + [
            presets[0].steering_system.product,
            np.array([law.lookahead_m for law in laws], dtype=float),
            np.array([bool(law.feedforward) for law in laws]),
            np.array([law.nominal for law in laws], dtype=float)]
    elif kind == batch_lanes.STEER_KANAYAMA:
        kanayama = np.array([(law.kx, law.ky, law.kth) for law in laws])
    else:
        pp = np.array([(law.lookahead_time_s, law.min_lookahead_m, law.max_lookahead_m,
                        law.min_radius_m, law.k_s, law.max_speed) for law in laws])
        search = laws[0].search_points
        unique = {id(t): t for t in tables}
        order = list(unique)
        arrays = [path_arrays(unique[i].sampled, PurePursuitSteering.SPACING_M) for i in order]
        width = max(a[0].size for a in arrays)
        pp_paths = tuple(np.zeros((len(order), width)) for _ in range(3))
        for g, arr in enumerate(arrays):
            for dst, src in zip(pp_paths, arr):
                dst[g, :src.size] = src
        pp_n = np.array([(arrays[order.index(id(t))][0].size, order.index(id(t)))
                         for t in tables], dtype=np.int64)
    return kind, fs, kanayama, pp, pp_paths, pp_n, search


def _loop_arrays(presets, robots, lanes):
    """What run_steps reads of the velocity loops (unused kinds as empty stand-ins)."""
    supply = np.array([r.supply_voltage_V for r in robots], dtype=float)
    controllers = [p.make_velocity_controller(r.supply_voltage_V, r.wheel_radius_m,
                                              r.half_track_m) for p, r in zip(presets, robots)]
    if presets[0].velocity_loop_type == 'pi':
        pi = np.array([(c.kp, c.ki, c.kff, c.r, c.b) for c in controllers], dtype=float)
        vl = _empty_fuzzy(lanes) + [np.zeros((lanes, 5)), np.zeros((lanes, 5)),
                                    np.zeros((lanes, 6))]
        return batch_lanes.LOOP_PI, vl, supply, pi, np.zeros((lanes, 2))
    vl = _system_arrays([p.loop_system for p in presets]) + [
        presets[0].loop_system.product,
        np.array([ctl.linear.gains for ctl in controllers], dtype=float),
        np.array([ctl.angular.gains for ctl in controllers], dtype=float),
        np.zeros((lanes, 6))]
    return batch_lanes.LOOP_FUZZY, vl, supply, np.zeros((lanes, 5)), np.zeros((lanes, 2))


def run_lanes(cases, compiled=True):
    """(metrics dicts, saturated fractions) of cases that share a structure. With
    compiled False the lanes run in plain Python (for tests: slow)."""
    presets = [c.preset for c in cases]
    robots = [c.robot for c in cases]
    plants = [c.plant for c in cases]
    ts = presets[0].sample_time_s
    substeps = _check_step(ts, plants[0].plant_step_s)
    tables = [scenario_table(c.scenario, ts) for c in cases]
    lanes = len(cases)
    unique = {id(t): t for t in tables}
    order = list(unique)
    g_of = np.array([order.index(id(t)) for t in tables])
    n_lane = np.array([t.n for t in tables], dtype=np.int64)
    n_max = int(n_lane.max())
    # The reference tables of all scenarios stacked: lane k reads row ref_row[k] + step.
    ref = np.concatenate([unique[i].rows for i in order])
    starts = np.concatenate([[0], np.cumsum([unique[i].n for i in order])[:-1]])
    ref_row = starts[g_of].astype(np.int64)
    position = np.array([t.position_mode for t in tables])

    plant_c = _coefficients(plants)
    plant_s = np.zeros((lanes, 10))
    plant_s[:, 1:4] = [c.scenario.initial_pose for c in cases]
    enc = np.array([encoder_constants(p) for p in plants], dtype=float)
    noisy = np.nonzero(enc[:, 1] != 0.0)[0]
    streams = {k: NormalStream(plants[k].random_seed) for k in noisy}
    normals = np.zeros((lanes, NormalStream.BLOCK))
    odom = np.zeros((lanes, batch_lanes.ODOM_COLUMNS))
    odom[:, :3] = [c.scenario.initial_pose for c in cases]
    exact = presets[0].odometry_integration == 'exact_arc'
    steer_kind, fs, kanayama, pp, pp_paths, pp_n, search = _steering_arrays(presets, tables, lanes)
    pp_last = np.zeros(lanes, dtype=np.int64)
    loop_kind, vl, supply, pi, pi_integral = _loop_arrays(presets, robots, lanes)
    # Scratch for the memberships: a number per term of the largest term set.
    width = max(len(s.abc) for p in presets for system in (p.steering_system, p.loop_system)
                for s in (system.rows, system.columns))
    mu_r, mu_c, out = np.zeros(width), np.zeros(width), np.zeros(2)
    logs = np.empty((batch_lanes.LOG_COLUMNS, lanes, n_max))
    sat_count = np.zeros(lanes, dtype=np.int64)
    run = compiled_formula(batch_lanes.run_steps) if compiled else batch_lanes.run_steps
    per_block = NormalStream.BLOCK // 2      # control steps per block of encoder noise
    r = np.array([rb.wheel_radius_m for rb in robots], dtype=float)
    b = np.array([rb.half_track_m for rb in robots], dtype=float)
    for k0 in range(0, n_max, per_block):
        k1 = min(n_max, k0 + per_block)
        for k in noisy:
            normals[k] = streams[k].block()
        run(k0, k1, lanes, ts, substeps, exact, plant_c, plant_s, enc[:, 0].copy(),
            enc[:, 1].copy(), normals, 0, r, b, odom, ref, ref_row, n_lane, position,
            steer_kind, *fs, kanayama, pp, *pp_paths, pp_n, pp_last, search,
            loop_kind, *vl, supply, pi, pi_integral, mu_r, mu_c, out, logs, 0, sat_count,
            n_lane)
    metrics = [None] * lanes
    for g, tid in enumerate(order):
        t = unique[tid]
        idx = np.nonzero(g_of == g)[0]
        # A run of lanes is a view of the log; scattered lanes are gathered.
        lanes_of = slice(idx[0], idx[-1] + 1) if idx[-1] - idx[0] + 1 == idx.size else idx
        x, y, th, v, w = (logs[c, lanes_of, :t.n] for c in range(batch_lanes.LOG_COLUMNS))
        for lane, m in zip(idx, tracking_metrics_lanes(t.times, x, y, th, v, w, t.sampled)):
            metrics[lane] = m
    return metrics, sat_count / n_lane


def _coefficients(plants):
    """(L, 93) plant_coefficients of the lanes' plants: one stacked discretisation
    of the distinct descriptions (lanes often share one)."""
    unique = {}
    for p in plants:
        unique.setdefault(id(p), p)
    rows = np.atleast_2d(plant_coefficients_of(*unique.values()))
    where = {key: k for k, key in enumerate(unique)}
    return rows[[where[id(p)] for p in plants]]


def warm_kernels():
    """One tiny run of each structure, so that the compiled formulas are loaded
    (or compiled and cached) in this process and in every process forked from it."""
    import dataclasses
    from hfuzzy_nav.core.presets import load_preset
    from hfuzzy_nav.core.scenarios import load_scenario
    from hfuzzy_nav.core.robot import load_robot
    sc = dataclasses.replace(load_scenario('s_curve'), duration_s=0.05)
    robot = load_robot()
    for name in ('paper', 'kanayama', 'pure_pursuit'):
        run_lanes([RunInputs(sc, load_preset(name), robot, robot)] * 2)
