"""Scenario files: a reference (segments and a speed, or velocity
profiles), an initial pose offset, a duration and plant overrides."""
from dataclasses import dataclass, field
from pathlib import Path

from hfuzzy_nav.core.config import Section, config_dir, load_yaml, set_dotted
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.schema import Param, Schema
from hfuzzy_nav.core.reference import (PathReference, SegmentPath, TrapezoidSpeed, VelocityProfileReference,
                        arc, line)

# Physical bounds of what a scenario may ask for: checked before anything is
# sampled, so no file can ask for gigabytes.
MAX_DURATION_S = 3600.0
MAX_SPEED_MPS = 5.0
MAX_RATE_RADPS = 10.0
MAX_LENGTH_M = 10_000.0
MAX_SEGMENTS = 10_000
MAX_PROFILE_POINTS = 100_000

# Every key of a scenario file; `[k]` is the k-th item of a list.
SCENARIO_SCHEMA = Schema('Scenarios (`config/scenarios/*.yaml`)', [
    Param('name', 'string', '', 'the name results carry (default: the file name)', read_only=True),
    Param('description', 'string', '', 'what the scenario is', default='', read_only=True),
    Param('mode', 'string', '', 'position: follow a path; velocity: v and w profiles (Fig. 6)',
          default='position', choices=('position', 'velocity'), read_only=True),
    Param('path[k].line.length_m', 'double', 'm', 'a straight segment (position mode)',
          low=0.0, low_open=True, high=MAX_LENGTH_M, read_only=True),
    Param('path[k].arc.radius_m', 'double', 'm', 'an arc segment: its radius', low=0.0,
          low_open=True, high=MAX_LENGTH_M, read_only=True),
    Param('path[k].arc.angle_rad', 'double', 'rad', 'an arc segment: its sweep, positive turns '
          'left, not 0', low=-100.0, high=100.0, read_only=True),
    Param('speed_mps', 'double', 'm/s', 'cruise speed along the path', low=0.0, low_open=True,
          high=MAX_SPEED_MPS, read_only=True),
    Param('accel_mps2', 'double', 'm/s^2', 'the speed ramps at this rate', default=0.5, low=0.0,
          low_open=True, high=10.0, read_only=True),
    Param('v_mps[k][0]', 'double', 's', 'a time of the v profile (from 0, increasing)', low=0.0,
          high=MAX_DURATION_S, read_only=True),
    Param('v_mps[k][1]', 'double', 'm/s', 'v at that time (piecewise linear)',
          low=-MAX_SPEED_MPS, high=MAX_SPEED_MPS, read_only=True),
    Param('w_radps[k][0]', 'double', 's', 'a time of the w profile (from 0, increasing)', low=0.0,
          high=MAX_DURATION_S, read_only=True),
    Param('w_radps[k][1]', 'double', 'rad/s', 'w at that time (piecewise linear)',
          low=-MAX_RATE_RADPS, high=MAX_RATE_RADPS, read_only=True),
    Param('initial_pose.x_m', 'double', 'm', 'start pose in the odom frame', default=0.0,
          low=-1e6, high=1e6, read_only=True),
    Param('initial_pose.y_m', 'double', 'm', 'start pose in the odom frame', default=0.0,
          low=-1e6, high=1e6, read_only=True),
    Param('initial_pose.theta_rad', 'double', 'rad', 'start heading', default=0.0, low=-10.0,
          high=10.0, read_only=True),
    Param('duration_s', 'double', 's', "how long to run (default: the reference's end + 3 s)",
          low=0.0, low_open=True, high=MAX_DURATION_S, read_only=True),
    Param('plant.{key}', 'string', '', 'a robot.yaml key for the plant alone (its range is the '
          "robot table's): a model mismatch on purpose", read_only=True),
])
SCENARIO_KEYS = {p.name.split('.')[0].split('[')[0] for p in SCENARIO_SCHEMA}


def _check(name, value, source, key=None):
    return SCENARIO_SCHEMA.by_name[name].check(value, source, key or name)


@dataclass
class Scenario:
    name: str
    description: str
    reference: object            # PathReference or VelocityProfileReference
    duration_s: float
    initial_pose: tuple = (0.0, 0.0, 0.0)   # x_m, y_m, theta_rad in the world (odom) frame
    plant_overrides: dict = field(default_factory=dict)
    source: str = ''

    @property
    def mode(self):
        return self.reference.mode


def builtin_scenarios():
    return sorted(p.stem for p in (config_dir() / 'scenarios').glob('*.yaml'))


def scenario_path(name_or_path):
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        return path
    if name_or_path in builtin_scenarios():
        return config_dir() / 'scenarios' / f'{name_or_path}.yaml'
    raise ConfigError('scenario', name_or_path,
                      f'no such built-in scenario or file; built-in: {", ".join(builtin_scenarios())}')


