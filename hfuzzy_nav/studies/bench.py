"""Benchmarks that print figures: the robustness matrix of every controller
on every scenario under plant perturbations it was not tuned for, and the
compute costs (fuzzy evaluation against simpful, plant step, real-time
factors, the node graph's loop latency, the recorder's throughput)."""
import copy
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from hfuzzy_nav.core.presets import BUILTIN_PRESETS, load_preset
from hfuzzy_nav.core.scenarios import builtin_scenarios, load_scenario
from hfuzzy_nav.sim.simulate import run_closed_loop

CONTROLLERS = BUILTIN_PRESETS   # paper, paper_fitted, enhanced, kanayama, pure_pursuit


def perturbations(base):
    """name -> plant overrides, derived from the nominal robot mapping `base`."""
    return {
        'nominal': {},
        'payload +50 kg': {'payload_kg': base['payload_kg'] + 50.0},
        'motors swapped': {'left_motor': copy.deepcopy(base['right_motor']),
                           'right_motor': copy.deepcopy(base['left_motor'])},
        'friction x2': {'viscous_friction_Nms_per_rad': 2 * base['viscous_friction_Nms_per_rad'],
                        'coulomb_friction_Nm': 2 * base['coulomb_friction_Nm']},
        'encoder 512 ticks + noise': {'encoder_ticks_per_rev': 512, 'encoder_noise_std_rad': 0.001},
        'lateral slope 3 deg': {'slope_rad': 0.05, 'slope_downhill_direction_rad': -math.pi / 2},
        'wheel slip 8 % / 3 %': {'left_slip_ratio': 0.08, 'right_slip_ratio': 0.03},
    }


class Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total, label):
        self.total, self.label, self.done = total, label, 0
        self.t0 = time.monotonic()

    def step(self, what=''):
        self.done += 1
        width = 30
        filled = int(width * self.done / self.total)
        elapsed = time.monotonic() - self.t0
        sys.stderr.write(f'\r{self.label} [{"#" * filled}{"." * (width - filled)}] '
                         f'{self.done}/{self.total} {elapsed:5.1f} s {what[:40]:<40}')
        if self.done == self.total:
            sys.stderr.write('\n')
        sys.stderr.flush()


def control_matrix(controllers=CONTROLLERS, scenarios=None, progress=True, start_offset=None):
    """[{controller, scenario, case, metrics}] for every combination. start_offset
    (dx_m, dy_m, dtheta_rad) moves every scenario's start (rounding sensitivity)."""
    from hfuzzy_nav.core.robot import load_robot, load_robot_dict
    from hfuzzy_nav.core.config import deep_merge
    base, _ = load_robot_dict()
    model = load_robot()     # what the controllers read; the cases perturb only the plant
    cases = perturbations(base)
    scenarios = scenarios or builtin_scenarios()
    presets = {c: load_preset(c) for c in controllers}
    bar = Progress(len(controllers) * len(scenarios) * len(cases), 'bench control') if progress else None
    rows = []
    for name in scenarios:
        sc = load_scenario(name)
        if start_offset:
            sc = offset_start(sc, start_offset)
        for case, overrides in cases.items():
            plant = load_robot(overrides=deep_merge(sc.plant_overrides, overrides))
            for c in controllers:
                m = run_closed_loop(sc, presets[c], model, plant).metrics
                rows.append({'controller': c, 'scenario': name, 'case': case, 'metrics': m})
                if bar:
                    bar.step(f'{name} / {case} / {c}')
    return rows, list(cases)


def offset_start(scenario, offset):
    """The scenario with its start pose moved by offset (dx_m, dy_m, dtheta_rad)."""
    import dataclasses
    return dataclasses.replace(scenario, initial_pose=tuple(
        a + b for a, b in zip(scenario.initial_pose, offset)))


def case_means(rows, cases, controllers=CONTROLLERS):
    """{case: {controller: mean over the scenarios of the max position error}}."""
    scenarios = sorted({r['scenario'] for r in rows})
    by = {(r['scenario'], r['case'], r['controller']): r['metrics'] for r in rows}
    return {case: {c: statistics.mean(by[(s, case, c)]['max_position_error_m'] for s in scenarios)
                   for c in controllers} for case in cases}


