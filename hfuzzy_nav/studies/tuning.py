"""`hfuzzy-nav tune`: a preset's tunable keys (PRESET_SCHEMA's `tune` ranges,
`core.presets.tunable_keys`) searched by Optuna's TPE sampler, the trials run
on a Dask cluster (a local one, or `--scheduler ADDRESS`).

The objective, to minimise: the mean over the tuning scenarios x plant cases
(`bench.perturbations`, by name) of

    max_position_error_m + SATURATION_PENALTY_M x saturated_fraction

saturated_fraction being the share of control samples with a wheel command at
the supply voltage. SATURATION_PENALTY_M = 0.5 m per unit share: a controller
at the supply has no authority left for a disturbance it has not met, so
saturation is charged rather than forbidden; 10 % of a run at the rails costs
5 cm, more than the whole max error of a well-tuned run (measured: 3 mm to
3 cm on the tuning set), so the tuner does not buy millimetres with bang-bang
voltages, while a run that really loses the path (0.3 m) still ranks by its
error.

Determinism: the study lives in the client (in-memory storage,
TPESampler(seed)), and trials are asked in rounds of a fixed size B (not tied
to the worker count); a round's trials are split, in order, into cluster tasks
of K trials (`--per-task`, default 4), each a pure function (`evaluate_trials`:
the presets as data, scenario and case names, the robot file) that runs its K
trials x scenarios x cases as the lanes of one simulate_batch call, and the
results are told in trial order once the round is in. The same seed, trials,
B and K give the same trials, the same simulate_batch calls and the same best
value on one worker, two, or a remote cluster. (K trials per call, because the
batch simulator's cost grows far slower than its lanes: bench/compute.txt.)
The first trial is the untuned preset itself (its values enqueued, where they
lie in the ranges), so the best is never worse than the untuned preset on the
tuning set.

The workers must import this package (the same venv) and read the robot file
at the same path; the preset travels as data."""
import contextlib
import copy
import dataclasses
import logging
import math
import os
import sys
import time
import warnings
from pathlib import Path

from hfuzzy_nav.core.config import deep_merge
from hfuzzy_nav.core.errors import ConfigError, HfuzzyError
from hfuzzy_nav.core.presets import (ControllerPreset, load_preset, load_preset_dict, preset_path,
                                     tunable_keys)
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.core.schema import flatten, unflatten

SATURATION_PENALTY_M = 0.5
OBJECTIVE = (f'mean over the scenarios x cases of max_position_error_m + {SATURATION_PENALTY_M:g} m '
             'x saturated_fraction (the share of control samples with a wheel command at the '
             'supply voltage)')
DEFAULT_SCENARIOS = ('s_curve', 'left_turn', 'circle')
DEFAULT_CASES = ('nominal', 'payload +50 kg', 'motors swapped')
HELD_OUT_SCENARIOS = ('figure_eight', 'square', 'slalom')
DEFAULT_TRIALS = 64
DEFAULT_BATCH = 8
DEFAULT_PER_TASK = 4     # trials per cluster task: the lanes of one simulate_batch call
DEFAULT_WORKERS = 2
MAX_TRIALS = 100_000
MAX_BATCH = 1024
MAX_WORKERS = 256


# ---------------------------------------------------------------- the objective

def cell_objective(max_position_error_m, saturated_fraction):
    """One scenario x case's share of the objective."""
    return max_position_error_m + SATURATION_PENALTY_M * saturated_fraction


def objective(cells):
    """The mean of cell_objective over cells [{max_position_error_m, saturated_fraction}]."""
    if not cells:
        raise ValueError('no cells')
    return math.fsum(cell_objective(c['max_position_error_m'], c['saturated_fraction'])
                     for c in cells) / len(cells)


def all_cases(robot_file=None):
    """{case name: plant overrides} of bench.perturbations on the robot file's mapping."""
    from hfuzzy_nav.studies.bench import perturbations
    from hfuzzy_nav.core.robot import load_robot_dict
    return perturbations(load_robot_dict(robot_file)[0])


def case_overrides(names, robot_file=None, what='--cases'):
    """[(name, plant overrides)] of the named cases, in order."""
    cases = all_cases(robot_file)
    out = []
    for name in names:
        if name not in cases:
            raise HfuzzyError(f'{what}: unknown case {name!r}; known: '
                              + ', '.join(repr(c) for c in cases))
        out.append((name, cases[name]))
    return out


