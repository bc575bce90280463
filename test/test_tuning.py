"""`hfuzzy-nav tune`: the schema's tunable keys by a preset's structure, the
objective's arithmetic, failed trials told as failed, and the determinism the
design promises: the same seed, trials and batch give the same best value and
parameters on a local cluster of two workers, of one, and on a scheduler and
two workers started here as separate processes (`--scheduler`). Trials per
second with one and two workers are printed (`pytest -s` shows them)."""
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hfuzzy_nav import cli
from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.core.presets import (BUILTIN_PRESETS, PRESET_SCHEMA, TUNED_BY_LOOPS,
                                     TUNED_BY_STEERING, load_preset, load_preset_dict, preset_path,
                                     tunable_keys)
from hfuzzy_nav.core.schema import Param, flatten
from hfuzzy_nav.studies import tuning

FS_KEYS = {'steering.lookahead_m', 'steering.inputs.d_e.scale', 'steering.inputs.phi.scale',
           'steering.outputs.v_d.scale', 'steering.outputs.w_d.scale'}
LOOP_KEYS = {f'velocity_loops.{loop}.{k}_{u}' for loop, u in (('linear', 'mps'), ('angular', 'radps'))
             for k in ('error_scale', 'error_change_scale')} | {
    'velocity_loops.linear.feedforward_gain_V_per_mps', 'velocity_loops.linear.output_scale_V',
    'velocity_loops.linear.integral_gain_V_per_m',
    'velocity_loops.angular.feedforward_gain_V_per_radps', 'velocity_loops.angular.output_scale_V',
    'velocity_loops.angular.integral_gain_V_per_rad'}
PI_KEYS = {'velocity_loops.pi.proportional_gain_V_per_radps',
           'velocity_loops.pi.integral_gain_V_per_rad',
           'velocity_loops.pi.feedforward_gain_V_per_radps'}
KANAYAMA_KEYS = {'steering.kanayama.k_x_per_s', 'steering.kanayama.k_y_per_m2',
                 'steering.kanayama.k_theta_per_m'}
PURE_PURSUIT_KEYS = {f'steering.pure_pursuit.{k}' for k in (
    'lookahead_time_s', 'min_lookahead_m', 'max_lookahead_m', 'regulated_min_radius_m',
    'along_track_gain_per_s')}


# ---------------------------------------------------------------- the schema

@pytest.mark.parametrize('preset, want', [
    ('paper', FS_KEYS | LOOP_KEYS), ('paper_fitted', FS_KEYS | LOOP_KEYS),
    ('enhanced', FS_KEYS | LOOP_KEYS), ('kanayama', KANAYAMA_KEYS | PI_KEYS),
    ('pure_pursuit', PURE_PURSUIT_KEYS | PI_KEYS)])
def test_the_tuned_keys_follow_from_the_presets_structure(preset, want):
    keys = tunable_keys(load_preset(preset))
    assert [k for k, _ in keys] == list(dict.fromkeys(k for k, _ in keys)), 'a key twice'
    assert {k for k, _ in keys} == want
    for key, param in keys:
        assert PRESET_SCHEMA.find(key) is param


def test_a_mixed_structure_tunes_its_steering_and_its_loops():
    """Fuzzy steering over PI loops: the FS's keys and the PI gains, nothing else."""
    p = load_preset('kanayama', [(['steering', 'algorithm'], 'fuzzy')])
    assert {k for k, _ in tunable_keys(p)} == FS_KEYS | PI_KEYS
    p = load_preset('paper', [(['steering', 'algorithm'], 'kanayama'),
                              *((['steering', 'kanayama', k], 1.0)
                                for k in ('k_x_per_s', 'k_y_per_m2', 'k_theta_per_m'))])
    assert {k for k, _ in tunable_keys(p)} == KANAYAMA_KEYS | LOOP_KEYS


def test_every_tune_range_lies_inside_its_parameters_range():
    tuned = [p for p in PRESET_SCHEMA if p.tunable]
    assert len(tuned) == 2 + 1 + 3 + 5 + 10 + 3
    for p in tuned:
        lo, hi = p.tune
        assert lo < hi, p.name
        for bound in (lo, hi):
            assert p.low is None or bound > p.low or (bound == p.low and not p.low_open), p.name
            assert p.high is None or bound <= p.high, p.name
        assert not p.tune_log or lo > 0, p.name
        assert not p.read_only and p.kind == 'double', p.name