def matrix_markdown(rows, cases, controllers=CONTROLLERS):
    """The full table (per scenario and case) and a summary over scenarios."""
    def cell(m):
        return (f"{m['max_position_error_m']:.3f} / {m['rms_position_error_m']:.3f} / "
                f"{m['max_orientation_error_rad']:.3f}")

    by = {(r['scenario'], r['case'], r['controller']): r['metrics'] for r in rows}
    scenarios = sorted({r['scenario'] for r in rows})
    lines = ['### Summary: mean over the scenarios of the max position error (m); best in bold', '',
             '| case | ' + ' | '.join(controllers) + ' |',
             '|---' * (len(controllers) + 1) + '|']
    for case, means in case_means(rows, cases, controllers).items():
        best = min(means.values())
        lines.append(f'| {case} | ' + ' | '.join(
            (f'**{means[c]:.3f}**' if means[c] == best else f'{means[c]:.3f}') for c in controllers) + ' |')
    lines += ['', '### Every run: max position error / RMS position error (m) / max orientation '
              'error (rad)', '', '| scenario | case | ' + ' | '.join(controllers) + ' |',
              '|---' * (len(controllers) + 2) + '|']
    for s in scenarios:
        for case in cases:
            lines.append(f'| {s} | {case} | ' + ' | '.join(cell(by[(s, case, c)]) for c in controllers) + ' |')
    return '\n'.join(lines) + '\n'


def matrix_plot(rows, cases, path, controllers=CONTROLLERS):
    from hfuzzy_nav.reports.plots import pyplot, save_figure
    plt = pyplot()
    means = case_means(rows, cases, controllers)
    fig, ax = plt.subplots(figsize=(11, 5))
    width = 0.8 / len(controllers)
    x = np.arange(len(cases))
    for k, c in enumerate(controllers):
        ax.bar(x + (k - (len(controllers) - 1) / 2) * width, [means[case][c] for case in cases],
               width, label=c)
    ax.set_xticks(x)
    ax.set_xticklabels(cases, rotation=20, ha='right')
    ax.set_yscale('log')
    ax.set_ylabel('max position error, mean over scenarios (m)')
    ax.set_title('Robustness: controllers on perturbed plants they were not tuned for')
    ax.legend()
    ax.grid(True, axis='y', alpha=0.3)
    return save_figure(fig, path)


def bench_control(out_dir):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, cases = control_matrix()
    md = matrix_markdown(rows, cases)
    (out / 'control_matrix.md').write_text('# hfuzzy-nav bench control\n\n' + md)
    (out / 'control_matrix.json').write_text(json.dumps(rows, indent=1) + '\n')
    png = matrix_plot(rows, cases, out / 'control_matrix.png')
    return md, [out / 'control_matrix.md', out / 'control_matrix.json', png]


# ---------------------------------------------------------------- compute

def _best_of(fn, repeat=3):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def simpful_system(system):
    """The same FS in simpful (crisp Sugeno consequents), for the comparison."""
    import io
    import contextlib
    import simpful as sf
    with contextlib.redirect_stdout(io.StringIO()):
        fs = sf.FuzzySystem(show_banner=False, verbose=False,
                            operators=['AND_PRODUCT'] if system.inference == 'product' else None)
    for var, ts in (('row', system.rows), ('col', system.columns)):
        sets = []
        last = len(ts.abc) - 1
        for k, (name, (a, b, c)) in enumerate(zip(ts.names, ts.abc)):
            if k == 0:
                mf = sf.Trapezoidal_MF(ts.lo - 2.0, ts.lo - 1.0, b, c)
            elif k == last:
                mf = sf.Trapezoidal_MF(a, b, ts.hi + 1.0, ts.hi + 2.0)
            else:
                mf = sf.Triangular_MF(a, b, c)
            sets.append(sf.FuzzySet(function=mf, term=name))
        fs.add_linguistic_variable(var, sf.LinguisticVariable(sets, universe_of_discourse=[ts.lo, ts.hi]))
    rules = []
    for o, grid in enumerate(system.centres):
        for i, rt in enumerate(system.rows.names):
            for j, ct in enumerate(system.columns.names):
                term = f'o{o}_{i}_{j}'
                fs.set_crisp_output_value(term, grid[i][j])
                rules.append(f'IF (row IS {rt}) AND (col IS {ct}) THEN (out{o} IS {term})')
    fs.add_rules(rules)
    outputs = [f'out{o}' for o in range(len(system.centres))]

    def evaluate(r, c):
        fs.set_variable('row', min(max(r, system.rows.lo), system.rows.hi))
        fs.set_variable('col', min(max(c, system.columns.lo), system.columns.hi))
        res = fs.Sugeno_inference(outputs)
        return tuple(res[o] for o in outputs)
    return evaluate


