"""Controller presets: a YAML file (optionally extending another), checked
against PRESET_SCHEMA, turned into the hierarchy's parts: the odometry, the
steering law (the FS or a baseline) and the velocity loops (PFLC/PFAC or
PI). A retune (`with_updates`) rebuilds only the parts whose keys changed
and never reads a file."""
import copy
from dataclasses import replace
from pathlib import Path

from hfuzzy_nav.core.baselines import KanayamaSteering, PIWheelController, PurePursuitSteering
from hfuzzy_nav.core.config import Section, config_dir, deep_merge, load_yaml
from hfuzzy_nav.core.dead_reckoning import INTEGRATIONS, DeadReckoning
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.fuzzy import INFERENCE_METHODS
from hfuzzy_nav.core.rule_tables import build_system, load_tables
from hfuzzy_nav.core.schema import Param, Schema, unflatten
from hfuzzy_nav.core.steering import FuzzySteering
from hfuzzy_nav.core.velocity_control import VelocityController, VelocityLoop

BUILTIN_PRESETS = ('paper', 'paper_fitted', 'enhanced', 'kanayama', 'pure_pursuit')
STEERING_ALGORITHMS = ('fuzzy', 'kanayama', 'pure_pursuit')
VELOCITY_LOOP_TYPES = ('fuzzy', 'pi')
PRESET_SECTIONS = ('odometry', 'steering', 'velocity_loops')


def _gain(name, unit, description, **kw):
    return Param(name, 'double', unit, description, low=kw.pop('low', 0.0), high=kw.pop('high', 1e4),
                 **kw)


def _loop(loop, unit, speed_unit, e, what, per, tune):
    """The gains of one velocity loop: the PFLC (e_v) or the PFAC (e_w), eq 27.
    `tune`: the search ranges of K, C, E, D and the integral gain, in that order."""
    k = f'velocity_loops.{loop}.'
    (tk, lk), (tc, lc), (te, le), (td, ld), (ti, li) = tune
    return [
        _gain(f'{k}feedforward_gain_V_per_{unit}', f'V/({speed_unit})', f'K_{e} of the {what}',
              tune=tk, tune_log=lk),
        _gain(f'{k}output_scale_V', 'V', f'C_{e}: scale of the fuzzy correction',
              tune=tc, tune_log=lc),
        _gain(f'{k}error_scale_{unit}', speed_unit, f'E_{e}: e_{e} / E_{e} = 1 is "big"',
              low_open=True, tune=te, tune_log=le),
        _gain(f'{k}error_change_scale_{unit}', speed_unit,
              f'D_{e}: change of e_{e} per sample that is "big"', low_open=True, tune=td, tune_log=ld),
        _gain(f'{k}integral_gain_V_per_{per}', f'V/{per}',
              f'integral action on e_{e} (0: none, as in the paper)', tune=ti, tune_log=li),
    ]


def _fuzzy_terms(prefix, what, scales=False):
    """The term families of one fuzzy system: inputs' universes and terms, outputs' centres;
    with `scales`, the scalar keys that stretch a whole term set (what `tune` searches,
    since it cannot search the vertex arrays themselves)."""
    params = [
        Param(f'{prefix}.inference', 'string', '', f'AND of the {what} rules: min or product',
              choices=INFERENCE_METHODS),
        Param(f'{prefix}.inputs.{{input}}.universe', 'double_array', "the input's",
              f'[min, max] of a {what} input; inputs are clamped to it', length=2),
        Param(f'{prefix}.inputs.{{input}}.terms.{{term}}', 'double_array', "the input's",
              f'[left_foot, vertex, right_foot] of a term of a {what} input (eq 29)', length=3),
        Param(f'{prefix}.outputs.{{output}}.terms', 'string_array', '',
              f'the term names of a {what} output, in order'),
        Param(f'{prefix}.outputs.{{output}}.range', 'double_array', "the output's",
              "[low, high]: the terms' centres are equally spaced over it", length=2),
        Param(f'{prefix}.outputs.{{output}}.centres.{{term}}', 'double', "the output's",
              f'the centre of one term of a {what} output (instead of terms and range)'),
    ]
    if scales:
        params += [
            Param(f'{prefix}.inputs.{{input}}.scale', 'double', '',
                  f"multiplies a {what} input's universe and every term vertex (absent or 1: as "
                  'written), the same as dividing the input by it before fuzzification',
                  low=0.0, low_open=True, high=100.0, tune=(0.5, 2.0), tune_log=True),
            Param(f'{prefix}.outputs.{{output}}.scale', 'double', '',
                  f"multiplies a {what} output's centres (its range or centres; absent or 1: "
                  'as written)', low=0.0, low_open=True, high=100.0, tune=(0.5, 2.0), tune_log=True),
        ]
    return params


