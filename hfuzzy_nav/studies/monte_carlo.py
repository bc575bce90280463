"""`hfuzzy-nav bench control --monte-carlo N [--seed S]`: every controller on
the same N random plants, drawn from the distributions of
config/monte_carlo.yaml (MONTE_CARLO_SCHEMA), in one `simulate_batch` call.

A draw is a scenario and a plant: robot.yaml with the drawn values as plant
overrides (after the scenario's own). The controllers read the nominal
robot.yaml, as in the fixed matrix of `bench control`. `draw_cases(n, seed)`
is pure and deterministic: numpy's default_rng(seed) gives one uniform per
drawn quantity per draw (an n x len(COLUMNS) array, row by row), each turned
into its distribution by its inverse CDF, so draw i is the same whatever n
is (draw_cases(8, s)[:4] == draw_cases(4, s)).

The summary, per controller: p50, p95 and max over the draws of every
tracking metric (settling_time_s None, never settled, counts as inf and is
counted), the saturated fraction, and the share of draws where it has the
lowest max_position_error_m (a tie shares the draw equally)."""
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hfuzzy_nav.core.config import config_dir, deep_merge, load_yaml
from hfuzzy_nav.core.errors import ConfigError, HfuzzyError
from hfuzzy_nav.core.metrics import METRIC_KEYS
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.scenarios import builtin_scenarios, load_scenario
from hfuzzy_nav.core.schema import Param, Schema
from hfuzzy_nav.studies.bench import CONTROLLERS

MAX_DRAWS = 100_000
MAX_SEED = 2 ** 63 - 1
MAX_CHOICES = 100
TIMING_KEYS = ('wall_time_s', 'real_time_factor', 'sim_duration_s')
TRACKING_KEYS = tuple(k for k in METRIC_KEYS if k not in TIMING_KEYS)
BEST_BY = 'max_position_error_m'
PLOTTED = ('max_position_error_m', 'rms_position_error_m')


def _uniform(name, unit, what, low, high):
    return [Param(f'{name}.{end}', 'double', unit, f'{what}: {end} end of the uniform range',
                  low=low, high=high, read_only=True) for end in ('low', 'high')]


def _normal(name, what, high):
    return [
        Param(f'{name}.mean', 'double', '', f'{what}: mean of the normal', low=0.0, low_open=True,
              high=high, read_only=True),
        Param(f'{name}.sd', 'double', '', f'{what}: standard deviation (0: the mean)', low=0.0,
              high=1.0, read_only=True),
        *(Param(f'{name}.{end}', 'double', '', f'{what}: {end} truncation bound', low=0.0,
                low_open=True, high=high, read_only=True) for end in ('low', 'high')),
    ]


# Every key of config/monte_carlo.yaml; all of them must be there.
MONTE_CARLO_SCHEMA = Schema('Monte-Carlo distributions (`config/monte_carlo.yaml`)', [
    Param('scenario.choices', 'string_array', '', 'position-mode built-in scenarios a draw may '
          'run, each equally likely', read_only=True),
    *_uniform('payload_kg', 'kg', 'point mass at the centre of mass', 0.0, 500.0),
    *_uniform('viscous_friction_scale', '', 'factor on viscous_friction_Nms_per_rad', 0.0, 10.0),
    *_uniform('coulomb_friction_scale', '', 'factor on coulomb_friction_Nm', 0.0, 10.0),
    *_normal('armature_resistance_scale', 'factor on each motor\'s armature_resistance_ohm', 5.0),
    *_normal('back_emf_constant_scale', 'factor on each motor\'s back_emf_constant_Vs_per_rad',
             5.0),
    Param('motor_swap_probability', 'double', '', 'chance that the left and right motors trade '
          'places', low=0.0, high=1.0, read_only=True),
    Param('encoder_ticks_per_rev.choices', 'double_array', 'ticks', 'encoder resolutions a draw '
          'may have (whole numbers; 0: ideal), each equally likely', low=0.0, high=1e6,
          read_only=True),
    *_uniform('encoder_noise_std_rad', 'rad', 'Gaussian noise on each encoder reading', 0.0, 0.1),
    *_uniform('slope_rad', 'rad', 'slope of the ground plane', -0.5, 0.5),
    *_uniform('slope_downhill_direction_rad', 'rad', 'world direction gravity pulls towards',
              -10.0, 10.0),
    *_uniform('disturbance_force_N', 'N', 'amplitude of the sinusoidal force', 0.0, 1000.0),
    *_uniform('disturbance_torque_Nm', 'N m', 'amplitude of the sinusoidal yaw torque', 0.0, 500.0),
    *_uniform('slip_ratio', '', 'longitudinal slip of each wheel, drawn apart', 0.0, 0.5),
])

