"""The simulated node graph for a full ROS 2 install (`ros2 launch hfuzzy_nav
sim.launch.py scenario:=s_curve controller_preset:=enhanced`). Built from
hfuzzy_nav.ros.graph.plan(), as `hfuzzy-nav launch` is: one launch argument
per GraphArgs field, and each node gets the plan's parameters and remaps
(test_launch_file.py checks both launchers give every node the same)."""
from dataclasses import fields

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.launch_nodes import launch_nodes

DESCRIPTIONS = {
    'scenario': 'built-in scenario name or path to a scenario .yaml',
    'controller_preset': 'paper, enhanced, kanayama, pure_pursuit or a preset .yaml',
    'namespace': 'namespace of the robot (its /clock is remapped into it)',
    'params_file': 'ROS parameter file (empty: the package\'s config/hfuzzy_nav.params.yaml)',
    'real_time_factor': 'simulated seconds per wall second',
    'record': 'a bag directory: record the run there',
    'min_subscribers': 'reference_path subscribers to wait for before the path starts',
    'stats_file': "write the plant's loop statistics (JSON) here",
    'robot_file': "a robot .yaml for every node (e.g. from `hfuzzy-nav identify`; empty: the package's)",
}


def launch_setup(context):
    values = {f.name: LaunchConfiguration(f.name).perform(context) for f in fields(graph.GraphArgs)}
    args = graph.GraphArgs.from_strings(values)
    return launch_nodes(Node, graph.plan(args, load_scenario(args.scenario)))


def generate_launch_description():
    defaults = graph.GraphArgs()
    arguments = [DeclareLaunchArgument(f.name, default_value=str(getattr(defaults, f.name)),
                                       description=DESCRIPTIONS[f.name])
                 for f in fields(graph.GraphArgs)]
    return LaunchDescription(arguments + [OpaqueFunction(function=launch_setup)])