def check_scenarios(names, what='--scenarios'):
    if not names:
        raise HfuzzyError(f'{what}: name at least one scenario')
    for name in names:
        if load_scenario(name).mode != 'position':
            raise HfuzzyError(f'{what}: {name} is a velocity-mode scenario: the steering law '
                              'is not used there, nothing to tune')
    return list(names)


def _failure(error, wall):
    return {'value': None, 'error': error, 'cells': [], 'wall_time_s': wall}


def evaluate_many(preset_datas, cells, robot_file=None, sources=None, start_offset_m=0.0):
    """Pure: every preset of `preset_datas` (mappings as load_preset_dict gives; one
    structure) on every cell [(scenario name, case label, plant overrides)], all the runs
    in one simulate_batch call (its lanes). One result per preset, in order: {'value':
    objective, 'error': None, 'cells': [...], 'wall_time_s': the call's}, or value None and
    the error when the preset is refused (ConfigError) or one of its runs is not finite.
    start_offset_m moves every scenario's start along x (rounding_spread)."""
    from hfuzzy_nav.sim.batch_sim import RunInputs, simulate_batch
    from hfuzzy_nav.core.robot import load_robot_dict, robot_from_dict
    t0 = time.perf_counter()
    sources = sources or [f'preset {k}' for k in range(len(preset_datas))]
    presets, errors = [], []
    for data, source in zip(preset_datas, sources):
        try:
            presets.append(ControllerPreset(copy.deepcopy(data), source))
            errors.append(None)
        except ConfigError as exc:
            presets.append(None)
            errors.append(str(exc))
    base, path = load_robot_dict(robot_file)
    model = robot_from_dict(base, path)     # what the controllers read; the cases perturb the plant
    scenarios = {name: load_scenario(name) for name in dict.fromkeys(c[0] for c in cells)}
    if start_offset_m:
        scenarios = {name: dataclasses.replace(sc, initial_pose=(
            sc.initial_pose[0] + start_offset_m,) + tuple(sc.initial_pose[1:]))
            for name, sc in scenarios.items()}
    plants = [robot_from_dict(deep_merge(base, deep_merge(scenarios[s].plant_overrides, ov)),
                              f'{path} with {label}') for s, label, ov in cells]
    runs = [RunInputs(scenarios[s], preset, model, plant)
            for preset in presets if preset is not None
            for (s, _, _), plant in zip(cells, plants)]
    try:
        batch = simulate_batch(runs) if runs else None
    except HfuzzyError as exc:
        return [_failure(errors[k] or str(exc), time.perf_counter() - t0)
                for k in range(len(presets))]
    wall = time.perf_counter() - t0
    out, lane = [], 0
    for preset, error in zip(presets, errors):
        if preset is None:
            out.append(_failure(error, wall))
            continue
        mine = []
        for (scenario, label, _), k in zip(cells, range(lane, lane + len(cells))):
            m, sat = batch.metrics[k], float(batch.saturated_fraction[k])
            err = m['max_position_error_m']
            if error is None and (err is None or not math.isfinite(err)):
                error = f'{scenario} / {label}: max_position_error_m is {err}'
            mine.append({'scenario': scenario, 'case': label, 'max_position_error_m': err,
                         'rms_position_error_m': m['rms_position_error_m'],
                         'max_orientation_error_rad': m['max_orientation_error_rad'],
                         'saturated_fraction': sat,
                         'objective': None if error else cell_objective(err, sat)})
        lane += len(cells)
        out.append(_failure(error, wall) if error else
                   {'value': objective(mine), 'error': None, 'cells': mine, 'wall_time_s': wall})
    return out


def named_cells(scenarios, cases, robot_file=None):
    """[(scenario, case name, plant overrides)] of scenarios x bench.perturbations names."""
    overrides = case_overrides(cases, robot_file)
    return [(s, name, ov) for s in scenarios for name, ov in overrides]


def evaluate_trials(preset_datas, scenarios, cases, robot_file=None, sources=None):
    """Pure, what a cluster task runs: evaluate_many over scenarios x cases (names)."""
    return evaluate_many(preset_datas, named_cells(scenarios, cases, robot_file), robot_file,
                         sources)


