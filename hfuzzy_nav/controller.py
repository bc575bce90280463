"""Controller presets: a YAML file (optionally extending another) turned into
the hierarchy's parts, the odometry, the FS and the PFLC/PFAC."""
from pathlib import Path

from .config import Section, config_dir, deep_merge, load_yaml, set_dotted
from .errors import ConfigError
from .odometry import INTEGRATIONS, DeadReckoning
from .rules import build_system, load_tables
from .baselines import KanayamaSteering, PIWheelController, PurePursuitSteering
from .steering import FuzzySteering
from .velocity_control import VelocityController, VelocityLoop

STEERING_ALGORITHMS = ('fuzzy', 'kanayama', 'pure_pursuit')
VELOCITY_LOOP_TYPES = ('fuzzy', 'pi')
BASELINE_KEYS = {
    'kanayama': ('k_x_per_s', 'k_y_per_m2', 'k_theta_per_m'),
    'pure_pursuit': ('lookahead_time_s', 'min_lookahead_m', 'max_lookahead_m',
                     'regulated_min_radius_m', 'along_track_gain_per_s', 'max_speed_mps'),
    'pi': ('proportional_gain_V_per_radps', 'integral_gain_V_per_rad',
           'feedforward_gain_V_per_radps'),
}

BUILTIN_PRESETS = ('paper', 'enhanced', 'kanayama', 'pure_pursuit')
TOP_KEYS = {'extends', 'description', 'sample_time_s', 'rules_file', 'odometry', 'steering',
            'velocity_loops'}
LOOP_KEYS = {
    'linear': ('feedforward_gain_V_per_mps', 'output_scale_V', 'error_scale_mps',
               'error_change_scale_mps', 'integral_gain_V_per_m'),
    'angular': ('feedforward_gain_V_per_radps', 'output_scale_V', 'error_scale_radps',
                'error_change_scale_radps', 'integral_gain_V_per_rad'),
}


def preset_path(name_or_path):
    """A built-in preset's file, or the path given."""
    if name_or_path in BUILTIN_PRESETS:
        return config_dir() / 'controllers' / f'{name_or_path}.yaml'
    path = Path(name_or_path)
    if path.suffix not in ('.yaml', '.yml'):
        raise ConfigError('--controller', name_or_path,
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


class ControllerPreset:
    """A validated preset. Build the parts with the make_* methods."""

    def __init__(self, data, source):
        self.data, self.source = data, str(source)
        sec = Section(data, self.source)
        sec.check_known(TOP_KEYS)
        self.name = Path(self.source).stem
        self.description = str(data.get('description', ''))
        self.sample_time_s = sec.number('sample_time_s', low=1e-4, high=1.0)
        rules_file = sec.raw('rules_file')
        rules_path = Path(rules_file)
        if not rules_path.is_absolute():
            rules_path = config_dir() / rules_path
        self.rules_source = str(rules_path)
        self.tables = load_tables(load_yaml(rules_path), self.rules_source)
        for needed in ('fuzzy_steering', 'velocity_loop'):
            if needed not in self.tables:
                raise ConfigError(self.rules_source, needed, 'missing rule table')
        odo = sec.section('odometry')
        odo.check_known({'integration'})
        self.odometry_integration = odo.choice('integration', INTEGRATIONS)
        st = sec.section('steering')
        st.check_known({'inference', 'inputs', 'outputs', 'lookahead_m', 'feedforward', 'algorithm',
                        'kanayama', 'pure_pursuit'})
        self.steering_algorithm = st.choice('algorithm', STEERING_ALGORITHMS, 'fuzzy')
        self.baselines = {}
        if self.steering_algorithm != 'fuzzy':
            self.baselines[self.steering_algorithm] = _gains(st, self.steering_algorithm)
        self.lookahead_m = st.number('lookahead_m', low=0.0, high=5.0)
        self.steering_feedforward = st.boolean('feedforward')
        self.steering_system = build_system(self.tables['fuzzy_steering'], st.section('inputs'),
                                            st.section('outputs'), st.raw('inference'))
        vl = sec.section('velocity_loops')
        vl.check_known({'inference', 'inputs', 'outputs', 'linear', 'angular', 'type', 'pi'})
        self.velocity_loop_type = vl.choice('type', VELOCITY_LOOP_TYPES, 'fuzzy')
        if self.velocity_loop_type == 'pi':
            self.baselines['pi'] = _gains(vl, 'pi')
        self.loop_system = build_system(self.tables['velocity_loop'], vl.section('inputs'),
                                        vl.section('outputs'), vl.raw('inference'))
        self.loops = {}
        for loop, keys in LOOP_KEYS.items():
            ls = vl.section(loop)
            ls.check_known(set(keys))
            k, c, e, d, ki = keys
            self.loops[loop] = dict(feedforward_gain=ls.number(k, low=0.0),
                                    output_scale_V=ls.number(c, low=0.0),
                                    error_scale=ls.positive(e),
                                    error_change_scale=ls.positive(d),
                                    integral_gain=ls.number(ki, low=0.0))

    def make_steering(self):
        """The steering law: command(pose, reference pose and velocity) -> (v_d, w_d);
        call set_reference(SampledReference) first when the path is known."""
        if self.steering_algorithm == 'kanayama':
            return KanayamaSteering(**self.baselines['kanayama'])
        if self.steering_algorithm == 'pure_pursuit':
            return PurePursuitSteering(**self.baselines['pure_pursuit'])
        return FuzzySteering(self.steering_system, self.lookahead_m, self.steering_feedforward)

    def make_velocity_controller(self, supply_V, wheel_radius_m=None, half_track_m=None):
        """step(v_d, w_d, v, w) -> (left_V, right_V); the PI loops need the geometry."""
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


def _gains(section, name):
    sec = section.section(name)
    keys = BASELINE_KEYS[name]
    sec.check_known(set(keys))
    return {k: sec.number(k, low=0.0) for k in keys}


def load_preset(name_or_path='paper', overrides=()):
    """A ControllerPreset; overrides are (dotted key parts, value) pairs."""
    path = preset_path(name_or_path)
    data = load_preset_dict(path)
    for parts, value in overrides:
        set_dotted(data, parts, value)
    return ControllerPreset(data, path)
