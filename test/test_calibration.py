"""paper_fitted.yaml holds what the declared calibration finds: the fit is
repeatable, sees the S-curve only, and starts from the principled preset."""
from hfuzzy_nav.core.config import config_dir
from hfuzzy_nav.core.presets import load_preset_dict, preset_path
from hfuzzy_nav.studies import calibration


def test_the_fitted_preset_is_what_the_calibration_finds():
    result = calibration.calibrate()
    text = (config_dir() / 'controllers' / 'paper_fitted.yaml').read_text()
    assert text == calibration.preset_text(result)
    fitted = load_preset_dict(preset_path('paper_fitted'))
    assert fitted['steering']['outputs']['v_d']['range'] == [0.0, result['best']['v_d_max_mps']]
    # everything the fit did not choose is the principled preset's
    paper = load_preset_dict(preset_path('paper'))
    assert fitted['velocity_loops'] == paper['velocity_loops']
    assert fitted['steering']['inputs']['d_e'] == paper['steering']['inputs']['d_e']
    assert len(result['grid']) == 7 * 4 * 5


def test_the_objective_rewards_the_paper_figures():
    exact = {'max_position_error_m': 0.28, 'max_orientation_error_rad': 0.05}
    assert calibration.objective(exact) == 0.0
    worse = dict(exact, max_orientation_error_rad=0.14)
    assert calibration.objective(worse) == 1.0       # twice the bound: a relative excess of 1


def test_scaling_keeps_the_universe_ends():
    terms = {'NB': [-3.1416, -1.5708, -1.0472], 'PB': [1.0472, 1.5708, 3.1416]}
    assert calibration.scaled_terms(terms, 0.5) == {'NB': [-3.1416, -0.7854, -0.5236],
                                                    'PB': [0.5236, 0.7854, 3.1416]}