def evaluate_cells(preset_data, cells, robot_file=None, source='preset'):
    """evaluate_many of one preset."""
    return evaluate_many([preset_data], cells, robot_file, [source])[0]


def evaluate_preset(preset_data, scenarios, cases, robot_file=None, source='preset'):
    """evaluate_trials of one preset."""
    return evaluate_trials([preset_data], scenarios, cases, robot_file, [source])[0]


def _spread_text(spread):
    return 'an unknown amount (a moved run failed)' if spread is None else f'up to {spread:.2g} m'


ROUNDING_OFFSET_M = 1e-12    # a start this much off: rounding's size, far below any tolerance
ROUNDING_WARN_M = 1e-6


def rounding_spread(preset_data, cells, reference_cells, robot_file=None):
    """The largest change of a cell's max position error when every start moves by
    +-ROUNDING_OFFSET_M: how far rounding alone can move the figures of this preset
    (at least; None when a moved run fails). A high-gain preset can be chaotic: then
    two implementations, or two builds of one, can be this far apart or further.
    Runs in the calling process (a few lanes)."""
    worst = 0.0
    for offset in (ROUNDING_OFFSET_M, -ROUNDING_OFFSET_M):
        moved = evaluate_many([preset_data], cells, robot_file, start_offset_m=offset)[0]
        if moved['error']:
            return None
        for a, b in zip(moved['cells'], reference_cells):
            worst = max(worst, abs(a['max_position_error_m'] - b['max_position_error_m']))
    return worst


# ---------------------------------------------------------------- the cluster

@contextlib.contextmanager
def dask_client(workers=DEFAULT_WORKERS, scheduler=None):
    """A distributed.Client: on `scheduler` (an address) if given, else on a LocalCluster of
    `workers` single-threaded worker processes (no dashboard). Closed on exit."""
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout='60s')
        except (OSError, TimeoutError, ValueError) as exc:
            raise HfuzzyError(f'--scheduler {scheduler}: cannot connect: {exc}') from None
        try:
            yield client
        finally:
            client.close()
        return
    check_count(workers, '--workers', MAX_WORKERS)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def cluster_text(client):
    workers = client.scheduler_info().get('workers', {})
    threads = sum(w.get('nthreads', 1) for w in workers.values())
    return f'{len(workers)} workers, {threads} threads, scheduler {client.scheduler.address}'


def check_count(n, what, high):
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= high:
        raise HfuzzyError(f'{what}: must be an integer in [1, {high}], got {n}')


# ---------------------------------------------------------------- the study

def _suggest(trial, key, param):
    lo, hi = param.tune
    if param.kind == 'integer':
        return trial.suggest_int(key, int(lo), int(hi), log=param.tune_log)
    return trial.suggest_float(key, lo, hi, log=param.tune_log)


def check_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise HfuzzyError(f'--seed: must be an integer in [0, 2^32 - 1], got {seed}')


def _num(value, fmt='.5f'):
    return 'n/a' if value is None else format(value, fmt)


def untuned_values(preset, keys):
    """{key: the preset's value} of the tunable keys (a term-set scale it leaves out: 1)."""
    return {key: preset.values.get(key, 1.0 if key.endswith('.scale') else None) for key, _ in keys}