def _noted(params):
    """Each tunable parameter's description ends with its search range (README, ROS)."""
    return [replace(p, description=f'{p.description}; tuned over {p.tune_text()}') if p.tunable
            else p for p in params]


# Every key of a preset file. Values come from the files (config/controllers/).
# `tune` ranges: about x0.5 to x2 around the built-in presets' values for what physics fixes
# (feed-forward gains: the motors' steady state; term-set scales), wider (log) for feedback
# gains that may sensibly span a decade; from 0 (off) for integral gains and the look-ahead.
PRESET_SCHEMA = Schema('Controller presets (`config/controllers/*.yaml`)', _noted([
    Param('description', 'string', '', 'what the preset is', read_only=True),
    Param('sample_time_s', 'double', 's', 'Ts of odometry, steering and the velocity loops',
          low=1e-4, high=1.0, read_only=True),
    Param('rules_file', 'string', '', 'rule tables, relative to config/', read_only=True),
    Param('odometry.integration', 'string', '', 'euler (eq 23 as printed) or exact_arc (an arc '
          'per encoder interval)', choices=INTEGRATIONS, read_only=True),
    Param('steering.algorithm', 'string', '', 'the steering law: the paper\'s FS or a baseline',
          default='fuzzy', choices=STEERING_ALGORITHMS, read_only=True),
    *_fuzzy_terms('steering', 'FS (Table 2)', scales=True),
    Param('steering.lookahead_m', 'double', 'm', 'the FS steers towards a point this far ahead '
          'of the reference point', low=0.0, high=5.0, tune=(0.0, 0.5)),
    Param('steering.feedforward', 'bool', '', "add the reference's (v_r, w_r) and subtract the "
          "FS's output on the reference"),
    _gain('steering.kanayama.k_x_per_s', '1/s', 'Kanayama K_x: along-track gain',
          tune=(0.2, 10.0), tune_log=True),
    _gain('steering.kanayama.k_y_per_m2', '1/m^2', 'Kanayama K_y: lateral gain',
          tune=(0.5, 50.0), tune_log=True),
    _gain('steering.kanayama.k_theta_per_m', '1/m', 'Kanayama K_theta: heading gain',
          tune=(0.5, 20.0), tune_log=True),
    _gain('steering.pure_pursuit.lookahead_time_s', 's', 'lookahead = speed x this', high=100.0,
          tune=(0.2, 3.0), tune_log=True),
    # min and max lookahead are searched over ranges that do not overlap: no trial is lost
    # to min > max, which a preset refuses.
    _gain('steering.pure_pursuit.min_lookahead_m', 'm', 'lower bound of the lookahead (at most '
          'max_lookahead_m)', high=100.0, tune=(0.05, 0.5), tune_log=True),
    _gain('steering.pure_pursuit.max_lookahead_m', 'm', 'upper bound of the lookahead', high=100.0,
          tune=(0.5, 3.0), tune_log=True),
    _gain('steering.pure_pursuit.regulated_min_radius_m', 'm', 'speed is cut in proportion '
          'below this radius of curvature', high=100.0, tune=(0.05, 2.0), tune_log=True),
    _gain('steering.pure_pursuit.along_track_gain_per_s', '1/s', 'speed correction per metre '
          'of along-track error', tune=(0.1, 5.0), tune_log=True),
    # A limit, not a tracking parameter: not tuned (a tuner would only push it to the top).
    _gain('steering.pure_pursuit.max_speed_mps', 'm/s', 'speed limit', high=100.0),
    Param('velocity_loops.type', 'string', '', 'fuzzy: the PFLC and PFAC; pi: PI wheel loops',
          default='fuzzy', choices=VELOCITY_LOOP_TYPES, read_only=True),
    *_fuzzy_terms('velocity_loops', 'PFLC/PFAC (Table 1)'),
    # K, C, E, D, integral gain: around paper.yaml's 9.07, 6.89, 0.1, 0.0566, 0 (enhanced 60) ...
    *_loop('linear', 'mps', 'm/s', 'v', 'PFLC', 'm',
           (((4.5, 18.0), True), ((1.0, 24.0), True), ((0.02, 0.5), True), ((0.01, 0.3), True),
            ((0.0, 200.0), False))),
    # ... and 2.40, 3.44, 0.333, 0.285, 0 (enhanced 20)
    *_loop('angular', 'radps', 'rad/s', 'w', 'PFAC', 'rad',
           (((1.2, 4.8), True), ((0.5, 12.0), True), ((0.07, 1.5), True), ((0.05, 1.5), True),
            ((0.0, 100.0), False))),
    _gain('velocity_loops.pi.proportional_gain_V_per_radps', 'V/(rad/s)', 'P gain per wheel',
          tune=(0.2, 10.0), tune_log=True),
    _gain('velocity_loops.pi.integral_gain_V_per_rad', 'V/rad', 'I gain per wheel',
          tune=(1.0, 100.0), tune_log=True),
    _gain('velocity_loops.pi.feedforward_gain_V_per_radps', 'V/(rad/s)', 'back-EMF feed-forward '
          'per wheel', tune=(0.56, 2.26), tune_log=True),
]))

