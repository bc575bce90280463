"""launch/robot.launch.py: the controller on a real base. Loaded with the
stand-ins of test_launch_file.py; its geometry and joints are required, each
argument is checked, and the three nodes it plans drive a base over DDS."""
import math
import time

import pytest
from nav_msgs.msg import Odometry, Path

from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.qos import PATH_QOS
from hfuzzy_nav.launching.launcher import command_line, write_run_params
from ros_harness import ROOT, NodeProc
from hfuzzy_nav.core.robot import load_robot
from test_launch_file import load_launch_file
from untimed_paths import untimed_path

GEOMETRY = {'wheel_radius_m': '0.05', 'half_track_m': '0.15', 'supply_voltage_V': '12.0',
            'left_joint': 'wheel_l', 'right_joint': 'wheel_r'}


@pytest.fixture
def robot_launch(monkeypatch):
    arguments, nodes = load_launch_file(monkeypatch, 'robot.launch.py')
    nodes.arguments = arguments
    return nodes


def test_geometry_and_joints_are_required_arguments(robot_launch):
    required = {name for name, kw in robot_launch.arguments.items() if 'default_value' not in kw}
    assert required == set(GEOMETRY)
    assert all(kw['description'] for kw in robot_launch.arguments.values())


def test_it_runs_the_three_controller_nodes_with_the_robot_given(robot_launch):
    nodes = robot_launch(**GEOMETRY)
    assert set(nodes) == {'odometry', 'fuzzy_steering', 'velocity_controller'}
    vc = nodes['velocity_controller']['parameters'][-1]
    assert vc['wheel_radius_m'] == 0.05 and vc['half_track_m'] == 0.15 and vc['supply_voltage_V'] == 12.0
    assert vc['left_joint'] == 'wheel_l' and vc['cmd_vel_stamped'] is True and vc['output'] == 'volts'
    odo = nodes['odometry']['parameters'][-1]
    assert odo['wheel_radius_m'] == 0.05 and odo['right_joint'] == 'wheel_r'
    assert nodes['fuzzy_steering']['parameters'][-1]['cmd_vel_stamped'] is True
    for name, kw in nodes.items():   # every parameter is one the node declares
        known = graph.node_parameter_names(graph.node(name))
        assert set(kw['parameters'][-1]) <= known, name


@pytest.mark.parametrize('key, value, reason', [
    ('wheel_radius_m', '-0.05', 'wheel_radius_m'), ('wheel_radius_m', 'five', 'not a number'),
    ('left_joint', ' ', 'empty'), ('output', 'amps', 'output'), ('managed', 'yes', 'true or false'),
    ('right_joint', 'wheel_l', 'also the left_joint'), ('controller', 'nope', 'unknown controller'),
])
def test_bad_arguments_are_refused_by_name(robot_launch, key, value, reason):
    with pytest.raises(ConfigError, match=reason):
        robot_launch(**{**GEOMETRY, key: value})


def test_the_planned_nodes_drive_a_base(probe, procs, tmp_path):
    """The three nodes as planned, on the simulated robot standing in for the
    base (its geometry given as a real robot's would be), over DDS."""
    robot = load_robot()
    args = graph.RobotArgs(wheel_radius_m=str(robot.wheel_radius_m), half_track_m=str(robot.half_track_m),
                           supply_voltage_V=str(robot.supply_voltage_V), left_joint='left_wheel_joint',
                           right_joint='right_wheel_joint', use_sim_time='true',
                           controller='enhanced')
    planned = graph.plan_robot(args)
    run_params = write_run_params(tmp_path / 'robot.params.yaml', planned)
    procs.append(NodeProc('hfuzzy_nav.ros.diff_drive_sim',
                          params_files=[ROOT / 'config' / 'hfuzzy_nav.params.yaml']))
    for n in planned:
        cmd = command_line(n, run_params)
        procs.append(NodeProc(n.module, *cmd[cmd.index('--ros-args') + 1:]))
    truth = probe.subscribe(Odometry, 'ground_truth/odom')
    path = probe.publisher(Path, 'reference_path', PATH_QOS)
    probe.spin_until(lambda: path.get_subscription_count() > 0 and truth, 60.0, 'the nodes')
    # Sent again every 2 s until the base moves: an untimed path is refused while
    # the steering has no odometry yet, which on a loaded machine can take seconds.
    deadline = time.monotonic() + 30.0
    while truth[-1].pose.pose.position.x < 0.02:
        assert time.monotonic() < deadline, 'the base never started on the path'
        path.publish(untimed_path([(0.05 * k, 0.0) for k in range(21)]))
        resend = time.monotonic() + 2.0
        while time.monotonic() < resend and truth[-1].pose.pose.position.x < 0.02:
            probe.spin_for(0.05)
    probe.spin_until(lambda: truth[-1].pose.pose.position.x > 0.8, 30.0, 'the base to drive 0.8 m')
    assert max(abs(m.pose.pose.position.y) for m in truth) < 0.05
    assert all(math.isfinite(m.pose.pose.position.x) for m in truth)


def test_a_namespace_takes_the_tf_tree_along(robot_launch):
    nodes = robot_launch(**{**GEOMETRY, 'namespace': 'robot2'})
    for kw in nodes.values():
        assert kw['namespace'] == '/robot2'
        assert kw['remappings'] == [('/tf', '/robot2/tf'), ('/tf_static', '/robot2/tf_static')]
