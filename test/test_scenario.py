"""Scenario files: built-ins load, bad ones are refused naming the key."""
import pytest

from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.scenarios import builtin_scenarios, load_scenario, scenario_from_dict

BUILTINS = {'velocity_profile', 'left_turn', 's_curve', 'circle', 'figure_eight', 'square'}


def test_every_builtin_scenario_loads():
    assert BUILTINS <= set(builtin_scenarios())
    for name in BUILTINS:
        sc = load_scenario(name)
        assert sc.duration_s > 0 and sc.reference.end_time_s > 0


def test_s_curve_is_straight_arc_opposite_arc_straight():
    segs = load_scenario('s_curve').reference.path.segments
    assert [round(s.curvature_1pm, 6) for s in segs] == [0.0, 1.0, -1.0, 0.0]


def test_reference_starts_without_a_speed_jump():
    ref = load_scenario('left_turn').reference
    assert ref.at(0.0)[3] == 0.0 and ref.at(0.1)[3] == pytest.approx(0.05)


@pytest.mark.parametrize('data, match', [
    ({'speed_mps': 0.5, 'path': [{'spiral': {}}]}, r"path\[0\]: unknown segment 'spiral'"),
    ({'speed_mps': 0.5, 'path': [{'arc': {'radius_m': -1, 'angle_rad': 1}}]},
     r'path\[0\].arc.radius_m: must be > 0'),
    ({'path': [{'line': {'length_m': 1}}]}, r'speed_mps: missing'),
    ({'mode': 'velocity', 'v_mps': [[0, 0], [1, float('nan')]], 'w_radps': [[0, 0], [1, 0]]},
     r'v_mps\[1\]: expected a finite number'),
    ({'mode': 'velocity', 'v_mps': [[0, 0], [0, 1]], 'w_radps': [[0, 0], [1, 0]]},
     r'v_mps\[1\]: times must increase'),
    ({'speed_mps': 0.5, 'path': [{'line': {'length_m': 1}}], 'colour': 'red'},
     r'colour: unknown key'),
    ({'mode': 'drive'}, r"mode: must be one of position, velocity"),
])
def test_bad_scenarios_are_refused_naming_the_key(data, match):
    with pytest.raises(ConfigError, match=match):
        scenario_from_dict(data, 'bad.yaml')


def test_missing_scenario_file():
    with pytest.raises(ConfigError, match='not found'):
        load_scenario('/nonexistent/x.yaml')