# The keys each part is built from: a retune rebuilds a part only when one of its keys changed.
_PARTS = {
    'steering_system': ('steering.inference', 'steering.inputs.', 'steering.outputs.'),
    'loop_system': ('velocity_loops.inference', 'velocity_loops.inputs.', 'velocity_loops.outputs.'),
}


def preset_path(name_or_path, source='--controller'):
    """A built-in preset's file, or the path given."""
    if name_or_path in BUILTIN_PRESETS:
        return config_dir() / 'controllers' / f'{name_or_path}.yaml'
    path = Path(name_or_path)
    if path.suffix not in ('.yaml', '.yml'):
        raise ConfigError(source, name_or_path,
                          f'unknown controller; use one of {", ".join(BUILTIN_PRESETS)} '
                          'or a path to a preset .yaml')
    return path


def load_preset_dict(path, _seen=()):
    """The preset's mapping with its `extends` chain merged in."""
    path = Path(path).resolve()
    if path in _seen:
        raise ConfigError(path, 'extends', 'circular extends chain')
    data = load_yaml(path)
    parent = data.pop('extends', None)
    if parent is not None:
        if not isinstance(parent, str):
            raise ConfigError(path, 'extends', 'must be a file name')
        base = load_preset_dict(path.parent / parent, _seen + (path,))
        data = deep_merge(base, data)
    return data


def rules_path(rules_file):
    path = Path(rules_file)
    return path if path.is_absolute() else config_dir() / path


