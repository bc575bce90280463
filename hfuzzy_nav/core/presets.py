"""Controller presets: a YAML file (optionally extending another), checked
against PRESET_SCHEMA, turned into the hierarchy's parts: the odometry, the
steering law (the FS or a baseline) and the velocity loops (PFLC/PFAC or
PI). A retune (`with_updates`) rebuilds only the parts whose keys changed
and never reads a file."""
import copy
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


def _loop(loop, unit, speed_unit, e, what, per):
    """The gains of one velocity loop: the PFLC (e_v) or the PFAC (e_w), eq 27."""
    k = f'velocity_loops.{loop}.'
    return [
        _gain(f'{k}feedforward_gain_V_per_{unit}', f'V/({speed_unit})', f'K_{e} of the {what}'),
        _gain(f'{k}output_scale_V', 'V', f'C_{e}: scale of the fuzzy correction'),
        _gain(f'{k}error_scale_{unit}', speed_unit, f'E_{e}: e_{e} / E_{e} = 1 is "big"',
              low_open=True),
        _gain(f'{k}error_change_scale_{unit}', speed_unit,
              f'D_{e}: change of e_{e} per sample that is "big"', low_open=True),
        _gain(f'{k}integral_gain_V_per_{per}', f'V/{per}',
              f'integral action on e_{e} (0: none, as in the paper)'),
    ]


def _fuzzy_terms(prefix, what):
    """The term families of one fuzzy system: inputs' universes and terms, outputs' centres."""
    return [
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


# Every key of a preset file. Values come from the files (config/controllers/).
PRESET_SCHEMA = Schema('Controller presets (`config/controllers/*.yaml`)', [
    Param('description', 'string', '', 'what the preset is', read_only=True),
    Param('sample_time_s', 'double', 's', 'Ts of odometry, steering and the velocity loops',
          low=1e-4, high=1.0, read_only=True),
    Param('rules_file', 'string', '', 'rule tables, relative to config/', read_only=True),
    Param('odometry.integration', 'string', '', 'euler (eq 23 as printed) or exact_arc (an arc '
          'per encoder interval)', choices=INTEGRATIONS, read_only=True),
    Param('steering.algorithm', 'string', '', 'the steering law: the paper\'s FS or a baseline',
          default='fuzzy', choices=STEERING_ALGORITHMS, read_only=True),
    *_fuzzy_terms('steering', 'FS (Table 2)'),
    Param('steering.lookahead_m', 'double', 'm', 'the FS steers towards a point this far ahead '
          'of the reference point', low=0.0, high=5.0),
    Param('steering.feedforward', 'bool', '', "add the reference's (v_r, w_r) and subtract the "
          "FS's output on the reference"),
    _gain('steering.kanayama.k_x_per_s', '1/s', 'Kanayama K_x: along-track gain'),
    _gain('steering.kanayama.k_y_per_m2', '1/m^2', 'Kanayama K_y: lateral gain'),
    _gain('steering.kanayama.k_theta_per_m', '1/m', 'Kanayama K_theta: heading gain'),
    _gain('steering.pure_pursuit.lookahead_time_s', 's', 'lookahead = speed x this', high=100.0),
    _gain('steering.pure_pursuit.min_lookahead_m', 'm', 'lower bound of the lookahead', high=100.0),
    _gain('steering.pure_pursuit.max_lookahead_m', 'm', 'upper bound of the lookahead', high=100.0),
    _gain('steering.pure_pursuit.regulated_min_radius_m', 'm', 'speed is cut in proportion '
          'below this radius of curvature', high=100.0),
    _gain('steering.pure_pursuit.along_track_gain_per_s', '1/s', 'speed correction per metre '
          'of along-track error'),
    _gain('steering.pure_pursuit.max_speed_mps', 'm/s', 'speed limit', high=100.0),
    Param('velocity_loops.type', 'string', '', 'fuzzy: the PFLC and PFAC; pi: PI wheel loops',
          default='fuzzy', choices=VELOCITY_LOOP_TYPES, read_only=True),
    *_fuzzy_terms('velocity_loops', 'PFLC/PFAC (Table 1)'),
    *_loop('linear', 'mps', 'm/s', 'v', 'PFLC', 'm'),
    *_loop('angular', 'radps', 'rad/s', 'w', 'PFAC', 'rad'),
    _gain('velocity_loops.pi.proportional_gain_V_per_radps', 'V/(rad/s)', 'P gain per wheel'),
    _gain('velocity_loops.pi.integral_gain_V_per_rad', 'V/rad', 'I gain per wheel'),
    _gain('velocity_loops.pi.feedforward_gain_V_per_radps', 'V/(rad/s)', 'back-EMF feed-forward '
          'per wheel'),
])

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
