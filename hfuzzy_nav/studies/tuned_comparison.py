"""`hfuzzy-nav bench tuned`: a fair comparison of the controller families.
Each of paper (the paper's structure), enhanced, kanayama and pure_pursuit is
tuned by `hfuzzy-nav tune`'s study with the same budget (the same number of
trials, the same seed and rounds, the same tuning scenarios and plant cases,
the same objective; trial 0 is each one's untuned preset), then all of them,
untuned and tuned, run on what no study saw: the held-out scenarios
figure_eight, square and slalom under every plant case of `bench control`, and
Monte-Carlo plants (tools/monte_carlo.draw_cases with the held-out scenarios
as its only choices). The budget is trials, not keys: the fuzzy presets search
15 keys, kanayama 6, pure_pursuit 8."""
import math
import sys
import time
from pathlib import Path

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.studies import tuning

CONTROLLERS = ('paper', 'enhanced', 'kanayama', 'pure_pursuit')
DEFAULT_TRIALS = 64
DEFAULT_DRAWS = 24
DRAW_SEED = 1            # the Monte-Carlo draws: fixed, so they do not move with the TPE seed
MAX_DRAWS = 10_000
TUNING_SCENARIOS = tuning.DEFAULT_SCENARIOS
TUNING_CASES = tuning.DEFAULT_CASES
HELD_OUT = tuning.HELD_OUT_SCENARIOS
HELD_OUT_CASES = None    # None: every case of bench.perturbations
KEY = 'max_position_error_m'


def monte_carlo_draws(n):
    """(draws, note): `n` Monte-Carlo plants on the held-out scenarios, or (None, why not)."""
    if n == 0:
        return None, 'not run (--draws 0)'
    from hfuzzy_nav.studies.monte_carlo import default_spec_file, draw_cases, load_spec
    from hfuzzy_nav.core.config import load_yaml
    data = load_yaml(default_spec_file())
    data['scenario'] = dict(data.get('scenario') or {}, choices=list(HELD_OUT))
    spec = load_spec(data)
    note = (f'{n} draws (seed {DRAW_SEED}) of the plant distributions of '
            f'{Path(default_spec_file()).name}, on the held-out scenarios only '
            f"({', '.join(HELD_OUT)})")
    return draw_cases(n, DRAW_SEED, spec), note


def evaluate_draws(client, presets, draws, groups=None):
    """{label: [cell per draw]} of every preset mapping on the draws' plants."""
    cells = [(d['scenario'], f"draw {d['draw']}", d['plant_overrides']) for d in draws]
    return tuning.evaluate_cells_on(client, presets, cells, None, groups)


def win_shares(columns):
    """{name: share of the rows where its value is the lowest} of columns {name: [values]}
    (k tied names share a row, 1/k each)."""
    names = list(columns)
    rows = len(next(iter(columns.values())))
    wins = dict.fromkeys(names, 0.0)
    for i in range(rows):
        low = min(columns[n][i] for n in names)
        tied = [n for n in names if columns[n][i] == low]
        for n in tied:
            wins[n] += 1.0 / len(tied)
    return {n: wins[n] / rows for n in names}


def _pct(values, q):
    v = sorted(values)
    h = (len(v) - 1) * q / 100.0
    lo = int(math.floor(h))
    return v[lo] if lo + 1 >= len(v) else v[lo] + (v[lo + 1] - v[lo]) * (h - lo)


def _stats(values):
    return {'p50': _pct(values, 50), 'p95': _pct(values, 95), 'max': max(values),
            'mean': math.fsum(values) / len(values)}