def fuzzy_figures(n_scalar=20000, n_batch=100_000, n_simpful=300):
    system = load_preset('paper').steering_system
    rng = np.random.default_rng(5)
    rows = rng.uniform(system.rows.lo, system.rows.hi, n_batch)
    cols = rng.uniform(0.0, 1.0, n_batch)
    pairs = list(zip(rows[:n_scalar].tolist(), cols[:n_scalar].tolist()))
    ev = system.evaluate

    def scalar():
        for r, c in pairs:
            ev(r, c)
    scalar_us = _best_of(scalar) / n_scalar * 1e6
    from hfuzzy_nav.sim.compiled import compile_formulas
    compile_formulas()
    system.evaluate_many(rows[:10], cols[:10])     # compiled (or loaded) before the timing
    batch_us = _best_of(lambda: system.evaluate_many(rows, cols)) / n_batch * 1e6
    out = {'fs_scalar_us': scalar_us, 'fs_batch_us': batch_us}
    try:
        sim = simpful_system(system)
    except ImportError:
        out.update(simpful_us=None, speedup_vs_simpful=None)
    else:
        check = pairs[:n_simpful]
        worst = max(abs(a - b) for r, c in check[:50] for a, b in zip(sim(r, c), ev(r, c)))
        if worst > 1e-9:
            raise RuntimeError(f'simpful disagrees with the engine by {worst}: not the same system')
        simpful_us = _best_of(lambda: [sim(r, c) for r, c in check], repeat=2) / n_simpful * 1e6
        out.update(simpful_us=simpful_us, speedup_vs_simpful=simpful_us / scalar_us)
    return out


def plant_figures(n=20000):
    from sim_plant.dynamics import DiffDrivePlant
    from hfuzzy_nav.core.robot import load_robot
    plant = DiffDrivePlant(load_robot())
    step = plant.step

    def run():
        for k in range(n):
            step(6.0, 5.0)
    return {'plant_step_us': _best_of(run) / n * 1e6}


def real_time_factors():
    from hfuzzy_nav.core.robot import load_robot
    preset = load_preset('paper')
    out = {}
    for name in builtin_scenarios():
        sc = load_scenario(name)
        plant = load_robot(overrides=sc.plant_overrides)
        out[name] = max(run_closed_loop(sc, preset, load_robot(), plant).metrics['real_time_factor']
                        for _ in range(3))
    return out


BATCH_LANES = (1_000, 10_000)


def batch_cases(n, scenario='s_curve', controller='paper'):
    """n lanes of one scenario and preset, each on a plant of its own: payload
    0 to 50 kg and Coulomb friction 0.5 to 1.0 N m spread over the lanes."""
    import dataclasses
    from hfuzzy_nav.core.robot import load_robot
    from hfuzzy_nav.sim.simulate import RunInputs
    sc = load_scenario(scenario)
    preset = load_preset(controller)
    robot = load_robot()
    plant = load_robot(overrides=sc.plant_overrides)
    return [RunInputs(sc, preset, robot, dataclasses.replace(
        plant, payload_kg=50.0 * k / max(1, n - 1), coulomb_friction_Nm=0.5 + 0.5 * ((k * 7) % n) / n))
        for k in range(n)]


def batch_figures(lane_counts=BATCH_LANES, workers=2):
    """Aggregate simulated seconds per wall second of simulate_batch (the
    whole call: building the plants, the loop, the metrics), on `workers`
    processes and on one, against the scalar loop on the same case."""
    from hfuzzy_nav.sim.batch_sim import simulate_batch
    out = {'batch_sim_real_time_factor': {}, 'batch_sim_real_time_factor_1_process': {},
           'batch_sim_workers': workers}
    for n in lane_counts:
        cases = batch_cases(n)
        out['batch_sim_real_time_factor'][str(n)] = simulate_batch(cases, workers=workers).real_time_factor
        out['batch_sim_real_time_factor_1_process'][str(n)] = simulate_batch(cases).real_time_factor
    one = batch_cases(1)[0]
    out['scalar_sim_real_time_factor'] = max(
        run_closed_loop(one.scenario, one.preset, one.robot, one.plant).metrics['real_time_factor']
        for _ in range(3))
    top = str(max(lane_counts))
    out['batch_sim_speedup_vs_scalar'] = (out['batch_sim_real_time_factor'][top]
                                          / out['scalar_sim_real_time_factor'])
    return out


def graph_figures(duration_s=60.0, log_dir=None):
    from hfuzzy_nav.launching.launcher import Launch
    launch = Launch('s_curve', duration_s=duration_s, log_dir=log_dir, progress=lambda m: None)
    result = launch.run()
    st = result['plant']
    return {'graph_latency_p50_ms': st.get('latency_p50_ms'),
            'graph_latency_p99_ms': st.get('latency_p99_ms'),
            'graph_latency_max_ms': st.get('latency_max_ms'),
            'graph_cycles': st.get('replies'), 'graph_rates_hz': result['rates_hz']}


