"""The closed loop of `sim` over many cases at once: `simulate_batch`.

Each case is a RunInputs (scenario, preset, robot the controllers read,
plant). Cases whose presets share a structure (core.batch_control.
structure_key) run in lockstep as the lanes of one batch, each lane with
its own scenario, plant and preset values, sharing no state: numpy arrays,
stepped by compiled loops over the lanes where numba is installed
(CompiledBatchPlant, core/batch_kernels.py) and by numpy alone otherwise.
Each lane's metrics equal the scalar `sim` of the same case (test_batch_sim
pins this to 1e-6 m, on both paths).
"""
import math
import time
from dataclasses import dataclass

import numpy as np

from hfuzzy_nav.core.batch_control import (BatchDeadReckoning, RefSample, make_batch_steering,
                                           make_batch_velocity_controller, structure_key)
from hfuzzy_nav.core.reference import PathReference, SampledReference
from hfuzzy_nav.core.batch_metrics import tracking_metrics_batch
from hfuzzy_nav.sim.simulate import RunInputs
from sim_plant.batch_dynamics import BatchPlant
from sim_plant import batch_dynamics_kernel as plant_kernels
from sim_plant.batch_encoders import BatchEncoders
from sim_plant.dynamics import PlantState

__all__ = ['BatchResult', 'RunInputs', 'simulate_batch', 'saturated_fraction']

MAX_LANES = 10_000        # per lockstep batch: the logs take 40 bytes per lane and sample
LOG_BLOCK = 32            # samples logged step-major, then moved lane-major in one copy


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


SPLIT_BY_VALUES_LANES = 200   # lanes of one preset object that earn a batch of their own


def plan_batches(cases, max_lanes=MAX_LANES, workers=1):
    """Lists of case indices, each one lockstep batch. Cases group by
    structure; a group splits by preset object when every such part has
    SPLIT_BY_VALUES_LANES lanes (shared values take a cheaper path), then
    into at most max_lanes lanes, and into `workers` parts of equal size."""
    groups = {}
    for i, case in enumerate(cases):
        groups.setdefault((structure_key(case.preset), case.plant.plant_step_s), []).append(i)
    batches = []
    for indices in groups.values():
        by_preset = {}
        for i in indices:
            by_preset.setdefault(id(cases[i].preset), []).append(i)
        parts = (list(by_preset.values())
                 if min(map(len, by_preset.values())) >= SPLIT_BY_VALUES_LANES else [indices])
        for part in parts:
            # Lanes of one plant side by side (the plant steps each run of them with one dgemm),
            # plants in the order they first appear: the same on every run and machine.
            first = {}
            for i in part:
                first.setdefault(cases[i].plant, len(first))
            part = sorted(part, key=lambda i: (first[cases[i].plant], i))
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
        # imports this module and loads the compiled kernels once (warm_kernels), so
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


