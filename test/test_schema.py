"""The one parameter schema: every key of the robot and preset files is
declared, bad values and unknown keys get one-line errors naming the key
(and the nearest valid name), families match the keys a file defines, and
a preset retune rebuilds only what changed without reading a file."""
import pytest

from hfuzzy_nav.core import config, presets
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.presets import BUILTIN_PRESETS, PRESET_SCHEMA, load_preset, load_preset_dict, preset_path
from hfuzzy_nav.core.schema import Param, Schema, flatten
from hfuzzy_nav.core.robot import ROBOT_SCHEMA, load_robot_dict, robot_from_dict


def test_the_robot_schema_declares_exactly_the_keys_of_robot_yaml():
    data, _ = load_robot_dict()
    assert set(flatten(data)) == set(ROBOT_SCHEMA.names())


@pytest.mark.parametrize('preset', BUILTIN_PRESETS)
def test_every_key_of_every_builtin_preset_is_declared(preset):
    data = load_preset_dict(preset_path(preset))
    for key in flatten(data):
        assert PRESET_SCHEMA.find(key) is not None, key


def test_an_unknown_key_names_the_nearest_valid_one():
    data, _ = load_robot_dict()
    data['wheel_radus_m'] = 0.1
    with pytest.raises(ConfigError, match=r'robot.yaml: wheel_radus_m: unknown key; did you mean '
                                          r'wheel_radius_m\?'):
        robot_from_dict(data, 'robot.yaml')


@pytest.mark.parametrize('key, value, match', [
    ('wheel_radius_m', 0.0, r'wheel_radius_m: must be > 0, got 0.0'),
    ('slope_rad', 0.7, r'slope_rad: must be <= 0.5, got 0.7'),
    ('encoder_ticks_per_rev', 2.5, r'encoder_ticks_per_rev: expected an integer'),
    ('bbar_convention', 'twice', r'bbar_convention: must be one of physical, paper_printed'),
    ('payload_kg', float('nan'), r'payload_kg: expected a finite number'),
])
def test_bad_robot_values_are_refused_naming_the_key(key, value, match):
    data, _ = load_robot_dict()
    data[key] = value
    with pytest.raises(ConfigError, match=match):
        robot_from_dict(data, 'robot.yaml')


def test_families_match_only_their_own_shape():
    terms = PRESET_SCHEMA.find('steering.inputs.d_e.terms.PS')
    assert terms is not None and terms.length == 3
    assert PRESET_SCHEMA.find('steering.inputs.d_e.terms') is None
    assert PRESET_SCHEMA.find('steering.inputs.d_e.terms.PS.x') is None
    with pytest.raises(ConfigError, match=r'expected 3 values, got 2'):
        terms.check([0.0, 0.2], 'f', 'steering.inputs.d_e.terms.PS')


def test_a_schema_refuses_to_declare_a_parameter_twice():
    with pytest.raises(ValueError, match='twice'):
        Schema('x', [Param('a', 'double', 'm', ''), Param('a', 'double', 'm', '')])


def test_a_default_outside_its_own_range_is_a_schema_bug():
    with pytest.raises(ConfigError):
        Param('a', 'double', 'm', '', default=-1.0, low=0.0)


def test_a_retune_reuses_the_untouched_fuzzy_systems_and_reads_no_file(monkeypatch):
    p = load_preset('enhanced')

    def no_files(*_a, **_k):
        raise AssertionError('a retune read a file')
    monkeypatch.setattr(presets, 'load_yaml', no_files)
    monkeypatch.setattr(config, 'load_yaml', no_files)
    gains = p.with_updates({'steering.lookahead_m': 0.3,
                            'velocity_loops.linear.output_scale_V': 5.0})
    assert gains.lookahead_m == 0.3 and gains.loops['linear']['output_scale_V'] == 5.0
    assert gains.steering_system is p.steering_system and gains.loop_system is p.loop_system
    terms = p.with_updates({'steering.inputs.d_e.terms.PS': [0.0, 0.25, 0.4]})
    assert terms.steering_system is not p.steering_system
    assert terms.loop_system is p.loop_system
    with pytest.raises(ConfigError, match='vertices out of order'):
        p.with_updates({'steering.inputs.d_e.terms.PS': [0.3, 0.2, 0.4]})
    with pytest.raises(ConfigError, match='did you mean steering.lookahead_m'):
        p.with_updates({'steering.lookahed_m': 0.3})
