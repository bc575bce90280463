"""The paper's simulation column reproduced by the `paper` preset, and beaten
by `enhanced`, on the same plant (issue targets)."""
import pytest

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.tools.simulate import run_closed_loop
from sim_plant.robot import load_robot

_cache = {}


def run(scenario, controller):
    key = (scenario, controller)
    if key not in _cache:
        sc = load_scenario(scenario)
        _cache[key] = run_closed_loop(sc, load_preset(controller),
                                      load_robot(overrides=sc.plant_overrides)).metrics
    return _cache[key]


def test_paper_s_curve_matches_fig_8():
    m = run('s_curve', 'paper')
    assert 0.20 <= m['max_position_error_m'] <= 0.36   # paper: 0.28 m
    assert m['max_orientation_error_rad'] <= 0.10        # paper: <= 0.07 rad


def test_paper_left_turn_matches_fig_7():
    m = run('left_turn', 'paper')
    assert 0.35 <= m['overshoot_m'] <= 0.65              # paper: about 0.5 m
    assert 3.2 <= m['settling_time_s'] <= 5.9            # paper: about 4.5 s


def test_paper_velocity_profile_tracks_both_trapezoids_fig_6():
    m = run('velocity_profile', 'paper')
    assert m['v_rms_error_mps'] <= 0.05
    assert m['w_rms_error_radps'] <= 0.15


def test_enhanced_beats_paper_on_the_s_curve():
    assert run('s_curve', 'enhanced')['max_position_error_m'] <= 0.05


def test_enhanced_halves_left_turn_overshoot_and_settling():
    paper, enhanced = run('left_turn', 'paper'), run('left_turn', 'enhanced')
    assert enhanced['overshoot_m'] <= 0.5 * paper['overshoot_m']
    assert enhanced['settling_time_s'] <= 0.5 * paper['settling_time_s']


def test_in_process_s_curve_runs_over_100_times_real_time():
    assert run('s_curve', 'paper')['real_time_factor'] >= 100.0


@pytest.mark.parametrize('scenario', ['circle', 'figure_eight', 'square'])
def test_both_presets_track_the_other_builtin_scenarios(scenario):
    for controller in ('paper', 'enhanced'):
        m = run(scenario, controller)
        assert m['max_cross_track_error_m'] < 0.5, (scenario, controller)
    assert run(scenario, 'enhanced')['max_position_error_m'] < run(scenario, 'paper')['max_position_error_m']
