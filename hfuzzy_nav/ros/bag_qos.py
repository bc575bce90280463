"""QoS profiles between rclpy and rosbag2's metadata form."""
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from hfuzzy_nav.bags.bag import INFINITE_DURATION

_INFINITE_NS = INFINITE_DURATION['sec'] * 10 ** 9 + INFINITE_DURATION['nsec']


def _duration(d):
    ns = d.nanoseconds
    if ns == 0 or ns >= _INFINITE_NS:
        return dict(INFINITE_DURATION)
    return {'sec': ns // 10 ** 9, 'nsec': ns % 10 ** 9}


def profile_to_dict(q):
    """An rclpy QoSProfile as rosbag2 (version 9) writes it."""
    return {'history': q.history.name.lower(), 'depth': int(q.depth),
            'reliability': q.reliability.name.lower(), 'durability': q.durability.name.lower(),
            'deadline': _duration(q.deadline), 'lifespan': _duration(q.lifespan),
            'liveliness': q.liveliness.name.lower(),
            'liveliness_lease_duration': _duration(q.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': bool(q.avoid_ros_namespace_conventions)}


def dict_to_profile(d, depth=None):
    """The QoSProfile to replay with (history keep-last, depth as recorded or given),
    from a profile in either of rosbag2's forms (policies as words, version 9, or
    as integers, version 8). A policy the bag leaves unknown gets the default:
    rmw refuses a publisher with an unknown policy."""
    def enum(kind, key, default):
        value = d.get(key, default)
        try:
            found = kind(value) if isinstance(value, int) else kind[str(value).upper()]
        except (ValueError, KeyError):
            found = None
        return kind[default.upper()] if found is None or found.name == 'UNKNOWN' else found

    profile = QoSProfile(depth=int(depth or d.get('depth') or 10),
                         history=HistoryPolicy.KEEP_LAST,
                         reliability=enum(ReliabilityPolicy, 'reliability', 'reliable'),
                         durability=enum(DurabilityPolicy, 'durability', 'volatile'),
                         liveliness=enum(LivelinessPolicy, 'liveliness', 'automatic'))
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        value = d.get(key)
        if isinstance(value, dict) and value != INFINITE_DURATION and (value.get('sec') or value.get('nsec')):
            setattr(profile, key, Duration(seconds=value.get('sec', 0), nanoseconds=value.get('nsec', 0)))
    return profile


def request_for_offers(offers, depth=100):
    """What to subscribe with so every publisher matches (rosbag2's rule):
    reliable only if all offer it, transient local only if all offer it."""
    reliable = offers and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = offers and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