def run_lanes(cases):
    """(metrics dicts, saturated fractions) of cases that share a structure."""
    presets = [c.preset for c in cases]
    robots = [c.robot for c in cases]
    plants = [c.plant for c in cases]
    ts = presets[0].sample_time_s
    substeps = _check_step(ts, plants[0].plant_step_s)
    tables = [scenario_table(c.scenario, ts) for c in cases]
    n_lanes = len(cases)
    unique = {id(t): t for t in tables}
    order = list(unique)
    g_of = np.array([order.index(id(t)) for t in tables])
    n_lane = np.array([t.n for t in tables])
    n_max = int(n_lane.max())
    # The reference tables of all scenarios, stacked: lane k reads row g_of[k] * n_max + step.
    ref = np.empty((len(order), n_max, 7))
    for g, tid in enumerate(order):
        t = unique[tid]
        ref[g, :t.n, :5] = t.rows
        ref[g, t.n:, :5] = t.rows[-1]
    ref[:, :, 5], ref[:, :, 6] = np.cos(ref[:, :, 2]), np.sin(ref[:, :, 2])
    ref_flat = [np.ascontiguousarray(ref[:, :, c]).ravel() for c in range(7)]
    ref_base = g_of * n_max
    position = np.array([t.position_mode for t in tables])
    all_position, any_position = bool(position.all()), bool(position.any())

    poses = [c.scenario.initial_pose for c in cases]
    cls = plant_kernels.CompiledBatchPlant if plant_kernels.AVAILABLE else BatchPlant
    plant = cls(plants, [PlantState(x_m=p[0], y_m=p[1], theta_rad=p[2]) for p in poses])
    encoders = BatchEncoders(plants)
    odom = BatchDeadReckoning([r.wheel_radius_m for r in robots], [r.half_track_m for r in robots],
                              presets[0].odometry_integration, [p[0] for p in poses],
                              [p[1] for p in poses], [p[2] for p in poses])
    steering = make_batch_steering(presets, [t.sampled for t in tables]) if any_position else None
    supply = np.array([r.supply_voltage_V for r in robots])
    velocity = make_batch_velocity_controller(presets, supply, [r.wheel_radius_m for r in robots],
                                              [r.half_track_m for r in robots])
    logs = np.empty((5, n_lanes, n_max))      # lane-major: the metrics read rows
    block = np.empty((LOG_BLOCK, 5, n_lanes))  # step-major, moved into logs a block at a time
    sat_count = np.zeros(n_lanes)
    for k in range(n_max):
        left, right = encoders.read(plant.left_wheel_rad, plant.right_wheel_rad)
        v_m, w_m = odom.update(left, right, ts)
        at = ref_base + k
        r = RefSample(*(arr.take(at) for arr in ref_flat))
        if steering is not None:
            v_d, w_d = steering.command(odom, r)
            if not all_position:
                v_d, w_d = np.where(position, v_d, r.v), np.where(position, w_d, r.w)
        else:
            v_d, w_d = r.v, r.w
        u_l, u_r = velocity.step(v_d, w_d, v_m, w_m)
        row = block[k % LOG_BLOCK]
        row[0], row[1], row[2], row[3], row[4] = (plant.x_m, plant.y_m, plant.theta_rad,
                                                  plant.v_mps, plant.w_radps)
        if k % LOG_BLOCK == LOG_BLOCK - 1 or k == n_max - 1:
            k0 = k - k % LOG_BLOCK
            logs[:, :, k0:k + 1] = block[:k + 1 - k0].transpose(1, 2, 0)
        at_supply = (np.abs(u_l) >= supply) | (np.abs(u_r) >= supply)
        sat_count += at_supply & (k < n_lane)
        plant.step(u_l, u_r, substeps=substeps)
    metrics = [None] * n_lanes
    for g, tid in enumerate(order):
        t = unique[tid]
        lanes = np.nonzero(g_of == g)[0]
        if lanes.size == n_lanes:       # one scenario: views, no copies
            x, y, th, v, w = (logs[c, :, :t.n] for c in range(5))
        else:
            x, y, th, v, w = (logs[c, lanes, :t.n] for c in range(5))
        for lane, m in zip(lanes, tracking_metrics_batch(t.times, x, y, th, v, w, t.sampled)):
            metrics[lane] = m
    return metrics, sat_count / n_lane


def warm_kernels():
    """One tiny run, so that the compiled kernels it uses are loaded (or compiled
    and cached) in this process and in every process forked from it."""
    import dataclasses
    from hfuzzy_nav.core.presets import load_preset
    from hfuzzy_nav.core.scenarios import load_scenario
    from hfuzzy_nav.core.robot import load_robot
    sc = load_scenario('s_curve')
    sc = dataclasses.replace(sc, duration_s=0.05)
    robot = load_robot()
    run_lanes([RunInputs(sc, load_preset('paper'), robot, robot)] * 2)