def load_scenario(name_or_path, overrides=()):
    path = scenario_path(name_or_path)
    data = load_yaml(path)
    for parts, value in overrides:
        set_dotted(data, parts, value, source='--set scenario')
    return scenario_from_dict(data, str(path))


def _profile(sec, key):
    raw = sec.raw(key)
    if not isinstance(raw, list) or not 2 <= len(raw) <= MAX_PROFILE_POINTS:
        raise ConfigError(sec.source, sec.key(key), 'must be a list of 2 to '
                          f'{MAX_PROFILE_POINTS} [t_s, value] points')
    points = []
    for k, item in enumerate(raw):
        ikey = f'{sec.key(key)}[{k}]'
        if not isinstance(item, list) or len(item) != 2:
            raise ConfigError(sec.source, ikey, f'must be [t_s, value], got {item!r}')
        t = _check(f'{key}[k][0]', item[0], sec.source, ikey)
        value = _check(f'{key}[k][1]', item[1], sec.source, ikey)
        if points and t <= points[-1][0]:
            raise ConfigError(sec.source, ikey, f'times must increase strictly ({t} after {points[-1][0]})')
        points.append((t, value))
    if points[0][0] != 0.0:
        raise ConfigError(sec.source, f'{sec.key(key)}[0]', 'the profile must start at t_s = 0')
    return points


def _segments(sec):
    raw = sec.raw('path')
    if not isinstance(raw, list) or not 1 <= len(raw) <= MAX_SEGMENTS:
        raise ConfigError(sec.source, 'path', f'must be a list of 1 to {MAX_SEGMENTS} segments')
    segments = []
    for k, item in enumerate(raw):
        key = f'path[{k}]'
        if not isinstance(item, dict) or len(item) != 1:
            raise ConfigError(sec.source, key, 'must be one of {line: {...}} or {arc: {...}}')
        (kind, body), = item.items()
        body_sec = Section(body or {}, sec.source, f'{key}.{kind}.')
        if kind == 'line':
            body_sec.check_known({'length_m'})
            segments.append(line(_check('path[k].line.length_m', body_sec.raw('length_m'),
                                        sec.source, f'{key}.line.length_m')))
        elif kind == 'arc':
            body_sec.check_known({'radius_m', 'angle_rad'})
            radius = _check('path[k].arc.radius_m', body_sec.raw('radius_m'), sec.source,
                            f'{key}.arc.radius_m')
            angle = _check('path[k].arc.angle_rad', body_sec.raw('angle_rad'), sec.source,
                           f'{key}.arc.angle_rad')
            if angle == 0.0:
                raise ConfigError(sec.source, f'{key}.arc.angle_rad', 'must not be 0')
            segments.append(arc(radius, angle))
        else:
            raise ConfigError(sec.source, key, f'unknown segment {kind!r}; use line or arc')
    return segments


def scenario_from_dict(data, source):
    sec = Section(data, source)
    sec.check_known(SCENARIO_KEYS)
    name = _check('name', sec.raw('name', Path(source).stem), source)
    mode = _check('mode', sec.raw('mode', 'position'), source)
    if mode == 'position':
        for bad in ('v_mps', 'w_radps'):
            if bad in data:
                raise ConfigError(source, bad, 'belongs to velocity mode (mode: velocity)')
        path = SegmentPath(_segments(sec))
        if path.length_m > MAX_LENGTH_M:
            raise ConfigError(source, 'path', f'{path.length_m:.0f} m long: at most {MAX_LENGTH_M:g} m')
        speed = TrapezoidSpeed(path.length_m, _check('speed_mps', sec.raw('speed_mps'), source),
                               _check('accel_mps2', sec.raw('accel_mps2', 0.5), source))
        reference = PathReference(path, speed)
    else:
        for bad in ('path', 'speed_mps'):
            if bad in data:
                raise ConfigError(source, bad, 'belongs to position mode (mode: position)')
        reference = VelocityProfileReference(_profile(sec, 'v_mps'), _profile(sec, 'w_radps'))
    pose = sec.optional_section('initial_pose')
    pose.check_known({'x_m', 'y_m', 'theta_rad'})
    initial = tuple(_check(f'initial_pose.{k}', pose.raw(k, 0.0), source, f'initial_pose.{k}')
                    for k in ('x_m', 'y_m', 'theta_rad'))
    if reference.end_time_s > MAX_DURATION_S:
        raise ConfigError(source, 'path' if mode == 'position' else 'v_mps',
                          f'the reference lasts {reference.end_time_s:.0f} s: at most {MAX_DURATION_S:g} s')
    duration = _check('duration_s', sec.raw('duration_s', min(reference.end_time_s + 3.0,
                                                              MAX_DURATION_S)), source)
    plant = sec.raw('plant', {}) or {}
    if not isinstance(plant, dict):
        raise ConfigError(source, 'plant', 'must be a mapping of robot.yaml keys')
    return Scenario(name, _check('description', sec.raw('description', ''), source), reference,
                    duration, initial, plant, source)


