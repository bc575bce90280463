"""`hfuzzy-nav bench sensitivity`: every headline figure against every value
the paper leaves open, each moved -20 % and +20 % alone, on the in-process
simulator.

A choice is a function from the base values (the preset's flat values and
the robot description) and a factor to `--set`-style changes
({key: value}, keys as `hfuzzy-nav sim --set` takes them: preset keys,
`robot.X` for the controllers and the plant, `plant.X` for the plant
alone), so every perturbed run can be repeated with `hfuzzy-nav sim`. The
settling band is a parameter of the metric, not of the run: its runs are
the base runs scored again with the band moved."""
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hfuzzy_nav.core.metrics import SETTLING_BAND_M, tracking_metrics
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.studies.bench import Progress
from hfuzzy_nav.sim.simulate import load_run_inputs, simulate

FACTORS = {'-20 %': 0.8, '+20 %': 1.2}
BAND_KEY = 'metric.settling_band_m'    # not a --set key: the metric's parameter

# The headline figures: (scenario, metric key, label).
FIGURES = (
    ('s_curve', 'max_position_error_m', 'S-curve max position error (m)'),
    ('s_curve', 'max_orientation_error_rad', 'S-curve max orientation error (rad)'),
    ('s_curve', 'v_rms_error_mps', 'S-curve v RMS error (m/s)'),
    ('left_turn', 'overshoot_m', 'left turn overshoot (m)'),
    ('left_turn', 'settling_time_s', 'left turn settling time (s)'),
    ('velocity_profile', 'v_rms_error_mps', 'velocity profile v RMS error (m/s)'),
    ('velocity_profile', 'w_rms_error_radps', 'velocity profile w RMS error (rad/s)'),
)


def figure_id(figure):
    return f'{figure[0]}.{figure[1]}'


def _base_value(key, values, robot):
    """The unperturbed value of a choice's key."""
    head, _, rest = key.partition('.')
    if head in ('robot', 'plant'):
        return robot[rest]
    if key == BAND_KEY:
        return SETTLING_BAND_M
    return values[key]


def _times(value, factor):
    """value x factor, to 12 significant digits (19.2, not 19.200000000000003)."""
    if isinstance(value, (list, tuple)):
        return [_times(v, factor) for v in value]
    return float(f'{value * factor:.12g}')


def _scaled(*keys):
    """The keys' values times the factor, all together."""
    def changes(values, robot, factor):
        return {k: _times(_base_value(k, values, robot), factor) for k in keys}
    return changes


def _fs_terms(name, keep_bounds):
    """Every point of every term of the FS input `name` times the factor.
    keep_bounds (phi): points at the universe's bounds (the shoulders at
    +-pi) stay, the others are clipped to the universe. Otherwise (d_e):
    the universe's upper bound grows to the last foot if it must."""
    prefix = f'steering.inputs.{name}.'

    def changes(values, robot, factor):
        lo, hi = values[prefix + 'universe']
        terms = {k: v for k, v in values.items() if k.startswith(prefix + 'terms.')}
        if not terms:
            raise KeyError(prefix + 'terms')
        if keep_bounds:
            return {k: [p if p in (lo, hi) else min(max(_times(p, factor), lo), hi) for p in abc]
                    for k, abc in terms.items()}
        out = {k: _times(abc, factor) for k, abc in terms.items()}
        top = max(max(abc) for abc in out.values())
        if top > hi:
            out[prefix + 'universe'] = [lo, top]
        return out
    return changes


@dataclass(frozen=True)
class Choice:
    id: str
    label: str
    changes: object      # (preset values, robot mapping, factor) -> {key: value}


def _loop(loop, key):
    return f'velocity_loops.{loop}.{key}'


CHOICES = (
    Choice('d_e_terms', 'FS d_e terms (all scaled)', _fs_terms('d_e', keep_bounds=False)),
    Choice('phi_terms', 'FS phi terms (all scaled, +-pi kept)', _fs_terms('phi', keep_bounds=True)),
    Choice('v_d_range', 'FS v_d output range', _scaled('steering.outputs.v_d.range')),
    Choice('w_d_range', 'FS w_d output range', _scaled('steering.outputs.w_d.range')),
    Choice('E_v', 'PFLC error scale E_v', _scaled(_loop('linear', 'error_scale_mps'))),
    Choice('D_v', 'PFLC error-change scale D_v',
           _scaled(_loop('linear', 'error_change_scale_mps'))),
    Choice('E_w', 'PFAC error scale E_w', _scaled(_loop('angular', 'error_scale_radps'))),
    Choice('D_w', 'PFAC error-change scale D_w',
           _scaled(_loop('angular', 'error_change_scale_radps'))),
    Choice('K_v', 'PFLC feed-forward K_v', _scaled(_loop('linear', 'feedforward_gain_V_per_mps'))),
    Choice('C_v', 'PFLC output scale C_v', _scaled(_loop('linear', 'output_scale_V'))),
    Choice('K_w', 'PFAC feed-forward K_w',
           _scaled(_loop('angular', 'feedforward_gain_V_per_radps'))),
    Choice('C_w', 'PFAC output scale C_w', _scaled(_loop('angular', 'output_scale_V'))),
    Choice('friction', 'plant friction (viscous and Coulomb)',
           _scaled('plant.viscous_friction_Nms_per_rad', 'plant.coulomb_friction_Nm')),
    Choice('supply', 'supply voltage (controllers and plant)', _scaled('robot.supply_voltage_V')),
    Choice('settling_band', 'settling band of settling_time_s', _scaled(BAND_KEY)),
)


