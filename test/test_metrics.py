"""Metrics on synthetic runs whose answers are known."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.metrics import METRIC_KEYS, tracking_metrics
from hfuzzy_nav.core.reference import (PathReference, SampledReference, SegmentPath, TrapezoidSpeed,
                                  arc, line)


def straight(length=5.0, speed=0.5):
    return SampledReference.from_reference(
        PathReference(SegmentPath([line(length)]), TrapezoidSpeed(length, speed, 10.0)), 0.01)


def test_lagging_robot_has_position_error_but_no_cross_track_error():
    ref = straight()
    t = np.linspace(0, 8, 801)
    rx, ry, rth, rv, rw = ref.at_times(t)
    lag = 0.3
    x = np.maximum(rx - lag, 0.0)
    m = tracking_metrics(t, x, ry, rth, rv, rw, ref, wall_time_s=0.5)
    assert set(m) == set(METRIC_KEYS)
    assert m['max_position_error_m'] == pytest.approx(lag, abs=1e-6)
    assert m['max_cross_track_error_m'] == pytest.approx(0.0, abs=1e-9)
    assert m['max_orientation_error_rad'] == pytest.approx(0.0, abs=1e-9)
    assert m['real_time_factor'] == pytest.approx(16.0)


def test_lateral_offset_is_cross_track_and_orientation_against_tangent():
    ref = straight()
    t = np.linspace(0, 8, 801)
    rx, ry, rth, rv, rw = ref.at_times(t)
    m = tracking_metrics(t, rx, ry + 0.1, rth + 0.05, rv, rw, ref)
    assert m['max_cross_track_error_m'] == pytest.approx(0.1, abs=1e-6)
    assert m['max_orientation_error_rad'] == pytest.approx(0.05, abs=1e-9)
    assert m['overshoot_m'] == pytest.approx(0.1, abs=1e-6)  # no turn: the largest offset
    assert m['settling_time_s'] is None  # never within the 0.05 m band


def test_overshoot_counts_only_the_outside_of_the_turn_and_settling_from_the_turn():
    path = PathReference(SegmentPath([line(2.0), arc(0.5, math.pi / 2), line(3.0)]),
                         TrapezoidSpeed(5.0 + math.pi / 4, 0.5, 10.0))
    ref = SampledReference.from_reference(path, 0.01)
    t = np.arange(0.0, ref.end_time_s, 0.01)
    rx, ry, rth, rv, rw = ref.at_times(t)
    turn_t = ref.first_turn_time_s()
    assert turn_t == pytest.approx(2.0 / 0.5, abs=0.05)
    # After the turn (heading +y), push the robot outside (to +x) by a decaying bump.
    bump = np.where(t > turn_t + 1.5, 0.3 * np.exp(-(t - turn_t - 1.5)), 0.0)
    m = tracking_metrics(t, rx + bump * (rth > 1.5), ry, rth, rv, rw, ref)
    assert m['overshoot_m'] == pytest.approx(0.3, abs=0.01)
    expected_settle = 1.5 + math.log(0.3 / 0.05)
    assert m['settling_time_s'] == pytest.approx(expected_settle, abs=0.05)
    # The same bump to the inside is no overshoot.
    m_in = tracking_metrics(t, rx - bump * (rth > 1.5), ry, rth, rv, rw, ref)
    assert m_in['overshoot_m'] < 0.01