def recorder_figures(rate_hz=2000.0, seconds=5.0, work_dir=None):
    """Publish JointState messages at `rate_hz` to a recorder process; count what it kept."""
    import os
    import signal
    import subprocess
    import tempfile
    import rclpy
    from sensor_msgs.msg import JointState
    from hfuzzy_nav.bags.bag import BagReader
    from hfuzzy_nav.ros.qos import CONTROL_QOS
    work = Path(work_dir or tempfile.mkdtemp(prefix='hfuzzy_bench_'))
    bag = work / 'recorder_bench'
    log = open(work / 'recorder.log', 'wb')
    proc = subprocess.Popen([sys.executable, '-m', 'hfuzzy_nav.ros.recorder', '--ros-args',
                             '-p', f'output:={bag}', '-p', 'topics:=[bench_stream]'],
                            stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ))
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('recorder_bench', context=context)
    pub = node.create_publisher(JointState, 'bench_stream', CONTROL_QOS)
    try:
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f'recorder did not subscribe (log: {work / "recorder.log"})')
            time.sleep(0.05)
        time.sleep(0.5)
        msg = JointState()
        msg.name = ['left_wheel_joint', 'right_wheel_joint']
        sent = 0
        t0 = time.monotonic()
        period = 1.0 / rate_hz
        while time.monotonic() - t0 < seconds:
            target = t0 + sent * period
            now = time.monotonic()
            if now < target:
                time.sleep(target - now)
            msg.position = [float(sent), float(sent)]
            pub.publish(msg)
            sent += 1
        elapsed = time.monotonic() - t0
        time.sleep(1.0)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
        log.close()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    recorded = BagReader(bag).counts().get('/bench_stream', 0)
    return {'recorder_msgs_per_s': recorded / elapsed, 'recorder_sent': sent,
            'recorder_recorded': recorded, 'recorder_lost': sent - recorded}


def recorder_sweep(rates_hz=(1000.0, 2000.0, 5000.0, 10000.0), seconds=4.0):
    """The highest offered rate the recorder kept in full, and the first it did not."""
    best, trials = None, []
    for rate in rates_hz:
        r = recorder_figures(rate, seconds)
        trials.append(dict(r, offered_hz=rate))
        if r['recorder_lost']:
            break
        best = r
    out = dict(best or trials[-1])
    out['recorder_trials'] = trials
    if best is None:
        out['recorder_msgs_per_s'] = None
    return out


def bench_compute(graph=True, graph_duration_s=60.0, progress=print, batch_lanes=BATCH_LANES):
    figures = {}
    progress('fuzzy steering: scalar, compiled batch, simpful ...')
    figures.update(fuzzy_figures())
    progress('plant step ...')
    figures.update(plant_figures())
    progress('in-process real-time factors ...')
    rtf = real_time_factors()
    figures['real_time_factors'] = rtf
    figures['s_curve_real_time_factor'] = rtf['s_curve']
    progress(f'batch simulator: {" and ".join(f"{n:,}" for n in batch_lanes)} lanes of the s_curve ...')
    figures.update(batch_figures(batch_lanes))
    if graph:
        progress(f'node graph: {graph_duration_s:.0f} s of the s_curve at 100 Hz over DDS ...')
        figures.update(graph_figures(graph_duration_s))
        progress('recorder throughput: 1,000 to 10,000 msgs/s until one is lost ...')
        figures.update(recorder_sweep())
    else:
        figures.update(graph_latency_p50_ms=None, graph_latency_p99_ms=None, recorder_msgs_per_s=None)
    return figures


TARGETS = (('fs_scalar_us', '<=', 3.0), ('speedup_vs_simpful', '>=', 300.0),
           ('fs_batch_us', '<=', 0.2), ('s_curve_real_time_factor', '>=', 300.0),
           ('batch_sim_real_time_factor_10000', '>=', 30_000.0), ('graph_latency_p99_ms', '<=', 5.0))