def run_study(client, preset_name, scenarios=DEFAULT_SCENARIOS, cases=DEFAULT_CASES,
              trials=DEFAULT_TRIALS, batch=DEFAULT_BATCH, seed=0, robot_file=None,
              progress=None, per_task=DEFAULT_PER_TASK):
    """Tune `preset_name` (a built-in name or a preset file) on the cluster of `client`:
    rounds of `batch` trials, each round's split in order into cluster tasks of `per_task`
    trials (one simulate_batch call each). A JSON-able record of the study, plus
    'base_data' and 'tuned_data' (preset mappings)."""
    import optuna
    from optuna.trial import TrialState
    check_count(trials, '--trials', MAX_TRIALS)
    check_count(batch, '--batch', MAX_BATCH)
    check_count(per_task, '--per-task', MAX_BATCH)
    check_seed(seed)
    scenarios = check_scenarios(scenarios)
    cases = [name for name, _ in case_overrides(cases, robot_file)]
    if not cases:
        raise HfuzzyError('--cases: name at least one case')
    robot_file = str(Path(robot_file).resolve()) if robot_file else None
    say = progress or (lambda text: None)
    base_path = preset_path(preset_name, '--controller').resolve()
    base_data = load_preset_dict(base_path)
    base = ControllerPreset(base_data, base_path)
    keys = tunable_keys(base)
    untuned = untuned_values(base, keys)
    enqueued = {k: v for (k, p), v in zip(keys, untuned.values())
                if v is not None and p.tune[0] <= v <= p.tune[1]}
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.TPESampler(seed=seed, constant_liar=True)
    study = optuna.create_study(storage=optuna.storages.InMemoryStorage(), sampler=sampler,
                                direction='minimize', study_name=f'{base.name}-seed{seed}')
    if enqueued:
        study.enqueue_trial(enqueued, user_attrs={'untuned': True})
    say(f'tune {base.name}: {len(keys)} keys, {trials} trials in rounds of {batch} (tasks of '
        f'{per_task}), seed {seed}, {len(scenarios)} scenarios x {len(cases)} cases per trial, '
        f'on {cluster_text(client)}')
    records = []
    t0 = time.perf_counter()
    done = 0
    while done < trials:
        asked = [study.ask() for _ in range(min(batch, trials - done))]
        datas = []
        for trial in asked:
            params = {key: _suggest(trial, key, p) for key, p in keys}
            datas.append(deep_merge(base_data, unflatten(params)))
        sources = [f'{base.name} trial {trial.number}' for trial in asked]
        futures = [client.submit(evaluate_trials, datas[k:k + per_task], scenarios, cases,
                                 robot_file, sources[k:k + per_task], pure=False)
                   for k in range(0, len(asked), per_task)]
        results = [r for task in client.gather(futures) for r in task]
        for trial, result in zip(asked, results):
            if result['error'] is None:
                study.tell(trial, result['value'])
                state = 'COMPLETE'
            else:
                trial.set_user_attr('error', result['error'])
                study.tell(trial, state=TrialState.FAIL)
                state = 'FAIL'
            records.append(_record(trial.number, state, trial.params, result))
        done += len(asked)
        best = _best(records)
        rate = done / (time.perf_counter() - t0)
        say(f'  trials {done - len(asked)}-{done - 1}: best {best["value"]:.5f} (trial '
            f'{best["number"]}), {rate:.2f} trials/s' if best else
            f'  trials {done - len(asked)}-{done - 1}: every trial failed so far')
    wall = time.perf_counter() - t0
    best = _best(records)
    if best is None:
        raise HfuzzyError(f'tune {base.name}: all {trials} trials failed; the first: '
                          f'{records[0]["error"]}')
    untuned_value = records[0]['value'] if len(enqueued) == len(keys) else None
    if len(enqueued) != len(keys):   # a value outside its range: the untuned preset apart
        untuned_value = client.submit(evaluate_trials, [base_data], scenarios, cases, robot_file,
                                      [f'{base.name} untuned']).result()[0]['value']
    tuned_data = deep_merge(base_data, unflatten(best['params']))
    best['rounding_spread_m'] = rounding_spread(
        tuned_data, named_cells(scenarios, cases, robot_file), best['cells'], robot_file)
    if best['rounding_spread_m'] is None or best['rounding_spread_m'] > ROUNDING_WARN_M:
        say(f"tune {base.name}: WARNING: the best trial is sensitive to rounding: starts moved "
            f"by {ROUNDING_OFFSET_M:g} m move its max position error by "
            f"{_spread_text(best['rounding_spread_m'])}, so its figures hold to that at best "
            "(in `sim` too)")
    if untuned_value is not None and best['value'] > untuned_value:
        # Only when the untuned values lie outside the ranges (trial 0 was not the untuned preset).
        say(f'tune {base.name}: WARNING: no trial beat the untuned preset ({best["value"]:.5f} '
            f'against {untuned_value:.5f}): its values lie outside the tune ranges; the best '
            'trial is written all the same, compare before using it')
    return {
        'preset': base.name, 'base_file': str(base_path), 'objective': OBJECTIVE,
        'saturation_penalty_m': SATURATION_PENALTY_M, 'scenarios': scenarios, 'cases': cases,
        'robot_file': robot_file, 'seed': seed, 'trials': trials, 'batch': batch,
        'per_task': per_task,
        'sampler': 'optuna TPESampler(seed, constant_liar=True), in-memory storage, the untuned '
                   'preset enqueued as trial 0',
        'optuna_version': optuna.__version__, 'cluster': cluster_text(client),
        'keys': [{'key': k, 'low': p.tune[0], 'high': p.tune[1], 'log': p.tune_log,
                  'untuned': untuned[k]} for k, p in keys],
        'untuned_value': untuned_value, 'best': best,
        'failed_trials': sum(r['state'] == 'FAIL' for r in records),
        'wall_time_s': wall, 'trials_per_s': trials / wall if wall > 0 else None,
        'history': records, 'base_data': base_data, 'tuned_data': tuned_data,
    }