def tuned_comparison(trials=DEFAULT_TRIALS, seed=0, batch=tuning.DEFAULT_BATCH,
                     workers=tuning.DEFAULT_WORKERS, scheduler=None, draws=DEFAULT_DRAWS,
                     progress=None, per_task=tuning.DEFAULT_PER_TASK):
    """The studies and both evaluations: a JSON-able result (the tuned preset mappings under
    result['tuned_data'])."""
    from hfuzzy_nav.studies.bench import perturbations
    from hfuzzy_nav.core.robot import load_robot_dict
    tuning.check_count(trials, '--trials', tuning.MAX_TRIALS)
    tuning.check_count(batch, '--batch', tuning.MAX_BATCH)
    if isinstance(draws, bool) or not isinstance(draws, int) or not 0 <= draws <= MAX_DRAWS:
        raise HfuzzyError(f'--draws: must be an integer in [0, {MAX_DRAWS}], got {draws}')
    say = progress or (lambda text: None)
    cases = list(HELD_OUT_CASES or perturbations(load_robot_dict()[0]))
    walls = {}
    t0 = time.perf_counter()
    with tuning.dask_client(workers, scheduler) as client:
        walls['cluster_start_s'] = time.perf_counter() - t0
        cluster = tuning.cluster_text(client)
        studies = {}
        for c in CONTROLLERS:
            studies[c] = tuning.run_study(client, c, TUNING_SCENARIOS, TUNING_CASES, trials, batch,
                                          seed, None, say, per_task)
        walls['tuning_s'] = sum(s['wall_time_s'] for s in studies.values())
        presets = {}
        for c in CONTROLLERS:
            presets[f'{c} untuned'] = studies[c]['base_data']
            presets[f'{c} tuned'] = studies[c]['tuned_data']
        say(f'held-out: {len(presets)} presets x {len(HELD_OUT)} scenarios x {len(cases)} cases ...')
        t = time.perf_counter()
        groups = [(f'{c} untuned', f'{c} tuned') for c in CONTROLLERS]   # one structure each
        held = tuning.evaluate_on(client, presets, HELD_OUT, cases, None, groups)
        walls['held_out_s'] = time.perf_counter() - t
        mc_draws, mc_note = monte_carlo_draws(draws)
        mc = None
        if mc_draws:
            say(f'monte carlo: {len(presets)} presets x {len(mc_draws)} draws ...')
            t = time.perf_counter()
            mc = evaluate_draws(client, presets, mc_draws, groups)
            walls['monte_carlo_s'] = time.perf_counter() - t
    walls['total_s'] = time.perf_counter() - t0
    return {
        'budget': {'trials': trials, 'seed': seed, 'batch': batch, 'per_task': per_task,
                   'tuning_scenarios': list(TUNING_SCENARIOS), 'tuning_cases': list(TUNING_CASES),
                   'objective': tuning.OBJECTIVE},
        'held_out_scenarios': list(HELD_OUT), 'held_out_cases': cases,
        'controllers': list(CONTROLLERS), 'cluster': cluster, 'wall_times_s': walls,
        'studies': {c: tuning.public(s) for c, s in studies.items()},
        'held_out': held,
        'monte_carlo': {'note': mc_note, 'draw_seed': DRAW_SEED,
                        'draws': [{k: d[k] for k in ('draw', 'scenario', 'seed')}
                                  for d in mc_draws or []],
                        'cells': mc},
        'tuned_data': {c: s['tuned_data'] for c, s in studies.items()},
    }


def _table(lines, header, rows):
    lines += ['| ' + ' | '.join(header) + ' |', '|---' * len(header) + '|']
    lines += ['| ' + ' | '.join(r) + ' |' for r in rows]


def _bold_lowest(values, fmt='{:.4f}'):
    low = min(values)
    return [f'**{fmt.format(v)}**' if v == low else fmt.format(v) for v in values]


