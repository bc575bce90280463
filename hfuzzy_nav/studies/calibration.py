"""The calibration behind the `paper_fitted` preset, declared and repeatable:
three open choices of the steering (the v_d and w_d output ranges and the
spread of the phi terms: chosen before the sensitivity was measured, the
two the earlier sweep had moved plus v_d, which sets the lag; the d_e terms,
which move the S-curve as much as v_d does, stay principled) fitted to
Fig. 8 alone (max position error 0.28 m, max orientation error <= 0.07 rad)
on a fixed grid, starting from the principled `paper` preset. The left turn (Fig. 7) and the
velocity profile (Fig. 6) are then predictions, never looked at by the fit.

`hfuzzy-nav bench calibrate [--write-preset]` runs it; test_calibration.py
checks that config/controllers/paper_fitted.yaml holds what it finds."""
import itertools
import math

from hfuzzy_nav.core.config import config_dir
from hfuzzy_nav.core.presets import load_preset, load_preset_dict, preset_path
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.reports.result_files import write_json, write_text
from hfuzzy_nav.sim.simulate import run_closed_loop
from hfuzzy_nav.core.robot import load_robot

BASE_PRESET = 'paper'
FITTED_PRESET = 'paper_fitted'
# Fig. 8, the paper's simulation column: the only figures the fit sees.
TARGET_SCENARIO = 's_curve'
TARGET_POSITION_ERROR_M = 0.28
TARGET_ORIENTATION_BOUND_RAD = 0.07
GRID = {
    'v_d_max_mps': (1.3, 1.35, 1.4, 1.45, 1.5, 1.55, 1.6),
    'w_d_max_radps': (1.5, 2.0, 3.0, 4.0),
    'phi_scale': (0.5, 0.625, 0.75, 0.875, 1.0),
}
PI_ROUNDED = 3.1416      # how the presets write pi: the universe ends, kept where they are


def scaled_terms(terms, factor, ends=(-PI_ROUNDED, PI_ROUNDED)):
    """Term vertices {name: [a, b, c]} times `factor`, the universe ends kept."""
    return {name: [v if v in ends else round(v * factor, 4) for v in abc]
            for name, abc in terms.items()}


def overrides(choice, base=BASE_PRESET):
    """The preset overrides [(key parts, value)] of one grid point."""
    phi = load_preset_dict(preset_path(base))['steering']['inputs']['phi']['terms']
    out = [(('steering', 'outputs', 'v_d', 'range'), [0.0, choice['v_d_max_mps']]),
           (('steering', 'outputs', 'w_d', 'range'), [-choice['w_d_max_radps'], choice['w_d_max_radps']])]
    for name, abc in scaled_terms(phi, choice['phi_scale']).items():
        out.append((('steering', 'inputs', 'phi', 'terms', name), abc))
    return out


def objective(metrics):
    """Squared relative miss of Fig. 8's position error, plus the squared
    relative excess of its orientation error over the paper's bound."""
    pos = (metrics['max_position_error_m'] - TARGET_POSITION_ERROR_M) / TARGET_POSITION_ERROR_M
    excess = max(0.0, metrics['max_orientation_error_rad'] - TARGET_ORIENTATION_BOUND_RAD)
    return pos * pos + (excess / TARGET_ORIENTATION_BOUND_RAD) ** 2


def calibrate(base=BASE_PRESET, grid=GRID, progress=None):
    """{'best': grid point, 'objective', 'figures', 'grid': [rows]} of the fit."""
    scenario = load_scenario(TARGET_SCENARIO)
    robot = load_robot(overrides=scenario.plant_overrides)
    rows = []
    names = list(grid)
    for values in itertools.product(*(grid[n] for n in names)):
        choice = dict(zip(names, values))
        m = run_closed_loop(scenario, load_preset(base, overrides(choice, base)), robot).metrics
        rows.append(dict(choice, max_position_error_m=m['max_position_error_m'],
                         max_orientation_error_rad=m['max_orientation_error_rad'],
                         objective=objective(m)))
        if progress:
            progress(len(rows))
    best = min(rows, key=lambda r: (r['objective'], tuple(r[n] for n in names)))
    return {'base': base, 'scenario': TARGET_SCENARIO,
            'targets': {'max_position_error_m': TARGET_POSITION_ERROR_M,
                        'max_orientation_error_rad_at_most': TARGET_ORIENTATION_BOUND_RAD},
            'best': {n: best[n] for n in names}, 'objective': best['objective'],
            'figures': {k: best[k] for k in ('max_position_error_m', 'max_orientation_error_rad')},
            'grid': rows}


