"""Reference paths, speed laws and nearest-point queries."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.reference import (PathReference, SampledReference, SegmentPath, TrapezoidSpeed,
                                  VelocityProfileReference, arc, line)


def test_segments_join_with_the_right_geometry():
    path = SegmentPath([line(1.0), arc(1.0, math.pi / 2), line(1.0)])
    assert path.length_m == pytest.approx(2.0 + math.pi / 2)
    x, y, th = path.pose_at(path.length_m)
    assert (x, y, th) == pytest.approx((2.0, 2.0, math.pi / 2))
    x, y, _ = path.pose_at(1.0 + math.pi / 4)
    assert math.hypot(x - 1.0, y - 1.0) == pytest.approx(1.0)  # on the arc about (1, 1)


def test_negative_angle_turns_right():
    x, y, th = SegmentPath([arc(2.0, -math.pi)]).pose_at(2 * math.pi)
    assert (x, y, th) == pytest.approx((0.0, -4.0, -math.pi), abs=1e-12)


def test_trapezoid_ramps_cruises_and_stops():
    sp = TrapezoidSpeed(10.0, 1.0, 0.5)
    assert sp.at(0.0) == (0.0, 0.0)
    assert sp.at(1.0) == pytest.approx((0.25, 0.5))
    assert sp.at(5.0)[1] == 1.0
    assert sp.at(sp.duration_s + 1) == (10.0, 0.0)
    assert sp.duration_s == pytest.approx(2 * 2.0 + (10.0 - 2.0) / 1.0)


def test_short_path_becomes_a_triangle_profile():
    sp = TrapezoidSpeed(0.5, 2.0, 0.5)
    assert sp.speed == pytest.approx(0.5) and sp.at(sp.duration_s)[0] == pytest.approx(0.5)


def test_reference_angular_velocity_is_curvature_times_speed():
    ref = PathReference(SegmentPath([arc(2.0, math.pi)]), TrapezoidSpeed(2 * math.pi, 0.5, 0.5))
    *_, v, w = ref.at(3.0)
    assert v == 0.5 and w == pytest.approx(0.25)


def test_velocity_profile_integrates_to_a_circle():
    ref = VelocityProfileReference([[0, 0.5], [20, 0.5]], [[0, 0.5], [20, 0.5]])
    x, y, th, v, w = ref.at(2 * math.pi / 0.5)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-6)


def test_nearest_point_gives_distance_side_and_tangent():
    path = PathReference(SegmentPath([line(2.0), arc(1.0, math.pi / 2)]), TrapezoidSpeed(3.6, 0.5, 0.5))
    sampled = SampledReference.from_reference(path, 0.02)
    dist, lateral, tangent, turn = sampled.nearest([1.0, 1.0, 3.5], [0.2, -0.3, 1.0])
    assert dist[:2] == pytest.approx([0.2, 0.3], abs=1e-6)
    assert lateral[0] > 0 > lateral[1]        # left of the path is positive
    assert tangent[:2] == pytest.approx([0.0, 0.0], abs=1e-6)
    assert dist[2] == pytest.approx(0.5, abs=1e-4)  # 1.5 m from the arc's centre (2, 1)
    assert tangent[2] == pytest.approx(math.pi / 2, abs=1e-3)
    assert turn[2] == 1.0 and turn[0] == 0.0


def test_sampled_reference_rejects_bad_times():
    with pytest.raises(ValueError):
        SampledReference([0.0, 0.0], [0, 1], [0, 0], [0, 0])
    sampled = SampledReference(np.arange(5.0), np.arange(5.0), np.zeros(5), np.zeros(5))
    assert sampled.v == pytest.approx([1.0] * 5)  # derived from the poses
