"""The controller on a real base, for a full ROS 2 install: odometry,
fuzzy_steering and velocity_controller, with no simulator and no path
publisher. The robot's geometry, bus voltage and joint names are required:

  ros2 launch hfuzzy_nav robot.launch.py wheel_radius_m:=0.05 half_track_m:=0.15 \\
      supply_voltage_V:=12.0 left_joint:=left_wheel_joint right_joint:=right_wheel_joint

Built from hfuzzy_nav.ros.graph.plan_robot(), which checks every argument
against its parameter. Paths come on reference_path or the follow_path
action; commands go to cmd_vel (TwistStamped by default) or, with
velocity_controller driving the motors, to wheel_voltages / wheel_commands."""
from dataclasses import MISSING, fields

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.launch_nodes import launch_nodes

DESCRIPTIONS = {
    'wheel_radius_m': 'driving wheel radius [m] (required)',
    'half_track_m': 'half the distance between the wheels [m] (required)',
    'supply_voltage_V': 'motor bus voltage [V]: the saturation and, for duty output, the '
                        'divisor without a battery_state (required)',
    'left_joint': 'JointState name of the left wheel (required)',
    'right_joint': 'JointState name of the right wheel (required)',
    'controller': graph.CONTROLLER.description,
    'namespace': 'namespace of the robot',
    'params_file': 'ROS parameter file (empty: the schema defaults, cautious limits)',
    'cmd_vel_stamped': 'true: cmd_vel is TwistStamped (Jazzy diff_drive_controller)',
    'output': 'volts (wheel_voltages) or duty (wheel_commands, for a forward command controller)',
    'managed': 'true: fuzzy_steering and velocity_controller wait for a lifecycle manager',
    'use_sim_time': 'true: run on /clock',
}


def launch_setup(context):
    values = {f.name: LaunchConfiguration(f.name).perform(context) for f in fields(graph.RobotArgs)}
    return launch_nodes(Node, graph.plan_robot(graph.RobotArgs(**values)))


def generate_launch_description():
    arguments = []
    for f in fields(graph.RobotArgs):
        kwargs = {} if f.default is MISSING else {'default_value': f.default}
        arguments.append(DeclareLaunchArgument(f.name, description=DESCRIPTIONS[f.name], **kwargs))
    return LaunchDescription(arguments + [OpaqueFunction(function=launch_setup)])
