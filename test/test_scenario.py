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


def test_files_that_would_exhaust_the_machine_are_refused_at_once(tmp_path):
    import time
    from hfuzzy_nav.core.config import load_yaml
    bomb = tmp_path / 'bomb.yaml'
    bomb.write_text('a: &a ["x","x","x","x","x","x","x","x","x"]\n'
                    + ''.join(f'{c}: &{c} [*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p}]\n'
                              for p, c in zip('abcdefgh', 'bcdefghi')))
    big = tmp_path / 'big.yaml'
    big.write_text('a: "' + 'x' * (2 * 1024 * 1024) + '"\n')
    for path, match in ((bomb, 'aliases are not allowed'), (big, 'larger than')):
        t0 = time.monotonic()
        with pytest.raises(ConfigError, match=match):
            load_yaml(path)
        assert time.monotonic() - t0 < 5.0
    with pytest.raises(ConfigError, match=r'duration_s: must be <= 3600'):
        scenario_from_dict({'speed_mps': 0.5, 'path': [{'line': {'length_m': 1}}],
                            'duration_s': 1e9}, 's.yaml')


def test_1e9_is_read_as_the_number_it_looks_like():
    from hfuzzy_nav.core.config import parse_yaml
    assert parse_yaml('a: 1e9\nb: 2.5E-3\n') == {'a': 1e9, 'b': 0.0025}