def test_every_tunable_key_belongs_to_one_structure():
    groups = [w for ws in (*TUNED_BY_STEERING.values(), *TUNED_BY_LOOPS.values()) for w in ws]
    for p in PRESET_SCHEMA:
        if p.tunable:
            owners = [w for w in groups if p.name == w or (w.endswith('.') and p.name.startswith(w))]
            assert len(owners) == 1, (p.name, owners)


@pytest.mark.parametrize('tune, log', [((0.0, 2.0), True), ((-1.0, 1.0), False),
                                       ((0.5, 200.0), False), ((2.0, 1.0), False), ((1.0,), False)])
def test_a_tune_range_outside_its_own_range_is_a_schema_bug(tune, log):
    with pytest.raises(ValueError):
        Param('a', 'double', 'm', '', low=0.0, low_open=True, high=100.0, tune=tune, tune_log=log)


def test_only_live_numbers_are_tunable():
    with pytest.raises(ValueError):
        Param('a', 'string', '', '', tune=(0.0, 1.0))
    with pytest.raises(ValueError):
        Param('a', 'double', '', '', low=0.0, high=1.0, read_only=True, tune=(0.0, 1.0))


@pytest.mark.parametrize('preset', BUILTIN_PRESETS)
def test_every_builtin_presets_values_lie_in_its_tune_ranges(preset):
    """So trial 0 of every study is the untuned preset itself."""
    p = load_preset(preset)
    keys = tunable_keys(p)
    for (key, param), value in zip(keys, tuning.untuned_values(p, keys).values()):
        assert param.tune[0] <= value <= param.tune[1], (key, value)


def test_a_term_set_scale_stretches_the_term_set_and_1_changes_nothing():
    p = load_preset('paper')
    same = p.with_updates({'steering.inputs.d_e.scale': 1.0, 'steering.outputs.w_d.scale': 1.0})
    wide = p.with_updates({'steering.inputs.d_e.scale': 2.0, 'steering.outputs.w_d.scale': 0.5})
    data = load_preset_dict(preset_path('paper'))
    terms = data['steering']['inputs']['d_e']['terms']
    manual = p.with_updates({'steering.inputs.d_e.universe': [0.0, 10.0],
                             **{f'steering.inputs.d_e.terms.{t}': [2 * v for v in abc]
                                for t, abc in terms.items()},
                             'steering.outputs.w_d.range': [-2.0, 2.0]})
    for phi, d in ((0.3, 0.2), (-1.0, 0.7), (2.5, 3.0), (0.0, 0.0)):
        assert same.steering_system.evaluate(phi, d) == p.steering_system.evaluate(phi, d)
        assert wide.steering_system.evaluate(phi, d) == pytest.approx(
            manual.steering_system.evaluate(phi, d), abs=1e-12)
        assert wide.steering_system.evaluate(phi, 2 * d)[1] == pytest.approx(
            0.5 * p.steering_system.evaluate(phi, d)[1], abs=1e-12)


# ---------------------------------------------------------------- the objective

def test_the_objective_is_the_mean_of_error_plus_the_saturation_penalty():
    cells = [{'max_position_error_m': 0.02, 'saturated_fraction': 0.0},
             {'max_position_error_m': 0.10, 'saturated_fraction': 0.1},
             {'max_position_error_m': 0.03, 'saturated_fraction': 0.5}]
    assert tuning.SATURATION_PENALTY_M == 0.5
    assert tuning.cell_objective(0.1, 0.1) == pytest.approx(0.15)
    assert tuning.objective(cells) == pytest.approx((0.02 + 0.15 + 0.28) / 3)
    assert '0.5 m x saturated_fraction' in tuning.OBJECTIVE


def test_an_evaluation_is_that_arithmetic_on_the_simulated_metrics():
    data = load_preset_dict(preset_path('kanayama'))
    result = tuning.evaluate_preset(data, ['left_turn'], ['nominal', 'friction x2'])
    assert result['error'] is None and len(result['cells']) == 2
    for c in result['cells']:
        assert c['objective'] == c['max_position_error_m'] + 0.5 * c['saturated_fraction']
    assert result['value'] == tuning.objective(result['cells'])
    from hfuzzy_nav.sim.simulate import load_run_inputs, simulate
    direct = simulate(load_run_inputs('left_turn', 'kanayama')).metrics
    # simulate_batch's lanes equal the scalar loop to test_batch_sim's tolerance, not bit for bit
    assert result['cells'][0]['max_position_error_m'] == pytest.approx(
        direct['max_position_error_m'], abs=1e-9)