class ControllerPreset:
    """A validated preset. Build the parts with the make_* methods.

    `tables` (the rule tables, keyed by table name) and `previous` (a preset
    whose unchanged parts are reused) let a retune skip the file and the
    fuzzy systems it does not touch.
    """

    def __init__(self, data, source, tables=None, previous=None):
        self.data, self.source = data, str(source)
        self.values = PRESET_SCHEMA.check_tree(data, self.source)
        for key, default in PRESET_SCHEMA.defaults().items():
            self.values.setdefault(key, default)
        self.name = Path(self.source).stem
        self.description = self.values.get('description', '')
        self.sample_time_s = self._need('sample_time_s')
        self.rules_source = str(rules_path(self._need('rules_file')))
        if tables is None:
            tables = load_tables(load_yaml(self.rules_source), self.rules_source)
        self.tables = tables
        for needed in ('fuzzy_steering', 'velocity_loop'):
            if needed not in self.tables:
                raise ConfigError(self.rules_source, needed, 'missing rule table')
        self.odometry_integration = self._need('odometry.integration')
        self.steering_algorithm = self.values['steering.algorithm']
        self.velocity_loop_type = self.values['velocity_loops.type']
        self.lookahead_m = self._need('steering.lookahead_m')
        self.steering_feedforward = self._need('steering.feedforward')
        self.baselines = {}
        if self.steering_algorithm != 'fuzzy':
            self.baselines[self.steering_algorithm] = self._group(f'steering.{self.steering_algorithm}')
        if self.velocity_loop_type == 'pi':
            self.baselines['pi'] = self._group('velocity_loops.pi')
        pp = self.baselines.get('pure_pursuit')
        if pp and pp['min_lookahead_m'] > pp['max_lookahead_m']:
            raise ConfigError(self.source, 'steering.pure_pursuit.min_lookahead_m',
                              f"{pp['min_lookahead_m']} must not exceed max_lookahead_m "
                              f"{pp['max_lookahead_m']}")
        self.steering_system = self._system(previous, 'steering_system', 'fuzzy_steering', 'steering')
        self.loop_system = self._system(previous, 'loop_system', 'velocity_loop', 'velocity_loops')
        self.loops = {}
        for loop, unit in (('linear', 'mps'), ('angular', 'radps')):
            k = f'velocity_loops.{loop}.'
            per = 'V_per_m' if loop == 'linear' else 'V_per_rad'
            self.loops[loop] = dict(
                feedforward_gain=self._need(f'{k}feedforward_gain_V_per_{unit}'),
                output_scale_V=self._need(f'{k}output_scale_V'),
                error_scale=self._need(f'{k}error_scale_{unit}'),
                error_change_scale=self._need(f'{k}error_change_scale_{unit}'),
                integral_gain=self._need(f'{k}integral_gain_{per}'))

    def _need(self, key):
        if key not in self.values:
            raise ConfigError(self.source, key, 'missing')
        return self.values[key]

    def _group(self, prefix):
        """{leaf: value} of every schema key under `prefix`, all required."""
        keys = [p.name for p in PRESET_SCHEMA if p.name.startswith(prefix + '.')]
        return {k[len(prefix) + 1:]: self._need(k) for k in keys}

    def _part_values(self, part):
        prefixes = _PARTS[part]
        return {k: v for k, v in self.values.items() if k.startswith(prefixes)}

    def _system(self, previous, part, table, prefix):
        if previous is not None and previous.tables is self.tables \
                and previous._part_values(part) == self._part_values(part):
            return getattr(previous, part)
        if f'{prefix}.inference' not in self.values:
            raise ConfigError(self.source, f'{prefix}.inference', 'missing')
        sec = Section(unflatten(self._part_values(part))[prefix], self.source, f'{prefix}.')
        return build_system(self.tables[table], sec.section('inputs'), sec.section('outputs'),
                            self.values[f'{prefix}.inference'])

    def with_updates(self, updates, source='parameter'):
        """A new preset with {dotted key: value} applied; unchanged parts are reused."""
        data = copy.deepcopy(self.data)
        for key, value in updates.items():
            _set(data, key, value, source)
        return ControllerPreset(data, self.source, tables=self.tables, previous=self)

    def make_steering(self):
        """The steering law (core.contracts.SteeringLaw)."""
        if self.steering_algorithm == 'kanayama':
            return KanayamaSteering(**self.baselines['kanayama'])
        if self.steering_algorithm == 'pure_pursuit':
            return PurePursuitSteering(**self.baselines['pure_pursuit'])
        return FuzzySteering(self.steering_system, self.lookahead_m, self.steering_feedforward)

    def make_velocity_controller(self, supply_V, wheel_radius_m=None, half_track_m=None):
        """The wheel-voltage controller (core.contracts.WheelVoltageController);
        the PI loops need the geometry."""
        if self.velocity_loop_type == 'pi':
            if wheel_radius_m is None or half_track_m is None:
                raise ValueError('PI wheel loops need wheel_radius_m and half_track_m')
            return PIWheelController(wheel_radius_m=wheel_radius_m, half_track_m=half_track_m,
                                     supply_V=supply_V, sample_time_s=self.sample_time_s,
                                     **self.baselines['pi'])
        loops = {name: VelocityLoop(self.loop_system, sample_time_s=self.sample_time_s, **kw)
                 for name, kw in self.loops.items()}
        return VelocityController(loops['linear'], loops['angular'], supply_V)

    def make_odometry(self, wheel_radius_m, half_track_m, **pose):
        return DeadReckoning(wheel_radius_m, half_track_m, self.odometry_integration, **pose)


