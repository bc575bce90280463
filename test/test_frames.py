"""Planar transforms and the map -> odom correction."""
import math

import pytest

from hfuzzy_nav.core.frames import IDENTITY, blend, compose, corrected_map_to_odom, inverse


def close(a, b):
    return all(abs(p - q) < 1e-12 for p, q in zip(a, b))


def test_compose_and_inverse():
    a = (1.0, 2.0, 0.5)
    b = (0.3, -0.7, 2.9)
    assert close(compose(a, inverse(a)), IDENTITY)
    assert close(compose(inverse(a), compose(a, b)), b)
    assert close(compose((0.0, 0.0, math.pi / 2), (1.0, 0.0, 0.0)), (0.0, 1.0, math.pi / 2))


def test_a_full_correction_puts_the_robot_at_the_fix_without_moving_odom():
    odom_pose = (2.0, 1.0, 0.3)
    fix = (5.0, -1.0, -2.0)
    t = corrected_map_to_odom(IDENTITY, odom_pose, fix)
    assert close(compose(t, odom_pose), fix)


def test_a_partial_correction_moves_part_of_the_way():
    odom_pose = (1.0, 0.0, 0.0)
    t = corrected_map_to_odom(IDENTITY, odom_pose, (1.0, 2.0, 0.0), gain=0.25)
    assert compose(t, odom_pose) == pytest.approx((1.0, 0.5, 0.0))


def test_blend_takes_the_short_way_round():
    x, y, th = blend((0, 0, 3.0), (0, 0, -3.0), 0.5)
    assert abs(th) == pytest.approx(math.pi, abs=0.01)
    with pytest.raises(ValueError):
        blend(IDENTITY, IDENTITY, 0.0)