def preset_text(result):
    """config/controllers/paper_fitted.yaml for a calibration result."""
    b = result['best']
    lines = [
        '# Preset "paper_fitted": written by `hfuzzy-nav bench calibrate --write-preset`',
        '# (hfuzzy_nav/studies/calibration.py); do not edit by hand. The principled',
        f'# `{result["base"]}` preset with three open choices fitted to Fig. 8 alone (S-curve:',
        f'# max position error {TARGET_POSITION_ERROR_M} m, max orientation error <= '
        f'{TARGET_ORIENTATION_BOUND_RAD} rad) on a fixed grid;',
        f'# the fit reached {result["figures"]["max_position_error_m"]:.3f} m and '
        f'{result["figures"]["max_orientation_error_rad"]:.3f} rad. Fig. 7 and Fig. 6 are predictions.',
        f'extends: {result["base"]}.yaml',
        'description: the paper\'s hierarchy with its S-curve calibrated to Fig. 8',
        'steering:',
        '  inputs:',
        '    phi:',
        '      terms:',
    ]
    phi = dict(overrides(b, result['base']))
    for parts, value in phi.items():
        if parts[:3] == ('steering', 'inputs', 'phi'):
            lines.append(f'        {parts[-1]}: [{", ".join(f"{v:g}" for v in value)}]')
    lines += ['  outputs:',
              f'    v_d: {{range: [0.0, {b["v_d_max_mps"]:g}]}}                  # m/s',
              f'    w_d: {{range: [{-b["w_d_max_radps"]:g}, {b["w_d_max_radps"]:g}]}}                 # rad/s']
    return '\n'.join(lines) + '\n'


def markdown(result):
    names = list(result['best'])
    out = [f'# Calibration of `{FITTED_PRESET}` (Fig. 8 only)', '',
           f'Base preset `{result["base"]}`; targets: S-curve max position error '
           f'{TARGET_POSITION_ERROR_M} m, max orientation error <= {TARGET_ORIENTATION_BOUND_RAD} rad. '
           f'Best: ' + ', '.join(f'{n} = {result["best"][n]:g}' for n in names)
           + f' (objective {result["objective"]:.4f}).', '',
           '| ' + ' | '.join(names) + ' | max pos (m) | max orient (rad) | objective |',
           '|' + '---|' * (len(names) + 3)]
    for r in sorted(result['grid'], key=lambda r: r['objective']):
        out.append('| ' + ' | '.join(f'{r[n]:g}' for n in names)
                   + f" | {r['max_position_error_m']:.3f} | {r['max_orientation_error_rad']:.3f}"
                   f" | {r['objective']:.4f} |")
    return '\n'.join(out) + '\n'


def calibrate_command(out_dir, write_preset=False):
    total = math.prod(len(v) for v in GRID.values())
    result = calibrate(progress=lambda n: print(f'\rcalibrate: {n}/{total} S-curve runs', end='',
                                                flush=True))
    print()
    write_json(f'{out_dir}/calibration.json', result)
    write_text(f'{out_dir}/calibration.md', markdown(result))
    print(markdown(result).split('\n\n')[1])
    print(f'calibration: {out_dir}/calibration.md, {out_dir}/calibration.json')
    if write_preset:
        path = config_dir() / 'controllers' / f'{FITTED_PRESET}.yaml'
        write_text(path, preset_text(result))
        print(f'preset: {path}')