# One uniform per column per draw, in this order (appending a column keeps no
# old stream: the array is row-major, so a new column shifts every later draw).
COLUMNS = ('scenario', 'payload_kg', 'viscous_friction_scale', 'coulomb_friction_scale',
           'left_armature_resistance_scale', 'right_armature_resistance_scale',
           'left_back_emf_constant_scale', 'right_back_emf_constant_scale', 'motor_swap',
           'encoder_ticks_per_rev', 'encoder_noise_std_rad', 'slope_rad',
           'slope_downhill_direction_rad', 'disturbance_force_N', 'disturbance_torque_Nm',
           'left_slip_ratio', 'right_slip_ratio', 'seed')


def default_spec_file():
    return config_dir() / 'monte_carlo.yaml'


def position_scenarios():
    """The built-in scenarios in position mode: what a draw may run."""
    return [s for s in builtin_scenarios() if load_scenario(s).mode == 'position']


@dataclass(frozen=True)
class MonteCarloSpec:
    values: dict            # {dotted key: checked value}, every key of MONTE_CARLO_SCHEMA
    source: str

    def get(self, key):
        return self.values[key]

    @property
    def scenarios(self):
        return tuple(self.values['scenario.choices'])

    @property
    def ticks(self):
        return tuple(int(t) for t in self.values['encoder_ticks_per_rev.choices'])

    def describe(self):
        """[(quantity, distribution text)] in the file's order."""
        v = self.values
        out = [('scenario', 'one of ' + ', '.join(self.scenarios))]
        for name in ('payload_kg', 'viscous_friction_scale', 'coulomb_friction_scale'):
            out.append((name, _uniform_text(v, name)))
        for name in ('armature_resistance_scale', 'back_emf_constant_scale'):
            out.append((name, f"per motor: normal mean {v[name + '.mean']:g}, "
                              f"sd {v[name + '.sd']:g}, "
                              f"truncated to [{v[name + '.low']:g}, {v[name + '.high']:g}]"))
        out.append(('motor_swap_probability', f"{v['motor_swap_probability']:g}"))
        out.append(('encoder_ticks_per_rev', 'one of ' + ', '.join(str(t) for t in self.ticks)
                    + ' (0: ideal)'))
        for name in ('encoder_noise_std_rad', 'slope_rad', 'slope_downhill_direction_rad',
                     'disturbance_force_N', 'disturbance_torque_Nm'):
            out.append((name, _uniform_text(v, name)))
        out.append(('slip_ratio', 'per wheel: ' + _uniform_text(v, 'slip_ratio')))
        return out


def _uniform_text(v, name):
    return f"uniform [{v[name + '.low']:g}, {v[name + '.high']:g}]"


def spec_from_dict(data, source):
    """A checked MonteCarloSpec from a mapping nested as in the file; errors name the key."""
    values = MONTE_CARLO_SCHEMA.check_tree(data, source, ignore=('description',))
    for param in MONTE_CARLO_SCHEMA:
        if param.name not in values:
            raise ConfigError(source, param.name, 'missing')
    for name in dict.fromkeys(p.name.rsplit('.', 1)[0] for p in MONTE_CARLO_SCHEMA
                              if p.name.endswith('.high')):
        low, high = values[name + '.low'], values[name + '.high']
        if high < low:
            raise ConfigError(source, name + '.high',
                              f'must be >= {name}.low ({low:g}), got {high:g}')
        if name + '.mean' in values and not low <= values[name + '.mean'] <= high:
            raise ConfigError(source, name + '.mean', f'must lie in [{name}.low, {name}.high] = '
                              f'[{low:g}, {high:g}], got {values[name + ".mean"]:g}')
    allowed = position_scenarios()
    _check_choices(values, 'scenario.choices', source)
    for k, s in enumerate(values['scenario.choices']):
        if s not in allowed:
            raise ConfigError(source, f'scenario.choices[{k}]', f'{s!r} is not a position-mode '
                              f'built-in scenario; these are: {", ".join(allowed)}')
    _check_choices(values, 'encoder_ticks_per_rev.choices', source)
    for k, t in enumerate(values['encoder_ticks_per_rev.choices']):
        if not float(t).is_integer():
            raise ConfigError(source, f'encoder_ticks_per_rev.choices[{k}]',
                              f'expected a whole number of ticks, got {t:g}')
    return MonteCarloSpec(values, str(source))


