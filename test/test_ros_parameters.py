"""ROS parameter descriptors come from the schema: description with unit,
range, choices, read-only."""
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import descriptor
from hfuzzy_nav.core.robot import ROBOT_SCHEMA


def test_a_descriptor_carries_the_unit_range_and_liveness():
    d = descriptor(node('velocity_controller').schema.by_name['cmd_vel_timeout_s'])
    assert '[s]' in d.description and not d.read_only
    r = d.floating_point_range[0]
    assert (r.from_value, r.to_value) == (0.01, 60.0)


def test_choices_and_integer_ranges_reach_the_descriptor():
    assert descriptor(node('fuzzy_steering').schema.by_name['mode']).additional_constraints == \
        'one of: position, velocity'
    r = descriptor(ROBOT_SCHEMA.by_name['encoder_ticks_per_rev']).integer_range[0]
    assert (r.from_value, r.to_value) == (0, 10 ** 9)
    assert descriptor(ROBOT_SCHEMA.by_name['wheel_radius_m']).read_only