def assignments(changes):
    """{key: value} as `--set KEY=VALUE` texts (JSON is YAML flow style)."""
    return [f'{k}={json.dumps(v)}' for k, v in changes.items() if k != BAND_KEY]


def rescore(result, settling_band_m):
    """The metrics of a RunResult with another settling band (the run is not repeated)."""
    c = result.columns.index
    return tracking_metrics(*(result.log[:, c(k)] for k in
                              ('t_s', 'x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps')),
                            result.reference, settling_band_m=settling_band_m)


def _change(value, base):
    if value is None or base is None:
        return None, None
    delta = value - base
    pct = 100.0 * delta / base if base else (0.0 if delta == 0 else None)
    return delta, pct


def sensitivity(controller='paper', choices=CHOICES, figures=FIGURES, progress=True):
    """The base run and each choice at each factor: a JSON-ready mapping."""
    from hfuzzy_nav.core.robot import load_robot_dict
    t0 = time.perf_counter()
    values = load_preset(controller).values
    robot, _ = load_robot_dict()
    scenarios = list(dict.fromkeys(f[0] for f in figures))
    applicable, skipped = [], []
    for choice in choices:
        try:
            choice.changes(values, robot, 1.0)
        except KeyError as exc:
            skipped.append({'id': choice.id, 'label': choice.label, 'missing': str(exc)})
        else:
            applicable.append(choice)
    simulated = sum(BAND_KEY not in c.changes(values, robot, 1.0) for c in applicable)
    bar = Progress(len(scenarios) * (1 + len(FACTORS) * simulated), 'bench sensitivity') \
        if progress else None

    count = []

    def run(scenario, sets=(), what='base'):
        result = simulate(load_run_inputs(scenario, controller, sets))
        count.append(scenario)
        if bar:
            bar.step(f'{scenario} / {what}')
        return result

    base_runs = {s: run(s) for s in scenarios}
    base = {figure_id(f): base_runs[f[0]].metrics[f[1]] for f in figures}
    rows = []
    for choice in applicable:
        entry = {'id': choice.id, 'label': choice.label,
                 'base': choice.changes(values, robot, 1.0), 'runs': {}}
        for label, factor in FACTORS.items():
            changes = choice.changes(values, robot, factor)
            if BAND_KEY in changes:
                metrics = {s: rescore(r, changes[BAND_KEY]) for s, r in base_runs.items()}
            else:
                sets = assignments(changes)
                metrics = {s: run(s, sets, f'{choice.id} {label}').metrics for s in scenarios}
            figs = {}
            for f in figures:
                value = metrics[f[0]][f[1]]
                delta, pct = _change(value, base[figure_id(f)])
                figs[figure_id(f)] = {'value': value, 'change': delta, 'change_pct': pct}
            entry['runs'][label] = {'factor': factor, 'changes': changes,
                                    'set': assignments(changes), 'figures': figs}
        rows.append(entry)
    return {'controller': controller, 'factors': FACTORS,
            'figures': [{'id': figure_id(f), 'scenario': f[0], 'metric': f[1], 'label': f[2],
                         'base': base[figure_id(f)]} for f in figures],
            'choices': rows, 'skipped': skipped, 'runs': len(count),
            'wall_time_s': time.perf_counter() - t0}


# ---------------------------------------------------------------- output

def fmt_value(v):
    """A value for a table: 4 significant digits, None as never."""
    if v is None:
        return 'never'
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(fmt_value(x) for x in v) + ']'
    return f'{v:.4g}' if isinstance(v, float) else str(v)


def describe(changes):
    """A choice's values in a few words: term families by their vertices."""
    vertices = [abc[1] for k, abc in changes.items() if '.terms.' in k]
    rest = {k: v for k, v in changes.items() if '.terms.' not in k}
    if not vertices and len(rest) == 1:
        return fmt_value(next(iter(rest.values())))
    parts = [f'vertices {fmt_value(vertices)}'] if vertices else []
    return ', '.join(parts + [f'{k.rsplit(".", 1)[1]} {fmt_value(v)}' for k, v in rest.items()])


def _pct(p):
    return 'n/a' if p is None else f'{p:+.1f}'


def _effect(choice, fid):
    """The largest |change %| of a figure over the factors (for sorting)."""
    return max((abs(r['figures'][fid]['change_pct'] or 0.0) for r in choice['runs'].values()),
               default=0.0)