def _check_choices(values, key, source):
    choices = values[key]
    if not 1 <= len(choices) <= MAX_CHOICES:
        raise ConfigError(source, key, f'must list 1 to {MAX_CHOICES} choices, got {len(choices)}')
    if len(set(choices)) != len(choices):
        raise ConfigError(source, key, f'lists a choice twice: {choices}')


def load_spec(spec=None):
    """A MonteCarloSpec: `spec` itself, or read from a path (default config/monte_carlo.yaml)."""
    if isinstance(spec, MonteCarloSpec):
        return spec
    if isinstance(spec, dict):
        return spec_from_dict(spec, 'monte carlo distributions')
    path = Path(spec) if spec is not None else default_spec_file()
    return spec_from_dict(load_yaml(path), str(path))


# ---------------------------------------------------------------- draws

def _uniform_of(u, v, name):
    return v[name + '.low'] + (v[name + '.high'] - v[name + '.low']) * u


def _truncated_normal(u, v, name):
    """The truncated normal's inverse CDF at u (sd 0: the mean)."""
    from scipy.special import ndtr, ndtri
    mean, sd, low, high = (v[f'{name}.{k}'] for k in ('mean', 'sd', 'low', 'high'))
    if sd == 0.0:
        return np.full_like(u, mean)
    a, b = ndtr((low - mean) / sd), ndtr((high - mean) / sd)
    return np.clip(mean + sd * ndtri(a + (b - a) * u), low, high)


def _choice(u, k):
    return np.minimum((u * k).astype(np.int64), k - 1)


def _sample(u, spec):
    """{column: n values} of the uniforms u (n x len(COLUMNS))."""
    v = spec.values
    col = {name: u[:, k] for k, name in enumerate(COLUMNS)}
    ticks = np.array(spec.ticks, dtype=np.int64)
    out = {
        'scenario': _choice(col['scenario'], len(spec.scenarios)),
        'motor_swap': col['motor_swap'] < v['motor_swap_probability'],
        'encoder_ticks_per_rev': ticks[_choice(col['encoder_ticks_per_rev'], len(ticks))],
        'seed': _choice(col['seed'], 2 ** 31),   # robot.yaml's random_seed range, [0, 2^31 - 1]
    }
    for name in ('payload_kg', 'viscous_friction_scale', 'coulomb_friction_scale',
                 'encoder_noise_std_rad', 'slope_rad', 'slope_downhill_direction_rad',
                 'disturbance_force_N', 'disturbance_torque_Nm'):
        out[name] = _uniform_of(col[name], v, name)
    for side in ('left', 'right'):
        out[f'{side}_slip_ratio'] = _uniform_of(col[f'{side}_slip_ratio'], v, 'slip_ratio')
        for name in ('armature_resistance_scale', 'back_emf_constant_scale'):
            out[f'{side}_{name}'] = _truncated_normal(col[f'{side}_{name}'], v, name)
    return out


def _plant_overrides(value, base):
    """The nested robot.yaml overrides of one draw's values, on the mapping `base`."""
    motors = {side: dict(base[f'{side}_motor']) for side in ('left', 'right')}
    if value['motor_swap']:
        motors = {'left': motors['right'], 'right': motors['left']}
    for side, motor in motors.items():
        motor['armature_resistance_ohm'] = (motor['armature_resistance_ohm']
                                            * value[f'{side}_armature_resistance_scale'])
        motor['back_emf_constant_Vs_per_rad'] = (motor['back_emf_constant_Vs_per_rad']
                                                 * value[f'{side}_back_emf_constant_scale'])
    return {
        'payload_kg': value['payload_kg'],
        'viscous_friction_Nms_per_rad': base['viscous_friction_Nms_per_rad']
        * value['viscous_friction_scale'],
        'coulomb_friction_Nm': base['coulomb_friction_Nm'] * value['coulomb_friction_scale'],
        'left_motor': motors['left'],
        'right_motor': motors['right'],
        'encoder_ticks_per_rev': value['encoder_ticks_per_rev'],
        'encoder_noise_std_rad': value['encoder_noise_std_rad'],
        'slope_rad': value['slope_rad'],
        'slope_downhill_direction_rad': value['slope_downhill_direction_rad'],
        'disturbance_force_N': value['disturbance_force_N'],
        'disturbance_torque_Nm': value['disturbance_torque_Nm'],
        'left_slip_ratio': value['left_slip_ratio'],
        'right_slip_ratio': value['right_slip_ratio'],
        'random_seed': value['seed'],
    }