def test_a_refused_preset_in_a_task_leaves_the_others_alone():
    good = load_preset_dict(preset_path('kanayama'))
    bad = load_preset_dict(preset_path('kanayama'))
    bad['steering']['kanayama']['k_x_per_s'] = -1.0
    alone = tuning.evaluate_trials([good], ['left_turn'], ['nominal', 'friction x2'])[0]
    mixed = tuning.evaluate_trials([bad, good, good], ['left_turn'], ['nominal', 'friction x2'],
                                   sources=['bad', 'good', 'again'])
    assert mixed[0]['value'] is None and 'k_x_per_s' in mixed[0]['error']
    for r in mixed[1:]:
        assert r['error'] is None and r['value'] == pytest.approx(alone['value'], abs=1e-9)


@pytest.mark.parametrize('key, value', [('steering.pure_pursuit.min_lookahead_m', 2.0),
                                        ('steering.pure_pursuit.lookahead_time_s', -1.0)])
def test_a_refused_preset_is_a_failed_evaluation_not_a_crash(key, value):
    data = load_preset_dict(preset_path('pure_pursuit'))
    section, group, leaf = key.split('.')
    data[section][group][leaf] = value
    result = tuning.evaluate_preset(data, ['left_turn'], ['nominal'])
    assert result['value'] is None and result['cells'] == []
    assert key in result['error']


def test_unknown_cases_and_velocity_scenarios_are_refused():
    with pytest.raises(HfuzzyError, match="unknown case 'payload'"):
        tuning.case_overrides(['payload'])
    with pytest.raises(HfuzzyError, match='velocity-mode'):
        tuning.check_scenarios(['velocity_profile'])


class _Done:
    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class SyncClient:
    """Runs each task at once in this process: the study logic without a cluster."""
    class scheduler:
        address = 'inproc://sync'

    def submit(self, fn, *args, pure=True, **kw):
        return _Done(fn(*args, **kw))

    def gather(self, futures):
        return [f.result() for f in futures]

    def scheduler_info(self):
        return {'workers': {'sync': {'nthreads': 1}}}


def test_failed_trials_are_told_as_failed_and_the_study_goes_on(monkeypatch):
    real = tuning.evaluate_trials

    def every_third_refused(datas, scenarios, cases, robot_file, sources):
        out = real(datas, scenarios, cases, robot_file, sources)
        return [{'value': None, 'error': 'refused on purpose', 'cells': [], 'wall_time_s': 0.0}
                if int(source.rsplit(' ', 1)[1]) % 3 == 2 else r for r, source in zip(out, sources)]
    monkeypatch.setattr(tuning, 'evaluate_trials', every_third_refused)
    record = tuning.run_study(SyncClient(), 'kanayama', ['left_turn'], ['nominal'], trials=6,
                              batch=3, seed=3, per_task=2)
    states = [r['state'] for r in record['history']]
    assert states == ['COMPLETE', 'COMPLETE', 'FAIL'] * 2 and record['failed_trials'] == 2
    assert record['history'][2]['error'] == 'refused on purpose'
    assert record['best']['state'] == 'COMPLETE'
    assert record['best']['value'] <= record['untuned_value'] == record['history'][0]['value']


def test_the_cli_defaults_are_the_tuners():
    args = cli.build_parser().parse_args(['tune'])
    assert tuple(args.scenarios) == tuning.DEFAULT_SCENARIOS
    assert tuple(args.cases) == tuning.DEFAULT_CASES
    assert tuple(args.eval_scenarios) == tuning.HELD_OUT_SCENARIOS
    assert (args.trials, args.batch, args.workers, args.per_task) == (
        tuning.DEFAULT_TRIALS, tuning.DEFAULT_BATCH, tuning.DEFAULT_WORKERS, tuning.DEFAULT_PER_TASK)
    from hfuzzy_nav.studies import tuned_comparison
    args = cli.build_parser().parse_args(['bench', 'tuned'])
    assert args.trials == tuned_comparison.DEFAULT_TRIALS and args.per_task == tuning.DEFAULT_PER_TASK
    assert args.draws == tuned_comparison.DEFAULT_DRAWS
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(['tune', '--workers', '3', '--scheduler', 'tcp://x:1'])


# ---------------------------------------------------------------- on Dask

TINY = ['--controller', 'enhanced', '--scenarios', 'left_turn', '--cases', 'nominal', '--trials', '8',
        '--batch', '4', '--per-task', '2', '--seed', '7', '--eval-scenarios', 'slalom', '--eval-cases', 'nominal']
