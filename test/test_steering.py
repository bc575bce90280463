"""Posture error (eq 24) and the fuzzy steering (Table 2)."""
import math

import pytest

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.steering import posture_error


def test_posture_error_is_the_reference_seen_from_the_robot():
    e_x, e_y, e_th = posture_error(1.0, 1.0, math.pi / 2, 1.0, 2.0, math.pi)
    assert e_x == pytest.approx(1.0) and e_y == pytest.approx(0.0)
    assert e_th == pytest.approx(math.pi / 2)
    e_x, e_y, _ = posture_error(0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    assert e_y == pytest.approx(1.0)  # to the left is +y (REP-103)


@pytest.fixture(scope='module')
def paper():
    return load_preset('paper').make_steering()


def test_reference_ahead_drives_straight_faster_with_distance(paper):
    speeds = [paper.command(0, 0, 0, d, 0, 0)[0] for d in (0.0, 0.1, 0.3, 0.6, 2.0)]
    assert speeds[0] == 0.0
    assert speeds == sorted(speeds) and speeds[-1] > speeds[1]
    assert paper.command(0, 0, 0, 1.0, 0, 0)[1] == 0.0


def test_reference_to_the_left_turns_left_and_slows(paper):
    v_ahead, _ = paper.command(0, 0, 0, 0.5, 0.0, 0)
    v_left, w_left = paper.command(0, 0, 0, 0.5 * math.cos(0.6), 0.5 * math.sin(0.6), 0)
    assert w_left > 0.0 and v_left < v_ahead


def test_reference_beside_or_behind_stops_and_turns(paper):
    v, w = paper.command(0, 0, 0, -0.1, 1.0, 0)   # phi beyond pi/2: Table 2 row PB
    assert v == 0.0 and w > 0.0
    v, w = paper.command(0, 0, 0, -0.1, -1.0, 0)  # phi beyond -pi/2: row NB
    assert v == 0.0 and w < 0.0


def test_steering_is_mirror_symmetric(paper):
    v1, w1 = paper.command(0, 0, 0, 0.4, 0.2, 0)
    v2, w2 = paper.command(0, 0, 0, 0.4, -0.2, 0)
    assert v1 == pytest.approx(v2) and w1 == pytest.approx(-w2)


def test_enhanced_feedforward_commands_the_reference_velocity_on_the_reference():
    st = load_preset('enhanced').make_steering()
    v, w = st.command(1.0, 2.0, 0.3, 1.0, 2.0, 0.3, ref_v_mps=0.5, ref_w_radps=0.5)
    assert v == pytest.approx(0.5) and w == pytest.approx(0.5)
    v, w = st.command(1.0, 1.9, 0.3, 1.0, 2.0, 0.3, ref_v_mps=0.5, ref_w_radps=0.0)
    assert w > 0.0  # reference to the left: corrects towards it