def _python(x):
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def check_draw_count(n, seed):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_DRAWS:
        raise HfuzzyError(f'--monte-carlo: the number of draws must be in [1, {MAX_DRAWS}], '
                          f'got {n}')
    if (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
            or not 0 <= seed <= MAX_SEED):
        raise HfuzzyError(f'--seed: must be an integer in [0, 2^63 - 1], got {seed}')


def draw_cases(n, seed, spec=None):
    """n draws [{'draw': i, 'scenario': name, 'plant_overrides': {nested robot.yaml keys},
    'seed': encoder noise seed (also plant_overrides['random_seed']), 'values': {column: the
    drawn value}}], the same for the same (n, seed, spec). The plant of a draw is
    load_robot(overrides=deep_merge(scenario.plant_overrides, plant_overrides)); the scale
    factors act on robot.yaml with the scenario's plant overrides, after the motor swap."""
    from hfuzzy_nav.core.robot import load_robot_dict
    check_draw_count(n, seed)
    spec = load_spec(spec)
    u = np.random.default_rng(seed).random((n, len(COLUMNS)))
    sampled = _sample(u, spec)
    robot, _ = load_robot_dict()
    bases = {}
    draws = []
    for i in range(n):
        value = {k: _python(sampled[k][i]) for k in COLUMNS}
        name = spec.scenarios[value['scenario']]
        value['scenario'] = name
        if name not in bases:
            bases[name] = deep_merge(robot, load_scenario(name).plant_overrides)
        draws.append({'draw': i, 'scenario': name,
                      'plant_overrides': _plant_overrides(value, bases[name]),
                      'seed': value['seed'], 'values': value})
    return draws


def draw_plant(draw, scenario=None):
    """The RobotParams the plant of `draw` simulates."""
    from hfuzzy_nav.core.robot import load_robot
    scenario = scenario or load_scenario(draw['scenario'])
    return load_robot(overrides=deep_merge(scenario.plant_overrides, draw['plant_overrides']),
                      overrides_source=f"monte carlo draw {draw['draw']}")


# ---------------------------------------------------------------- runs

def _shown_path(source):
    """A path under the package root as config/..., so reports do not carry this machine's paths."""
    try:
        return str(Path(source).resolve().relative_to(config_dir().parent))
    except ValueError:
        return str(source)


def monte_carlo(n, seed, controllers=CONTROLLERS, spec=None, progress=True):
    """Every controller on the same n draws, in one simulate_batch call: {'rows':
    [{controller, draw, scenario, metrics, saturated_fraction}], 'summary': summarize(rows),
    'draws', n, seed, the distributions, and the wall times (s)}."""
    from hfuzzy_nav.core.robot import load_robot_dict, robot_from_dict
    from hfuzzy_nav.sim.batch_sim import RunInputs, simulate_batch
    t0 = time.perf_counter()
    check_draw_count(n, seed)
    controllers = tuple(controllers)
    if not controllers:
        raise HfuzzyError('monte carlo: no controller to run')
    spec = load_spec(spec)
    draws = draw_cases(n, seed, spec)
    presets = {c: load_preset(c) for c in controllers}
    scenarios = {name: load_scenario(name) for name in sorted({d['scenario'] for d in draws})}
    base, path = load_robot_dict()
    model = robot_from_dict(base, path)     # what the controllers read; the draws perturb the plant
    plants = [robot_from_dict(deep_merge(base, deep_merge(scenarios[d['scenario']].plant_overrides,
                                                          d['plant_overrides'])),
                              f"{path} with monte carlo draw {d['draw']}") for d in draws]
    cases, keys = [], []
    for c in controllers:
        for d, plant in zip(draws, plants):
            cases.append(RunInputs(scenarios[d['scenario']], presets[c], model, plant))
            keys.append((c, d))
    if progress:
        print(f'monte carlo: {len(cases)} runs ({len(controllers)} controllers x {n} draws) in one '
              'simulate_batch call ...', file=sys.stderr, flush=True)
    batch = simulate_batch(cases)
    rows = [{'controller': c, 'draw': d['draw'], 'scenario': d['scenario'], 'metrics': m,
             'saturated_fraction': float(s)}
            for (c, d), m, s in zip(keys, batch.metrics, batch.saturated_fraction)]
    summary = summarize(rows, controllers)
    return {'n': n, 'seed': seed, 'distributions': _shown_path(spec.source), 'spec': spec.values,
            'controllers': list(controllers), 'wall_time_s': time.perf_counter() - t0,
            'batch_wall_time_s': batch.wall_time_s, 'simulated_s': batch.simulated_s,
            'summary': summary, 'draws': draws, 'rows': rows}


