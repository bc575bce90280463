"""The paper's simulation column against the principled `paper` preset and
the calibrated `paper_fitted` one, each figure under the name of what it is:
the verdict the README gives (match or miss, at the paper's own precision)
is asserted, so a change that turns one into the other fails here until the
README says so. The figures' own values are pinned, as a regression against
our runs, by test_metrics_regression.py; `enhanced` is compared with `paper`
on the same plant."""
import pytest

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.studies.calibration import TARGET_SCENARIO
from hfuzzy_nav.sim.simulate import run_closed_loop
from hfuzzy_nav.core.robot import load_robot

# (scenario, metric): (kind, value, tolerance, what the paper says). 'about'
# compares within the tolerance, 'at_most' is the paper's own bound.
PAPER = {
    ('s_curve', 'max_position_error_m'): ('about', 0.28, 0.005, 'Fig. 8: 0.28 m, printed to the cm'),
    ('s_curve', 'max_orientation_error_rad'): ('at_most', 0.07, 0.0, 'Fig. 8: <= 0.07 rad'),
    ('left_turn', 'overshoot_m'): ('about', 0.5, 0.05, 'Fig. 7: "about 0.5 m"'),
    ('left_turn', 'settling_time_s'): ('about', 4.5, 0.25, 'Fig. 7: "about 4.5 s"'),
    # "tracks both well": read as RMS errors within 5 % of the profiles' peaks
    ('velocity_profile', 'v_rms_error_mps'): ('at_most', 0.04, 0.0, 'Fig. 6: 5 % of 0.8 m/s'),
    ('velocity_profile', 'w_rms_error_radps'): ('at_most', 0.075, 0.0, 'Fig. 6: 5 % of 1.5 rad/s'),
}
# What the README's reproduction table says of each figure.
VERDICTS = {
    'paper': {('s_curve', 'max_position_error_m'): 'miss',
              ('s_curve', 'max_orientation_error_rad'): 'miss',
              ('left_turn', 'overshoot_m'): 'miss',
              ('left_turn', 'settling_time_s'): 'miss',
              ('velocity_profile', 'v_rms_error_mps'): 'match',
              ('velocity_profile', 'w_rms_error_radps'): 'match'},
    'paper_fitted': {('s_curve', 'max_position_error_m'): 'miss',
                     ('s_curve', 'max_orientation_error_rad'): 'miss',
                     ('left_turn', 'overshoot_m'): 'miss',
                     ('left_turn', 'settling_time_s'): 'miss',
                     ('velocity_profile', 'v_rms_error_mps'): 'match',
                     ('velocity_profile', 'w_rms_error_radps'): 'match'},
}
_cache = {}


def run(scenario, controller):
    key = (scenario, controller)
    if key not in _cache:
        sc = load_scenario(scenario)
        _cache[key] = run_closed_loop(sc, load_preset(controller),
                                      load_robot(overrides=sc.plant_overrides)).metrics
    return _cache[key]


def matches(figure, value):
    kind, target, tolerance, _ = PAPER[figure]
    return abs(value - target) <= tolerance if kind == 'about' else value <= target


@pytest.mark.parametrize('preset', sorted(VERDICTS))
@pytest.mark.parametrize('figure', sorted(PAPER), ids=lambda f: '.'.join(f))
def test_each_figure_matches_or_misses_the_paper_as_the_readme_says(preset, figure):
    value = run(figure[0], preset)[figure[1]]
    said = VERDICTS[preset][figure]
    assert matches(figure, value) == (said == 'match'), \
        f'{preset} {figure}: {value:.4g} against {PAPER[figure][3]}; the README says {said}'


def test_only_fig_8_is_fitted():
    """The calibration sees the S-curve alone; Figs 6 and 7 are predictions."""
    assert TARGET_SCENARIO == 's_curve'


def test_the_fit_moved_the_s_curve_towards_the_paper():
    paper, fitted = run('s_curve', 'paper'), run('s_curve', 'paper_fitted')
    for key, target in (('max_position_error_m', 0.28), ('max_orientation_error_rad', 0.07)):
        assert abs(fitted[key] - target) < abs(paper[key] - target), key


def test_the_velocity_profile_does_not_depend_on_the_steering():
    """Velocity mode bypasses the FS: its figures cannot tell the presets apart."""
    for key in ('v_rms_error_mps', 'w_rms_error_radps', 'max_position_error_m'):
        assert run('velocity_profile', 'paper')[key] == run('velocity_profile', 'paper_fitted')[key]


def test_enhanced_beats_paper_on_the_s_curve():
    assert run('s_curve', 'enhanced')['max_position_error_m'] <= 0.05


def test_enhanced_halves_left_turn_overshoot_and_settling():
    paper, enhanced = run('left_turn', 'paper'), run('left_turn', 'enhanced')
    assert enhanced['overshoot_m'] <= 0.5 * paper['overshoot_m']
    assert enhanced['settling_time_s'] <= 0.5 * paper['settling_time_s']


@pytest.mark.parametrize('scenario', ['circle', 'figure_eight', 'square'])
def test_every_preset_tracks_the_other_builtin_scenarios(scenario):
    for controller in ('paper', 'paper_fitted', 'enhanced'):
        m = run(scenario, controller)
        assert m['max_cross_track_error_m'] < 0.5, (scenario, controller)
    assert run(scenario, 'enhanced')['max_position_error_m'] < run(scenario, 'paper')['max_position_error_m']
