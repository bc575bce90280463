"""Planar rigid transforms (x, y, theta) for REP-105's map -> odom -> base_link:
composition, inverse, and the map -> odom offset a pose fix implies, so odom
stays continuous while the map pose is corrected. No ROS."""
import math

from hfuzzy_nav.core.dead_reckoning import wrap_angle

IDENTITY = (0.0, 0.0, 0.0)


def compose(a, b):
    """a * b: the pose b (given in a's frame) in a's parent frame."""
    ax, ay, ath = a
    c, s = math.cos(ath), math.sin(ath)
    return ax + c * b[0] - s * b[1], ay + s * b[0] + c * b[1], wrap_angle(ath + b[2])


def inverse(a):
    ax, ay, ath = a
    c, s = math.cos(ath), math.sin(ath)
    return -c * ax - s * ay, s * ax - c * ay, wrap_angle(-ath)


def blend(a, b, gain):
    """From pose a towards pose b by `gain` in (0, 1] (1: b)."""
    if not 0.0 < gain <= 1.0:
        raise ValueError(f'gain must be in (0, 1], got {gain}')
    return (a[0] + gain * (b[0] - a[0]), a[1] + gain * (b[1] - a[1]),
            wrap_angle(a[2] + gain * wrap_angle(b[2] - a[2])))


def corrected_map_to_odom(map_to_odom, odom_pose, map_pose, gain=1.0):
    """The map -> odom transform after a fix: the robot's map pose moves from
    map_to_odom * odom_pose towards the measured `map_pose` by `gain`, and the
    difference goes into map -> odom (odom_pose itself is not touched)."""
    estimate = compose(map_to_odom, odom_pose)
    return compose(blend(estimate, map_pose, gain), inverse(odom_pose))