def _finite_or_inf(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return math.inf
    return float(value)


def percentile(values, q):
    """The q-th percentile by linear interpolation between order statistics (numpy's
    default method), defined with inf among the values: interpolating towards inf is inf."""
    v = sorted(values)
    if not v:
        return None
    h = (len(v) - 1) * q / 100.0
    lo = int(math.floor(h))
    frac = h - lo
    if frac == 0.0 or v[lo] == v[lo + 1]:
        return v[lo]
    if math.isinf(v[lo + 1]):
        return math.inf
    return v[lo] + (v[lo + 1] - v[lo]) * frac


def _stats(values):
    return {'p50': percentile(values, 50), 'p95': percentile(values, 95), 'max': max(values)}


def summarize(rows, controllers=None):
    """{controller: {'draws', 'metrics': {key: {p50, p95, max, n_inf}}, 'never_settled',
    'saturated_fraction': {p50, p95, max}, 'best_share', 'best_draws'}} of rows
    [{controller, draw, scenario, metrics, saturated_fraction}]. A metric that is None
    (settling_time_s: never settled) or NaN counts as inf (n_inf of them). best_share: the
    share of draws where the controller's max_position_error_m is the lowest among the
    controllers run on that draw; k tied controllers get 1/k of it each."""
    if controllers is None:
        controllers = list(dict.fromkeys(r['controller'] for r in rows))
    by_ctrl = {c: [r for r in rows if r['controller'] == c] for c in controllers}
    by_draw = {}
    for r in rows:
        if r['controller'] in by_ctrl:
            by_draw.setdefault(r['draw'], {})[r['controller']] = _finite_or_inf(
                r['metrics'].get(BEST_BY))
    best = dict.fromkeys(controllers, 0.0)
    for errors in by_draw.values():
        low = min(errors.values())
        winners = [c for c, e in errors.items() if e == low]
        for c in winners:
            best[c] += 1.0 / len(winners)
    out = {}
    for c, mine in by_ctrl.items():
        metrics = {}
        for key in TRACKING_KEYS:
            values = [_finite_or_inf(r['metrics'].get(key)) for r in mine]
            metrics[key] = dict(_stats(values) if values else dict.fromkeys(('p50', 'p95', 'max')),
                                n_inf=sum(math.isinf(x) for x in values))
        sat = [float(r['saturated_fraction']) for r in mine]
        out[c] = {'draws': len(mine), 'metrics': metrics,
                  'never_settled': metrics['settling_time_s']['n_inf'],
                  'saturated_fraction': _stats(sat) if sat else None,
                  'best_draws': best[c],
                  'best_share': best[c] / len(by_draw) if by_draw else None}
    return out


# ---------------------------------------------------------------- output

def _num(x):
    if x is None:
        return 'n/a'
    if math.isinf(x):
        return 'inf'
    return f'{x:.3g}'


def monte_carlo_markdown(result):
    ctrls = result['controllers']
    summary = result['summary']
    n = result['n']
    lines = [f"N = {n} draws x {len(ctrls)} controllers = {n * len(ctrls)} runs, seed "
             f"{result['seed']}, distributions `{result['distributions']}`.", '',
             f"Wall time {result['wall_time_s']:.1f} s measured for the whole command "
             f"(simulate_batch {result['batch_wall_time_s']:.1f} s for {result['simulated_s']:.0f} "
             f"simulated s). The controllers read the nominal robot.yaml; each draw perturbs the "
             'plant only, and every controller runs the same draws.', '']
    lines += ['### Summary: p50 / p95 / max over the draws (lowest p95 in bold)', '',
              '| metric | ' + ' | '.join(ctrls) + ' |', '|---' * (len(ctrls) + 1) + '|']
    lines.append(f'| best share (lowest {BEST_BY}; ties shared) | ' + ' | '.join(
        f"{100 * summary[c]['best_share']:.1f} %" for c in ctrls) + ' |')

    def row(label, stats):
        p95 = [s['p95'] for s in stats]
        low = min(p95)
        cells = []
        for s in stats:
            text = f"{_num(s['p50'])} / {_num(s['p95'])} / {_num(s['max'])}"
            cells.append(f'**{text}**' if s['p95'] == low and len(stats) > 1 else text)
        lines.append(f'| {label} | ' + ' | '.join(cells) + ' |')

    for key in TRACKING_KEYS:
        row(key, [summary[c]['metrics'][key] for c in ctrls])
    lines.append('| never settled (draws) | ' + ' | '.join(
        f"{summary[c]['never_settled']} of {summary[c]['draws']}" for c in ctrls) + ' |')
    row('saturated fraction', [summary[c]['saturated_fraction'] for c in ctrls])
    lines += ['', 'settling_time_s: a run that never settled into the '
              f'{_settling_band()} m band counts as inf for its percentiles (JSON writes inf as '
              'null). Percentiles interpolate linearly between order statistics (numpy\'s '
              'default); the saturated fraction is the share of control samples with a wheel '
              'command at the supply voltage.', '']
    scenarios = sorted({r['scenario'] for r in result['rows']})
    count = {s: sum(d['scenario'] == s for d in result['draws']) for s in scenarios}
    lines += [f'### p50 of {BEST_BY} by scenario (m)', '',
              '| scenario | draws | ' + ' | '.join(ctrls) + ' |', '|---' * (len(ctrls) + 2) + '|']
    for s in scenarios:
        cells = []
        for c in ctrls:
            values = [_finite_or_inf(r['metrics'].get(BEST_BY)) for r in result['rows']
                      if r['controller'] == c and r['scenario'] == s]
            cells.append(_num(percentile(values, 50)))
        lines.append(f'| {s} | {count[s]} | ' + ' | '.join(cells) + ' |')
    lines += ['', f"### Distributions (`{result['distributions']}`)", '',
              '| quantity | distribution |', '|---|---|']
    lines += [f'| {q} | {text} |' for q, text in MonteCarloSpec(result['spec'], '').describe()]
    return '\n'.join(lines) + '\n'


def _settling_band():
    from hfuzzy_nav.core.metrics import SETTLING_BAND_M
    return f'{SETTLING_BAND_M:g}'


def monte_carlo_plot(result, path):
    """ECDFs over the draws of max and RMS position error, one line per controller, log x."""
    from hfuzzy_nav.reports.plots import pyplot, save_figure
    plt = pyplot()
    fig, axes = plt.subplots(1, len(PLOTTED), figsize=(6 * len(PLOTTED), 4.8), squeeze=False)
    for ax, key in zip(axes.flat, PLOTTED):
        for c in result['controllers']:
            values = np.sort([_finite_or_inf(r['metrics'].get(key)) for r in result['rows']
                              if r['controller'] == c])
            values = values[np.isfinite(values)]
            if values.size == 0:
                continue
            ecdf = np.arange(1, values.size + 1) / values.size
            ax.step(np.maximum(values, 1e-6), ecdf, where='post', label=c)
        for q in (0.5, 0.95):
            ax.axhline(q, color='k', lw=0.6, ls=':')
        ax.set_xscale('log')
        ax.set_ylim(0.0, 1.02)
        ax.set_xlabel(f'{key} (m)')
        ax.set_ylabel('share of draws at or below')
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Monte Carlo: {result['n']} random plants (seed {result['seed']}), "
                 'the same draws for every controller')
    return save_figure(fig, path)


def monte_carlo_command(n, seed, out_dir, controllers=CONTROLLERS, spec=None):
    """`hfuzzy-nav bench control --monte-carlo N`: run, print the summary and the wall time,
    write OUT/monte_carlo.md, .json and .png."""
    from hfuzzy_nav.reports.result_files import write_json, write_text
    check_draw_count(n, seed)
    result = monte_carlo(n, seed, controllers, spec)
    md = monte_carlo_markdown(result)
    out = Path(out_dir)
    paths = [out / 'monte_carlo.md', out / 'monte_carlo.json']
    write_text(paths[0], '# hfuzzy-nav bench control --monte-carlo\n\n' + md)
    write_json(paths[1], result, compact=True)   # 5,000 rows: 5 MB indented
    paths.append(monte_carlo_plot(result, out / 'monte_carlo.png'))
    print(md)
    print(f"wall time: {result['wall_time_s']:.1f} s (simulate_batch "
          f"{result['batch_wall_time_s']:.1f} s)")
    for p in paths:
        print(f'written: {p}')
    return result