# What a preset's structure tunes: the keys (or key prefixes) of its steering law and of
# its velocity loops. Every tunable key of the schema belongs to exactly one of these.
TUNED_BY_STEERING = {
    'fuzzy': ('steering.lookahead_m', 'steering.inputs.', 'steering.outputs.'),
    'kanayama': ('steering.kanayama.',),
    'pure_pursuit': ('steering.pure_pursuit.',),
}
TUNED_BY_LOOPS = {
    'fuzzy': ('velocity_loops.linear.', 'velocity_loops.angular.'),
    'pi': ('velocity_loops.pi.',),
}


def tunable_keys(preset):
    """[(key, Param)] that `hfuzzy-nav tune` searches for `preset` (a ControllerPreset), in
    schema order: those of its steering law (steering.algorithm) and of its velocity loops
    (velocity_loops.type). Families are expanded to the fuzzy system's own inputs and outputs
    (the FS's d_e, phi, v_d, w_d: one scale each)."""
    wanted = TUNED_BY_STEERING[preset.steering_algorithm] + TUNED_BY_LOOPS[preset.velocity_loop_type]
    systems = {'steering': preset.steering_system, 'velocity_loops': preset.loop_system}
    out = []
    for param in PRESET_SCHEMA:
        if not param.tunable or not any(param.name == w or (w.endswith('.') and
                                                            param.name.startswith(w))
                                        for w in wanted):
            continue
        if not param.is_family:
            out.append((param.name, param))
            continue
        system = systems[param.name.split('.')[0]]
        if '{input}' in param.name:
            names = [system.rows.name, system.columns.name]
            out += [(param.name.replace('{input}', n), param) for n in names]
        elif '{output}' in param.name:
            out += [(param.name.replace('{output}', n), param) for n in system.outputs]
        else:
            raise ValueError(f'{param.name}: a tunable family must range over inputs or outputs')
    return out


def _set(data, key, value, source):
    """data[a][b]... = value for a dotted key the schema declares (new leaves allowed)."""
    if PRESET_SCHEMA.find(key) is None:
        raise PRESET_SCHEMA.unknown(source, key)
    parts = key.split('.')
    node = data
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(source, key, f'{part} is not a section')
    node[parts[-1]] = value


def load_preset(name_or_path='paper', overrides=()):
    """A ControllerPreset; overrides are (dotted key parts, value) pairs of keys
    the schema declares (`--set`), applied as a retune is."""
    path = preset_path(name_or_path)
    data = load_preset_dict(path)
    for parts, value in overrides:
        _set(data, '.'.join(parts), value, '--set')
    return ControllerPreset(data, path)