def _record(number, state, params, result):
    cells = result['cells']
    return {'number': number, 'state': state, 'value': result['value'], 'params': dict(params),
            'error': result['error'],
            'mean_max_position_error_m': (math.fsum(c['max_position_error_m'] for c in cells)
                                          / len(cells)) if cells else None,
            'mean_saturated_fraction': (math.fsum(c['saturated_fraction'] for c in cells)
                                        / len(cells)) if cells else None,
            'cells': [{k: c[k] for k in ('scenario', 'case', 'max_position_error_m',
                                         'saturated_fraction')} for c in cells],
            'task_wall_time_s': result['wall_time_s']}


def _best(records):
    """The completed record of lowest value; the earliest of equals (as Optuna picks)."""
    done = [r for r in records if r['state'] == 'COMPLETE']
    return min(done, key=lambda r: (r['value'], r['number'])) if done else None


def best_so_far(records):
    """[(trial number, best value among the trials up to it, or None)], in trial order."""
    out, best = [], None
    for r in sorted(records, key=lambda r: r['number']):
        if r['state'] == 'COMPLETE' and (best is None or r['value'] < best):
            best = r['value']
        out.append((r['number'], best))
    return out


# ---------------------------------------------------------------- held-out evaluation

def evaluate_on(client, presets, scenarios, cases, robot_file=None, groups=None):
    """{label: [cell, ...]} of every preset mapping in `presets` ({label: data}) on
    scenarios x cases. One cluster task (one simulate_batch call) per group of labels
    (`groups`, presets of one structure; default: each label alone)."""
    return evaluate_cells_on(client, presets, named_cells(scenarios, cases, robot_file),
                             robot_file, groups)


def evaluate_cells_on(client, presets, cells, robot_file=None, groups=None):
    """evaluate_on for cells [(scenario, label, plant overrides)]."""
    groups = groups or [(label,) for label in presets]
    futures = [client.submit(evaluate_many, [presets[label] for label in group], cells, robot_file,
                             [str(label) for label in group], pure=False) for group in groups]
    out = {}
    for group, results in zip(groups, client.gather(futures)):
        for label, result in zip(group, results):
            if result['error'] is not None:
                raise HfuzzyError(f'{label}: {result["error"]}')
            out[label] = result['cells']
    return {label: out[label] for label in presets}


def _mean(cells, key):
    return math.fsum(c[key] for c in cells) / len(cells)


def evaluation_markdown(untuned, tuned, name):
    """The held-out table: each scenario x case, untuned against tuned (measured)."""
    lines = [f'Held-out evaluation of {name}: untuned against tuned, every figure measured by '
             'this run (in-process simulation). Max position error in m; saturated: share of '
             'control samples with a wheel at the supply voltage. Lower is better; the lower '
             'max position error of each row in bold.', '',
             '| scenario | case | untuned max pos. err. (m) | tuned max pos. err. (m) | change | '
             'untuned saturated | tuned saturated |', '|---|---|---|---|---|---|---|']
    for u, t in zip(untuned, tuned):
        a, b = u['max_position_error_m'], t['max_position_error_m']
        cells = [f'**{a:.4f}**' if a < b else f'{a:.4f}', f'**{b:.4f}**' if b < a else f'{b:.4f}']
        change = f'{100 * (b - a) / a:+.0f} %' if a > 0 else 'n/a'
        lines.append(f"| {u['scenario']} | {u['case']} | {cells[0]} | {cells[1]} | {change} | "
                     f"{u['saturated_fraction']:.3f} | {t['saturated_fraction']:.3f} |")
    mu, mt = _mean(untuned, 'max_position_error_m'), _mean(tuned, 'max_position_error_m')
    lines.append(f'| **mean** | | {mu:.4f} | {mt:.4f} | '
                 f"{(f'{100 * (mt - mu) / mu:+.0f} %') if mu > 0 else 'n/a'} | "
                 f"{_mean(untuned, 'saturated_fraction'):.3f} | {_mean(tuned, 'saturated_fraction'):.3f} |")
    lines += ['', f'Objective on these cells ({OBJECTIVE}): untuned {objective(untuned):.4f}, '
              f'tuned {objective(tuned):.4f}.']
    wins = sum(t['max_position_error_m'] < u['max_position_error_m'] for u, t in zip(untuned, tuned))
    lines.append(f'The tuned preset has the lower max position error in {wins} of {len(tuned)} '
                 'cells.')
    return '\n'.join(lines) + '\n'


