"""`hfuzzy-nav bench ablation`: which of the `enhanced` preset's additions
carries its gain over `paper`. Each addition alone added to `paper` and
alone removed from `enhanced`, plus the two presets themselves, on every
built-in scenario and every plant perturbation of `bench control`.

The additions are read from the presets: every key whose value differs
between `enhanced` and `paper` is an addition of its own, except the keys
of a group in GROUPS (the two velocity loops' integral gains), which go
together. The variants run through bench.control_matrix, as preset files
in a temporary directory."""
import re
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.studies.bench import case_means, control_matrix
from hfuzzy_nav.studies.sensitivity import assignments, fmt_value, publish

GROUPS = (('integral gains', re.compile(r'velocity_loops\.(linear|angular)\.integral_gain_')),)
IGNORED = ('description',)     # what a preset says it is, not what it does


def differing_keys(a, b):
    """The keys whose values differ between two presets (IGNORED left out)."""
    return sorted(k for k in set(a.values) | set(b.values)
                  if k not in IGNORED and a.values.get(k) != b.values.get(k))


def additions(paper, enhanced):
    """[(name, [keys])]: what `enhanced` changes relative to `paper`, grouped."""
    out = {}
    for key in differing_keys(paper, enhanced):
        group = next((name for name, pattern in GROUPS if pattern.match(key)), None)
        if group is None:
            value = enhanced.values.get(key)
            group = value if isinstance(value, str) else key.rsplit('.', 1)[-1]
        out.setdefault(group, []).append(key)
    return list(out.items())


@dataclass
class Variant:
    name: str
    parent: str          # 'paper' or 'enhanced'
    preset: object       # ControllerPreset
    changes: dict        # {key: value} applied to the parent


def variants(paper='paper', enhanced='enhanced'):
    """paper, paper + each addition, enhanced - each addition, enhanced."""
    p, e = load_preset(paper), load_preset(enhanced)
    adds = additions(p, e)
    out = [Variant('paper', 'paper', p, {})]
    for parent, preset, sign, other in (('paper', p, '+', e), ('enhanced', e, '-', p)):
        for name, keys in adds:
            changes = {k: other.values[k] for k in keys}
            out.append(Variant(f'{parent} {sign} {name}', parent, preset.with_updates(changes),
                               changes))
    out.append(Variant('enhanced', 'enhanced', e, {}))
    return out, adds


def ablation(scenarios=None, progress=True):
    """Every variant on every scenario and perturbation: a JSON-ready mapping."""
    import yaml
    t0 = time.perf_counter()
    vs, adds = variants()
    if progress:
        print(f'bench ablation: {len(vs)} variants through the bench control matrix',
              file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix='hfuzzy_ablation_') as tmp:
        paths = {}
        for k, v in enumerate(vs):
            path = Path(tmp) / f'variant{k}.yaml'
            path.write_text(yaml.safe_dump(v.preset.data, sort_keys=False))
            paths[str(path)] = v.name
        rows, cases = control_matrix(controllers=list(paths), scenarios=scenarios,
                                     progress=progress)
    for r in rows:
        r['controller'] = paths[r['controller']]
    names = [v.name for v in vs]
    parents = {'paper': vs[0].preset, 'enhanced': vs[-1].preset}
    return {'additions': [{'name': name, 'keys': {k: [parents['paper'].values.get(k),
                                                      parents['enhanced'].values.get(k)]
                                                  for k in keys}} for name, keys in adds],
            'variants': [{'name': v.name, 'parent': v.parent, 'set': assignments(v.changes)}
                         for v in vs],
            'scenarios': sorted({r['scenario'] for r in rows}), 'cases': cases,
            'means': case_means(rows, cases, names),
            'rows': [{'variant': r['controller'], 'scenario': r['scenario'], 'case': r['case'],
                      'metrics': r['metrics']} for r in rows],
            'wall_time_s': time.perf_counter() - t0}


