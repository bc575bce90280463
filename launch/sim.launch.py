"""The simulated node graph for a full ROS 2 install (`ros2 launch hfuzzy_nav
sim.launch.py scenario:=s_curve controller:=enhanced`). Built from
hfuzzy_nav.ros.graph.plan(), as `hfuzzy-nav launch` is: one launch argument
per GraphArgs field, and each node gets the plan's parameters and remaps
(test_launch_file.py checks both launchers give every node the same).
An argument that only sets a node parameter has that parameter's
description (hfuzzy_nav.ros.graph)."""
from dataclasses import fields

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.launch_nodes import launch_nodes

DESCRIPTIONS = {
    'scenario': graph.node('path_publisher').schema.by_name['scenario'].description,
    'controller': graph.CONTROLLER.description,
    'namespace': 'namespace of the robot (its /clock is remapped into it)',
    'params_file': 'ROS parameter file (empty: the package\'s config/hfuzzy_nav.params.yaml)',
    'real_time_factor': graph.node('diff_drive_sim').schema.by_name['real_time_factor'].description,
    'record': 'a bag directory: record the run there',
    'min_subscribers': graph.node('path_publisher').schema.by_name['min_subscribers'].description,
    'stats_file': graph.node('diff_drive_sim').schema.by_name['stats_file'].description,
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