# ---------------------------------------------------------------- outputs

def tuned_preset_text(record, path):
    """The YAML of the tuned preset at `path`: it extends the base file and sets the
    tuned keys. The base is named relative to the file's directory when the two share a
    directory below the root (a checkout moved whole keeps working), else absolutely."""
    import yaml
    base = Path(record['base_file'])
    here = Path(path).resolve().parent
    shared = Path(os.path.commonpath([base, here]))
    rel = os.path.relpath(base, here) if shared != Path(shared.anchor) else str(base)
    best = record['best']
    doc = {'extends': rel,
           'description': f"{record['preset']} tuned by hfuzzy-nav tune (seed {record['seed']}, "
                          f"{record['trials']} trials, objective {best['value']:.5f} against "
                          f"{_num(record['untuned_value'])} untuned)"}
    doc.update(unflatten(best['params']))
    head = [f"# Written by `hfuzzy-nav tune --controller {record['preset']}` "
            f"(hfuzzy_nav/studies/tuning.py): the base preset with the best trial's values.",
            f"# Objective: {OBJECTIVE},",
            f"# over scenarios {', '.join(record['scenarios'])} x cases "
            f"{', '.join(record['cases'])}.",
            f"# Best: trial {best['number']} of {record['trials']}, {best['value']:.6g} "
            f"(untuned {_num(record['untuned_value'], '.6g')}); TPE seed {record['seed']}, rounds of "
            f"{record['batch']}.", '']
    return '\n'.join(head) + yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)


def write_tuned_preset(record, path):
    """Write the tuned preset and check it loads back with exactly the best values."""
    from hfuzzy_nav.reports.result_files import write_text
    write_text(path, tuned_preset_text(record, path))
    loaded = load_preset(str(path))
    flat = flatten(loaded.data)
    wrong = {k: (flat.get(k), v) for k, v in record['best']['params'].items() if flat.get(k) != v}
    if wrong:
        raise HfuzzyError(f'{path}: the written preset does not hold the tuned values: {wrong}')
    return Path(path)


def convergence_plot(records, path, title):
    """Every trial's objective and the best so far, against the trial number (log y)."""
    from hfuzzy_nav.reports.plots import pyplot, save_figure
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    done = [r for r in records if r['state'] == 'COMPLETE']
    ax.plot([r['number'] for r in done], [r['value'] for r in done], '.', color='0.6',
            label='trial (measured)')
    steps = [(n, b) for n, b in best_so_far(records) if b is not None]
    ax.step([n for n, _ in steps], [b for _, b in steps], where='post', color='C0', lw=2,
            label='best so far')
    failed = [r['number'] for r in records if r['state'] == 'FAIL']
    if failed:
        top = max(r['value'] for r in done)
        ax.plot(failed, [top] * len(failed), 'x', color='C3', label='failed (refused preset)')
    if records and records[0]['state'] == 'COMPLETE':
        ax.plot([records[0]['number']], [records[0]['value']], 'o', mfc='none', color='C1', ms=9,
                label='trial 0: untuned')
    ax.set_yscale('log')
    ax.set_xlabel('trial')
    ax.set_ylabel(f'objective (m): max pos. err. + {SATURATION_PENALTY_M:g} m x saturated')
    ax.set_title(title)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def public(record):
    """The record without the preset mappings (they are the YAML files)."""
    return {k: v for k, v in record.items() if k not in ('base_data', 'tuned_data')}