def worth(result):
    """{addition: {case: (gain added to paper %, loss removed from enhanced %)}}, over the
    scenario means of the max position error; positive: the addition helps."""
    means, out = result['means'], {}
    for a in result['additions']:
        name = a['name']
        out[name] = {case: (100.0 * (m['paper'] - m[f'paper + {name}']) / m['paper'],
                            100.0 * (m[f'enhanced - {name}'] - m['enhanced']) / m['enhanced'])
                     for case, m in means.items()}
    return out


def ablation_markdown(result):
    names = [v['name'] for v in result['variants']]
    cases, means = result['cases'], result['means']
    lines = [f"{len(names)} variants x {len(result['scenarios'])} scenarios x {len(cases)} cases "
             f"= {len(result['rows'])} runs in {result['wall_time_s']:.1f} s.", '',
             '### What enhanced changes relative to paper (read from the presets)', '',
             '| addition | key | paper | enhanced |', '|---|---|---|---|']
    for a in result['additions']:
        for key, (p, e) in a['keys'].items():
            lines.append(f"| {a['name']} | `{key}` | {fmt_value(p)} | {fmt_value(e)} |")
    lines += ['', '### Mean over the scenarios of the max position error (m); best of each case '
              'in bold', '', '| variant | ' + ' | '.join(cases) + ' | mean |',
              '|---' * (len(cases) + 2) + '|']
    for n in names:
        best = [min(means[c].values()) for c in cases]
        cells = [f'**{means[c][n]:.3f}**' if means[c][n] == b else f'{means[c][n]:.3f}'
                 for c, b in zip(cases, best)]
        lines.append(f'| {n} | ' + ' | '.join(cells) +
                     f' | {statistics.mean(means[c][n] for c in cases):.3f} |')
    lines += ['', '### What each addition is worth (%): added alone to paper, error removed / '
              'removed alone from enhanced, error added', '',
              '| addition | ' + ' | '.join(cases) + ' |', '|---' * (len(cases) + 1) + '|']
    for name, by_case in worth(result).items():
        lines.append(f'| {name} | ' + ' | '.join(f'{g:+.1f} / {r:+.1f}' for g, r in
                                                 (by_case[c] for c in cases)) + ' |')
    by = {(r['scenario'], r['case'], r['variant']): r['metrics'] for r in result['rows']}
    for s in result['scenarios']:
        lines += ['', f'### {s}: max position error (m)', '',
                  '| variant | ' + ' | '.join(cases) + ' |', '|---' * (len(cases) + 1) + '|']
        for n in names:
            lines.append(f'| {n} | ' + ' | '.join(f"{by[(s, c, n)]['max_position_error_m']:.3f}"
                                                  for c in cases) + ' |')
    return '\n'.join(lines) + '\n'


def ablation_plot(result, path):
    """Left: each addition added alone to paper; right: removed alone from enhanced."""
    from hfuzzy_nav.reports.plots import pyplot, save_figure
    plt = pyplot()
    w = worth(result)
    cases = result['cases']
    fig, axes = plt.subplots(1, 2, figsize=(14, 5.5), sharey=False)
    x = np.arange(len(cases))
    width = 0.8 / max(1, len(w))
    titles = ('added alone to paper: share of its error removed (%)',
              'removed alone from enhanced: error added (% of enhanced\'s)')
    for side, (ax, title) in enumerate(zip(axes, titles)):
        for k, (name, by_case) in enumerate(w.items()):
            ax.bar(x + (k - (len(w) - 1) / 2) * width, [by_case[c][side] for c in cases], width,
                   label=name)
        ax.axhline(0.0, color='k', lw=0.8)
        ax.set_xticks(x)
        ax.set_xticklabels(cases, rotation=25, ha='right')
        ax.set_title(title, fontsize=10)
        ax.set_ylabel('mean over scenarios of the max position error (%)')
        ax.grid(True, axis='y', alpha=0.3)
    axes[0].legend(title='addition')
    fig.suptitle('Which of enhanced\'s additions carries its gain over paper (positive: it helps)')
    return save_figure(fig, path)


def ablation_command(out_dir, json_path=None):
    """`hfuzzy-nav bench ablation`: run, print the tables, write .md, .json and .png."""
    result = ablation()
    publish('ablation', result, ablation_markdown(result), ablation_plot, out_dir, json_path)