def sensitivity_markdown(result):
    figs, choices = result['figures'], result['choices']
    labels = list(result['factors'])
    lines = [f"Controller `{result['controller']}`; each choice moved {' and '.join(labels)} "
             f"alone; {result['runs']} simulated runs in {result['wall_time_s']:.1f} s.", '',
             '### The choices', '',
             '| choice | keys | base | ' + ' | '.join(labels) + ' |',
             '|---' * (3 + len(labels)) + '|']
    for c in choices:
        keys = sorted({k.rsplit('.terms.', 1)[0] + '.terms.*' if '.terms.' in k else k
                       for k in c['base']})
        lines.append(f"| {c['label']} | {', '.join(f'`{k}`' for k in keys)} | "
                     + ' | '.join(describe(ch) for ch in [c['base']] +
                                  [c['runs'][lb]['changes'] for lb in labels]) + ' |')
    for s in result['skipped']:
        lines.append(f"| {s['label']} | not in this preset ({s['missing']}) | | |")
    lines += ['', f"### Change of each figure (%) at {' / '.join(labels)}", '',
              '| choice | ' + ' | '.join(f['label'] for f in figs) + ' |',
              '|---' * (1 + len(figs)) + '|',
              '| *base value* | ' + ' | '.join(fmt_value(f['base']) for f in figs) + ' |']
    for c in choices:
        lines.append(f"| {c['label']} | " + ' | '.join(
            ' / '.join(_pct(c['runs'][lb]['figures'][f['id']]['change_pct']) for lb in labels)
            for f in figs) + ' |')
    for f in figs:
        lines += ['', f"### {f['label']}: base {fmt_value(f['base'])}, largest effect first", '',
                  '| choice | ' + ' | '.join(f'at {lb} | change | %' for lb in labels) + ' |',
                  '|---' * (1 + 3 * len(labels)) + '|']
        for c in sorted(choices, key=lambda c: -_effect(c, f['id'])):
            cells = []
            for lb in labels:
                r = c['runs'][lb]['figures'][f['id']]
                delta = 'n/a' if r['change'] is None else f"{r['change']:+.4g}"
                cells += [fmt_value(r['value']), delta, _pct(r['change_pct'])]
            lines.append(f"| {c['label']} | " + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def tornado_plot(result, path):
    """One panel per figure: the change (%) at each factor of each choice, largest on top."""
    from hfuzzy_nav.reports.plots import pyplot, save_figure
    plt = pyplot()
    figs, choices = result['figures'], result['choices']
    ncols = min(4, len(figs))
    nrows = -(-len(figs) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 0.32 * len(choices) * nrows + 2.5),
                             squeeze=False)
    for ax in axes.flat[len(figs):]:
        ax.axis('off')
    for ax, f in zip(axes.flat, figs):
        order = sorted(choices, key=lambda c: _effect(c, f['id']))   # largest at the top
        y = np.arange(len(order))
        for k, (lb, color) in enumerate(zip(result['factors'], ('C0', 'C3'))):
            pct = [c['runs'][lb]['figures'][f['id']]['change_pct'] for c in order]
            ax.barh(y + (0.2 if k else -0.2), [p or 0.0 for p in pct], 0.4, color=color, label=lb)
            for yy, p in zip(y, pct):
                if p is None:
                    ax.text(0, yy + (0.2 if k else -0.2), ' n/a', va='center', fontsize=7)
        ax.axvline(0.0, color='k', lw=0.8)
        ax.set_yticks(y)
        ax.set_yticklabels([c['label'] for c in order], fontsize=8)
        ax.set_xlabel('change of the figure (%)')
        ax.set_title(f"{f['label']}\nbase {fmt_value(f['base'])}", fontsize=9)
        ax.grid(True, axis='x', alpha=0.3)
    axes.flat[0].legend(title='choice moved', fontsize=8)
    fig.suptitle(f"Sensitivity of the headline figures, controller {result['controller']}")
    return save_figure(fig, path)


def publish(name, result, markdown, plot, out_dir, json_path=None):
    """Print the tables; write OUT/NAME.md, the JSON (OUT/NAME.json or json_path) and
    OUT/NAME.png (plot(result, path))."""
    from hfuzzy_nav.reports.result_files import write_json, write_text
    print(markdown)
    out = Path(out_dir)
    paths = [out / f'{name}.md', Path(json_path or out / f'{name}.json')]
    write_text(paths[0], f'# hfuzzy-nav bench {name}\n\n' + markdown)
    write_json(paths[1], result)
    paths.append(plot(result, out / f'{name}.png'))
    for p in paths:
        print(f'written: {p}')


def sensitivity_command(controller, out_dir, json_path=None):
    """`hfuzzy-nav bench sensitivity`: run, print the tables, write .md, .json and .png."""
    result = sensitivity(controller)
    publish('sensitivity', result, sensitivity_markdown(result), tornado_plot, out_dir, json_path)