def tune_command(preset, robot_file=None, scenarios=DEFAULT_SCENARIOS, cases=DEFAULT_CASES,
                 trials=DEFAULT_TRIALS, workers=DEFAULT_WORKERS, scheduler=None, seed=0,
                 batch=DEFAULT_BATCH, out=None, eval_scenarios=HELD_OUT_SCENARIOS,
                 eval_cases=None, per_task=DEFAULT_PER_TASK):
    """`hfuzzy-nav tune`: the study, the tuned preset, the convergence plot, the study JSON
    and the held-out evaluation, in `out` (default out/tune/<preset>)."""
    from hfuzzy_nav.reports.result_files import write_json, write_text
    say = lambda text: print(text, file=sys.stderr, flush=True)   # noqa: E731
    check_scenarios(scenarios)                   # refused before a cluster starts
    case_overrides(cases, robot_file)
    eval_scenarios = check_scenarios(eval_scenarios, '--eval-scenarios')
    eval_cases = list(eval_cases or all_cases(robot_file))
    case_overrides(eval_cases, robot_file, '--eval-cases')
    check_count(trials, '--trials', MAX_TRIALS)
    check_count(batch, '--batch', MAX_BATCH)
    check_count(per_task, '--per-task', MAX_BATCH)
    check_seed(seed)
    name = Path(preset_path(preset, '--controller')).stem
    out = Path(out or f'out/tune/{name}')
    t0 = time.perf_counter()
    with dask_client(workers, scheduler) as client:
        record = run_study(client, preset, scenarios, cases, trials, batch, seed, robot_file, say,
                           per_task)
        # The study is kept before anything else can fail.
        write_tuned_preset(record, out / f'{name}_tuned.yaml')
        write_json(out / 'study.json', public(record))
        say(f'held-out evaluation: {len(eval_scenarios)} scenarios x {len(eval_cases)} cases, '
            'untuned and tuned ...')
        ev = evaluate_on(client, {'untuned': record['base_data'], 'tuned': record['tuned_data']},
                         eval_scenarios, eval_cases, record['robot_file'])
    record['evaluation'] = {'scenarios': eval_scenarios, 'cases': eval_cases,
                            'untuned': ev['untuned'], 'tuned': ev['tuned'],
                            'untuned_value': objective(ev['untuned']),
                            'tuned_value': objective(ev['tuned'])}
    record['command_wall_time_s'] = time.perf_counter() - t0
    yaml_path = write_tuned_preset(record, out / f'{name}_tuned.yaml')
    png = convergence_plot(record['history'], out / 'convergence.png',
                           f"{name}: tune, seed {seed}, {trials} trials in rounds of {batch}")
    md = evaluation_markdown(ev['untuned'], ev['tuned'], name)
    head = (f'# hfuzzy-nav tune --controller {name}\n\nObjective (minimised): {OBJECTIVE}.\n'
            f"Tuned on {', '.join(record['scenarios'])} x {', '.join(record['cases'])}: "
            f"{trials} trials (seed {seed}, rounds of {batch}); best {record['best']['value']:.5f} "
            f"(trial {record['best']['number']}) against {_num(record['untuned_value'])} untuned; "
            f"{record['trials_per_s']:.2f} trials/s measured on {record['cluster']}.\n"
            f"Rounding sensitivity of the best trial: starts moved by {ROUNDING_OFFSET_M:g} m "
            f"move its max position error by {_spread_text(record['best']['rounding_spread_m'])} "
            "(measured; its figures hold to that at best).\n\n")
    md_path, json_path = out / 'evaluation.md', out / 'study.json'
    write_text(md_path, head + md)
    write_json(json_path, public(record))
    print(f'objective: {OBJECTIVE}')
    print(f"best {record['best']['value']:.5f} (trial {record['best']['number']} of {trials}), "
          f"untuned {_num(record['untuned_value'])}; {record['failed_trials']} failed trials")
    print(f"rounding sensitivity: starts moved by {ROUNDING_OFFSET_M:g} m move the best's max "
          f"position error by {_spread_text(record['best']['rounding_spread_m'])}")
    print(f"{record['trials_per_s']:.2f} trials/s ({trials} trials in {record['wall_time_s']:.1f} s "
          f"on {record['cluster']})")
    for k, v in record['best']['params'].items():
        print(f'  {k} = {v:.6g}')
    print()
    print(md)
    for p in (yaml_path, png, json_path, md_path):
        print(f'written: {p}')
    return record