DASK = Path(sys.executable).parent / 'dask'


def tune(out, *where):
    assert cli.main(['tune', *TINY, *where, '--out', str(out)]) == 0
    return json.loads((out / 'study.json').read_text())


@pytest.fixture(scope='module')
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp('tune_local')
    return out, tune(out, '--workers', '2')


def test_a_tiny_tune_on_a_local_cluster(local, capsys):
    out, study = local
    assert [r['number'] for r in study['history']] == list(range(8))
    assert study['seed'] == 7 and study['batch'] == 4 and study['objective'] == tuning.OBJECTIVE
    assert study['cluster'].startswith('2 workers, 2 threads')
    assert study['history'][0]['params'] == {k['key']: k['untuned'] for k in study['keys']}
    assert study['best']['value'] <= study['untuned_value'] == study['history'][0]['value']
    assert study['best']['value'] == min(r['value'] for r in study['history']
                                         if r['state'] == 'COMPLETE')
    assert study['trials_per_s'] > 0
    ev = study['evaluation']
    assert [(c['scenario'], c['case']) for c in ev['tuned']] == [('slalom', 'nominal')]
    for name in ('enhanced_tuned.yaml', 'convergence.png', 'evaluation.md'):
        assert (out / name).stat().st_size > 0, name
    assert (out / 'convergence.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    md = (out / 'evaluation.md').read_text()
    assert '| slalom | nominal |' in md and 'measured' in md
    with capsys.disabled():
        print(f"\n  tune, 2 local workers: {study['trials_per_s']:.2f} trials/s")


def test_the_tuned_preset_loads_and_reproduces_its_best_trial(local, capsys):
    out, study = local
    path = out / 'enhanced_tuned.yaml'
    preset = load_preset(str(path))
    flat = flatten(preset.data)
    assert {k: flat[k] for k in study['best']['params']} == study['best']['params']
    assert preset.values['steering.feedforward'] is True       # the base's structure kept
    import yaml
    extends = yaml.safe_load(path.read_text())['extends']
    assert (path.parent / extends).resolve() == preset_path('enhanced').resolve()
    best_cell = study['best']['cells'][0]
    assert math.isclose(study['best']['value'], tuning.cell_objective(
        best_cell['max_position_error_m'], best_cell['saturated_fraction']))
    # The batch simulator gives the loaded preset's lane the trial's numbers exactly: a
    # lane does not depend on its batch-mates.
    again = tuning.evaluate_cells(preset.data, tuning.named_cells(['left_turn'], ['nominal']))
    assert again['cells'][0]['max_position_error_m'] == best_cell['max_position_error_m']
    # `sim`, the scalar loop, runs the same formulas: it agrees to 1e-9 with the trials,
    # untuned and best alike, however chaotic the best preset's run is (rounding_spread_m).
    untuned_cell = study['history'][0]['cells'][0]
    assert cli.main(['sim', 'left_turn', '--controller', 'enhanced', '--json',
                     str(out / 'sim0.json')]) == 0
    sim0 = json.loads((out / 'sim0.json').read_text())
    assert sim0['max_position_error_m'] == pytest.approx(untuned_cell['max_position_error_m'],
                                                         abs=1e-9)
    spread = study['best']['rounding_spread_m']
    assert 0.0 <= spread < 0.01
    assert cli.main(['sim', 'left_turn', '--controller', str(path), '--json',
                     str(out / 'sim.json')]) == 0
    capsys.readouterr()
    sim = json.loads((out / 'sim.json').read_text())
    assert sim['max_position_error_m'] == pytest.approx(best_cell['max_position_error_m'],
                                                        abs=1e-9)
    with capsys.disabled():
        print(f"\n  best trial: sim - batch {sim['max_position_error_m'] - best_cell['max_position_error_m']:+.2g} m, "
              f"rounding spread {spread:.2g} m")


def test_one_worker_gives_the_same_best(local, tmp_path, capsys):
    _, two = local
    one = tune(tmp_path, '--workers', '1')
    assert one['best']['value'] == two['best']['value']
    assert one['best']['params'] == two['best']['params']
    assert [r['value'] for r in one['history']] == [r['value'] for r in two['history']]
    with capsys.disabled():
        print(f"\n  tune, 1 local worker: {one['trials_per_s']:.2f} trials/s; 2 local workers: "
              f"{two['trials_per_s']:.2f} trials/s")


def _wait_for(path, procs, timeout_s=90.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists():
            try:
                return json.loads(path.read_text())
            except json.JSONDecodeError:
                pass    # still being written
        for p in procs:
            assert p.poll() is None, f'{p.args[:2]} exited with {p.returncode}'
        time.sleep(0.1)
    raise AssertionError(f'{path} did not appear in {timeout_s} s')


def test_a_remote_scheduler_and_two_worker_processes_give_the_same_best(local, tmp_path, capsys):
    from distributed import Client
    _, here = local
    sched_file = tmp_path / 'scheduler.json'
    procs = []
    logs = []

    def start(*args, name):
        log = open(tmp_path / f'{name}.log', 'wb')
        logs.append(log)
        procs.append(subprocess.Popen([str(DASK), *args], stdout=log, stderr=subprocess.STDOUT,
                                      cwd=tmp_path))
    try:
        start('scheduler', '--host', '127.0.0.1', '--port', '0', '--no-dashboard',
              '--scheduler-file', str(sched_file), name='scheduler')
        address = _wait_for(sched_file, procs)['address']
        assert address.startswith('tcp://127.0.0.1:')
        for k in range(2):
            start('worker', '--scheduler-file', str(sched_file), '--nworkers', '1', '--nthreads',
                  '1', '--no-nanny', '--no-dashboard', '--memory-limit', '0',
                  '--local-directory', str(tmp_path / f'w{k}'), name=f'worker{k}')
        with Client(address, timeout='60s') as client:
            client.wait_for_workers(2, timeout=120)
        there = tune(tmp_path / 'out', '--scheduler', address)
        assert there['cluster'].startswith('2 workers, 2 threads')
        assert there['best']['value'] == here['best']['value']
        assert there['best']['params'] == here['best']['params']
        assert there['best']['number'] == here['best']['number']
        with capsys.disabled():
            print(f"\n  tune, remote scheduler + 2 worker processes: {there['trials_per_s']:.2f} "
                  'trials/s')
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in reversed(procs):
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
        for log in logs:
            log.close()
        for name in ('scheduler', 'worker0', 'worker1'):   # shown by pytest when the test fails
            path = tmp_path / f'{name}.log'
            if path.exists():
                print(f'--- {name}.log (tail)', *path.read_text().splitlines()[-15:], sep='\n')


# ---------------------------------------------------------------- bench tuned

def test_win_shares_split_ties():
    from hfuzzy_nav.studies.tuned_comparison import win_shares
    shares = win_shares({'a': [1.0, 2.0, 3.0, 1.0], 'b': [2.0, 1.0, 3.0, 1.0], 'c': [3.0, 3.0, 1.0, 2.0]})
    assert shares == {'a': 0.375, 'b': 0.375, 'c': 0.25}


def test_bench_tuned_on_a_small_budget(tmp_path, monkeypatch, capsys):
    """Every family tuned with the same budget, compared on held-out cells and draws."""
    from hfuzzy_nav.studies import tuned_comparison as tc
    monkeypatch.setattr(tc, 'TUNING_SCENARIOS', ('left_turn',))
    monkeypatch.setattr(tc, 'TUNING_CASES', ('nominal',))
    monkeypatch.setattr(tc, 'HELD_OUT', ('slalom',))
    monkeypatch.setattr(tc, 'HELD_OUT_CASES', ('nominal', 'friction x2'))
    assert cli.main(['bench', 'tuned', '--trials', '2', '--batch', '2', '--draws', '2',
                     '--out', str(tmp_path)]) == 0
    capsys.readouterr()
    result = json.loads((tmp_path / 'tuned.json').read_text())
    assert result['controllers'] == list(tc.CONTROLLERS)
    assert {s['trials'] for s in result['studies'].values()} == {2}
    assert {s['seed'] for s in result['studies'].values()} == {0}
    assert len(result['held_out']) == 8 and all(len(v) == 2 for v in result['held_out'].values())
    assert {d['scenario'] for d in result['monte_carlo']['draws']} <= {'slalom'}
    assert all(len(v) == 2 for v in result['monte_carlo']['cells'].values())
    md = (tmp_path / 'tuned.md').read_text()
    assert '| slalom | friction x2 |' in md and '**' in md and 'measured' in md
    assert 'Monte Carlo' in md and 'Wall time, measured' in md
    for c in tc.CONTROLLERS:
        preset = load_preset(str(tmp_path / 'tuned' / f'{c}_tuned.yaml'))
        assert {k for k, _ in tunable_keys(preset)} == set(result['studies'][c]['best']['params'])