def format_compute(f):
    lines = ['hfuzzy-nav bench compute']
    def num(v, fmt):
        return 'n/a' if v is None else format(v, fmt)
    lines.append(f"  fuzzy steering, scalar         {num(f['fs_scalar_us'], '.2f')} us per evaluation")
    lines.append(f"  fuzzy steering, compiled batch {num(f['fs_batch_us'], '.3f')} us per evaluation (100,000)")
    lines.append(f"  simpful, same system           {num(f.get('simpful_us'), '.0f')} us per evaluation")
    lines.append(f"  speed-up over simpful          {num(f.get('speedup_vs_simpful'), '.0f')}x")
    lines.append(f"  plant step                     {num(f['plant_step_us'], '.2f')} us")
    for name, r in f['real_time_factors'].items():
        lines.append(f'  real-time factor {name:<14} {r:.0f}x')
    if f.get('graph_latency_p99_ms') is not None:
        lines.append(f"  graph joint_states->wheel_voltages p50 {f['graph_latency_p50_ms']:.2f} ms, "
                     f"p99 {f['graph_latency_p99_ms']:.2f} ms, max {f['graph_latency_max_ms']:.2f} ms "
                     f"over {f['graph_cycles']} cycles")
    if f.get('recorder_msgs_per_s') is not None:
        lines.append(f"  recorder                       {f['recorder_msgs_per_s']:.0f} msgs/s sustained, "
                     f"{f['recorder_lost']} of {f['recorder_sent']} lost")
        for t in f.get('recorder_trials', []):
            lines.append(f"    offered {t['offered_hz']:7.0f}/s: kept {t['recorder_recorded']} of "
                         f"{t['recorder_sent']} ({t['recorder_msgs_per_s']:.0f}/s)")
    if f.get('batch_sim_real_time_factor'):
        for n, r in f['batch_sim_real_time_factor'].items():
            one = f['batch_sim_real_time_factor_1_process'][n]
            lines.append(f"  batch simulator, {int(n):>6,} lanes {r:8.0f}x real time on {f['batch_sim_workers']} "
                         f"processes, {one:.0f}x on 1 (s_curve, a plant per lane)")
        lines.append(f"  batch vs scalar loop (same case) {f['batch_sim_speedup_vs_scalar']:.0f}x "
                     f"(scalar {f['scalar_sim_real_time_factor']:.0f}x real time)")
    lines.append('  targets:')
    for key, op, target in TARGETS:
        v = f.get(key)
        if key.startswith('batch_sim_real_time_factor_'):
            v = (f.get('batch_sim_real_time_factor') or {}).get(key.rsplit('_', 1)[1])
        ok = None if v is None else (v <= target if op == '<=' else v >= target)
        mark = 'n/a' if ok is None else 'met' if ok else 'MISSED'
        lines.append(f'    {key} {op} {target}: {num(v, ".3g")} ({mark})')
    return '\n'.join(lines)


def control_command(out_dir):
    """`hfuzzy-nav bench control`: the matrix, printed and written."""
    md, paths = bench_control(out_dir)
    print(md)
    for p in paths:
        print(f'written: {p}')


def compute_command(out_dir, json_path=None, graph=True, graph_duration_s=60.0,
                    batch_lanes=BATCH_LANES):
    """`hfuzzy-nav bench compute`: the figures, printed and written as .json and .txt."""
    from hfuzzy_nav.core.errors import HfuzzyError
    from hfuzzy_nav.reports.result_files import write_json
    if not 1.0 <= graph_duration_s <= 3600.0:
        raise HfuzzyError(f'--graph-duration: must be in [1, 3600] s, got {graph_duration_s}')
    if not all(1 <= n <= 100_000 for n in batch_lanes):
        raise HfuzzyError(f'--batch-lanes: each must be in [1, 100000], got {batch_lanes}')
    figures = bench_compute(graph=graph, graph_duration_s=graph_duration_s, batch_lanes=batch_lanes)
    text = format_compute(figures)
    print(text)
    out = Path(json_path or f'{out_dir}/compute.json')
    write_json(out, figures)
    out.with_suffix('.txt').write_text(text + '\n')
    print(f'written: {out}')


def faults_command(out_dir):
    """`hfuzzy-nav bench faults`: the fault campaign, printed and written as .md and .json."""
    import os
    from hfuzzy_nav.studies.faults import format_rows, run_campaign
    from hfuzzy_nav.reports.result_files import write_json, write_text
    # Hostile messages go out: on a domain of this run's own, and this machine only.
    os.environ['ROS_DOMAIN_ID'] = str(100 + os.getpid() % 100)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    rows = run_campaign(progress=lambda m: print(m, file=sys.stderr))
    table = format_rows(rows)
    print(table)
    out = Path(out_dir)
    write_json(out / 'faults.json', rows)
    write_text(out / 'faults.md', '# hfuzzy-nav bench faults\n\n' + table + '\n')
    print(f'written: {out / "faults.md"}')