def tuned_markdown(result):
    ctrls = result['controllers']
    b, w = result['budget'], result['wall_times_s']
    studies, held = result['studies'], result['held_out']
    lines = ['Every figure here is measured by this run: simulated in-process on the Dask '
             f"workers ({result['cluster']}), wall times by the clock of this machine.", '',
             f"**Budget, the same for every controller**: {b['trials']} trials (TPE seed "
             f"{b['seed']}, rounds of {b['batch']} in tasks of {b['per_task']}; trial 0 is the "
             "untuned preset), tuned on "
             f"{', '.join(b['tuning_scenarios'])} x {', '.join(b['tuning_cases'])}. "
             f"Objective (minimised): {b['objective']}. Keys searched: "
             + ', '.join(f"{c} {len(studies[c]['keys'])}" for c in ctrls) + '.', '',
             f"**Held out**: {', '.join(result['held_out_scenarios'])} x every plant case "
             f"({len(result['held_out_cases'])}); Monte Carlo: {result['monte_carlo']['note']}.",
             '',
             f"**Wall time, measured**: {w['total_s']:.1f} s in all; tuning {w['tuning_s']:.1f} s ("
             + ', '.join(f"{c} {studies[c]['wall_time_s']:.1f} s, {studies[c]['trials_per_s']:.2f} "
                         'trials/s' for c in ctrls)
             + f"); held-out runs {w['held_out_s']:.1f} s"
             + (f"; Monte Carlo {w['monte_carlo_s']:.1f} s" if 'monte_carlo_s' in w else '')
             + f"; cluster start {w['cluster_start_s']:.1f} s.", '']
    cells = held[f'{ctrls[0]} tuned']
    tuned_cols = {c: [x[KEY] for x in held[f'{c} tuned']] for c in ctrls}
    untuned_cols = {c: [x[KEY] for x in held[f'{c} untuned']] for c in ctrls}
    wins, wins_untuned = win_shares(tuned_cols), win_shares(untuned_cols)
    mc = result['monte_carlo']['cells']
    mc_wins = win_shares({c: [x[KEY] for x in mc[f'{c} tuned']] for c in ctrls}) if mc else None
    lines += ['## Summary (measured)', '']
    header = ['controller', 'tuning objective: untuned -> tuned', 'failed trials',
              'held-out mean max pos. err. (m): untuned -> tuned',
              'held-out median max pos. err. (m): untuned -> tuned',
              'held-out cells won, tuned (untuned)']
    if mc:
        header += ['Monte Carlo max pos. err. p50 / p95 (m), tuned', 'Monte Carlo draws won, tuned']
    rows = []
    for c in ctrls:
        s = studies[c]
        su, st = (_stats(cols[c]) for cols in (untuned_cols, tuned_cols))
        row = [c, f"{s['untuned_value']:.4f} -> {s['best']['value']:.4f}", str(s['failed_trials']),
               f"{su['mean']:.4f} -> {st['mean']:.4f}", f"{su['p50']:.4f} -> {st['p50']:.4f}",
               f'{100 * wins[c]:.0f} % ({100 * wins_untuned[c]:.0f} %)']
        if mc:
            st = _stats([x[KEY] for x in mc[f'{c} tuned']])
            row += [f"{st['p50']:.4f} / {st['p95']:.4f}", f'{100 * mc_wins[c]:.0f} %']
        rows.append(row)
    _table(lines, header, rows)
    lines += ['', 'Cells (draws) won: the share of held-out cells (draws) where the controller has '
              'the lowest max position error among the four, tuned against tuned (untuned against '
              'untuned in brackets); a tie shares the cell.', '']
    for title, cols in (('tuned', tuned_cols), ('untuned', untuned_cols)):
        lines += [f'## Held-out cells, {title}: max position error (m), measured; the lowest of '
                  'each row in bold', '']
        rows = [[x['scenario'], x['case'], *_bold_lowest([cols[c][i] for c in ctrls])]
                for i, x in enumerate(cells)]
        shares = win_shares(cols)
        rows.append(['**cells won**', '', *(f'{100 * shares[c]:.0f} %' for c in ctrls)])
        _table(lines, ['scenario', 'case', *ctrls], rows)
        lines.append('')
    if mc:
        lines += ['## Monte Carlo: max position error (m) over the draws, measured', '']
        rows = []
        for c in ctrls:
            su = _stats([x[KEY] for x in mc[f'{c} untuned']])
            st = _stats([x[KEY] for x in mc[f'{c} tuned']])
            rows.append([c, *(f"{s['p50']:.4f} / {s['p95']:.4f} / {s['max']:.4f}" for s in (su, st)),
                         f'{100 * mc_wins[c]:.0f} %'])
        _table(lines, ['controller', 'untuned p50 / p95 / max', 'tuned p50 / p95 / max',
                       'draws won, tuned'], rows)
        lines.append('')
    lines += ['## Tuned values', '', 'Rounding sensitivity: how far the best trial\'s max '
              'position error moves when every start moves by '
              f'{tuning.ROUNDING_OFFSET_M:g} m (measured on the tuning cells; a chaotic, '
              'high-gain preset moves far, and its figures hold only to about that).', '']
    for c in ctrls:
        best = studies[c]['best']
        spread = best.get('rounding_spread_m')
        lines.append(f"- **{c}** (trial {best['number']}"
                     + (f'; rounding sensitivity {spread:.2g} m' if spread is not None else '')
                     + '): ' + ', '.join(f'`{k}` {v:.4g}' for k, v in best['params'].items()))
    return '\n'.join(lines) + '\n'


def convergence_plot(result, path):
    """Best-so-far objective against the trial, one line per controller."""
    from hfuzzy_nav.reports.plots import pyplot, save_figure
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for c in result['controllers']:
        steps = [(n, v) for n, v in tuning.best_so_far(result['studies'][c]['history'])
                 if v is not None]
        ax.step([n for n, _ in steps], [v for _, v in steps], where='post', label=c)
    ax.set_yscale('log')
    ax.set_xlabel('trial')
    ax.set_ylabel('best objective so far (m), measured')
    b = result['budget']
    ax.set_title(f"bench tuned: {b['trials']} trials each, seed {b['seed']}, rounds of {b['batch']}")
    ax.grid(True, which='both', alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def tuned_command(out_dir='bench', trials=DEFAULT_TRIALS, seed=0, batch=tuning.DEFAULT_BATCH,
                  workers=tuning.DEFAULT_WORKERS, scheduler=None, draws=DEFAULT_DRAWS,
                  per_task=tuning.DEFAULT_PER_TASK):
    """`hfuzzy-nav bench tuned`: OUT/tuned.md, tuned.json, tuned_convergence.png, and the
    tuned presets in OUT/tuned/."""
    from hfuzzy_nav.reports.result_files import write_json, write_text
    say = lambda text: print(text, file=sys.stderr, flush=True)   # noqa: E731
    result = tuned_comparison(trials, seed, batch, workers, scheduler, draws, say, per_task)
    out = Path(out_dir)
    paths = []
    for c in result['controllers']:
        record = result['studies'][c]
        paths.append(tuning.write_tuned_preset(record, out / 'tuned' / f'{c}_tuned.yaml'))
    md = tuned_markdown(result)
    paths += [out / 'tuned.md', out / 'tuned.json']
    write_text(paths[-2], '# hfuzzy-nav bench tuned\n\n' + md)
    write_json(paths[-1], {k: v for k, v in result.items() if k != 'tuned_data'})
    paths.append(convergence_plot(result, out / 'tuned_convergence.png'))
    print(md)
    for p in paths:
        print(f'written: {p}')
    return result
