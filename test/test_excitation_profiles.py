"""The excitation profiles: bounded by their amplitude, both common-mode (v)
and differential (w) content, deterministic, bad parameters refused."""
import statistics

import pytest

from hfuzzy_nav.core.excitation_profiles import PROFILES, Excitation


def parts(samples):
    common = [(l + r) / 2 for _, l, r in samples]
    differential = [(r - l) / 2 for _, l, r in samples]
    return common, differential


@pytest.mark.parametrize('profile', PROFILES)
@pytest.mark.parametrize('amplitude', [0.5, 6.0, 24.0])
def test_excitation_respects_its_amplitude_bound(profile, amplitude):
    samples = Excitation(profile, amplitude, 20.0).sample(0.01)
    peak = max(max(abs(l), abs(r)) for _, l, r in samples)
    assert peak <= amplitude + 1e-12
    assert peak >= 0.5 * amplitude     # it does use the range it is given


@pytest.mark.parametrize('profile', PROFILES)
@pytest.mark.parametrize('duration', [3.0, 20.0])
def test_excitation_excites_both_v_and_w(profile, duration):
    common, differential = parts(Excitation(profile, 6.0, duration).sample(0.01))
    assert statistics.pvariance(common) > 0.1
    assert statistics.pvariance(differential) > 0.1


@pytest.mark.parametrize('profile', PROFILES)
def test_excitation_is_zero_outside_the_profile(profile):
    ex = Excitation(profile, 6.0, 5.0)
    assert ex.at(-0.01) == (0.0, 0.0)
    assert ex.at(5.0) == (0.0, 0.0)
    assert ex.at(100.0) == (0.0, 0.0)
    assert len(ex.sample(0.01)) == 500


def test_steps_hold_their_levels():
    ex = Excitation('steps', 10.0, 4.0, hold_s=1.0)
    assert ex.at(0.0) == ex.at(0.99) == (6.0, 6.0)          # common-mode first
    assert ex.at(1.0) == ex.at(1.5) == (-4.0, 4.0)          # then differential


def test_seeded_prbs_is_reproducible_and_the_seed_matters():
    a = Excitation('prbs', 6.0, 10.0, seed=7).sample(0.01)
    assert a == Excitation('prbs', 6.0, 10.0, seed=7).sample(0.01)
    assert a != Excitation('prbs', 6.0, 10.0, seed=8).sample(0.01)
    levels = {round(abs(v), 9) for _, l, r in a for v in ((l + r) / 2, (r - l) / 2)}
    assert levels == {3.6, 2.4}          # binary: +-(1 - s) A and +-s A


def test_chirp_is_deterministic():
    assert Excitation('chirp', 6.0, 10.0).sample(0.01) == Excitation('chirp', 6.0, 10.0).sample(0.01)


@pytest.mark.parametrize('kwargs, message', [
    (dict(profile='sine'), r"profile: 'sine' is not one of steps, chirp, prbs"),
    (dict(amplitude_V=30.0), r'amplitude_V: 30.0 is not in \(0, 24\]'),
    (dict(amplitude_V=0.0), r'amplitude_V: 0.0 is not in \(0, 24\]'),
    (dict(amplitude_V=float('nan')), r'amplitude_V: nan is not in'),
    (dict(amplitude_V='x'), r"amplitude_V: 'x' is not a number"),
    (dict(duration_s=-1.0), r'duration_s: -1.0 is not in \(0, 3600\]'),
    (dict(duration_s=1.0, hold_s=1.0), r'duration_s: 1 s holds fewer than 2 levels'),
    (dict(profile='chirp', start_hz=2.0, end_hz=1.0), r'end_hz: 1 must be above start_hz 2'),
    (dict(profile='chirp', end_hz=50.0), r'end_hz: 50.0 is not in \(0, 20\]'),
    (dict(profile='prbs', duration_s=0.5), r'duration_s: 0.5 s is fewer than 4 bits'),
    (dict(profile='prbs', seed=-1), r'seed: -1 is not a non-negative integer'),
    (dict(differential_share=1.0), r'differential_share: must be below 1'),
])
def test_bad_excitation_parameters_are_refused_with_the_reason(kwargs, message):
    args = dict(profile='steps', amplitude_V=6.0, duration_s=10.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Excitation(**args)
