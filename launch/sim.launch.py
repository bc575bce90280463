"""The simulated node graph for a full ROS 2 install (`ros2 launch hfuzzy_nav
sim.launch.py scenario:=s_curve`). Machines without ros2 launch use
`hfuzzy-nav launch`, which starts the same nodes (test_launch_file.py keeps
the two in step)."""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'hfuzzy_nav'
# (executable, uses sim time): the plant is the clock.
NODES = (
    ('diff_drive_sim', False),
    ('odometry', True),
    ('velocity_controller', True),
    ('fuzzy_steering', True),
    ('path_publisher', True),
)


def generate_launch_description():
    params = os.path.join(get_package_share_directory(PACKAGE), 'config', 'hfuzzy_nav.params.yaml')
    namespace = LaunchConfiguration('namespace')
    args = [
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the robot'),
        DeclareLaunchArgument('scenario', default_value='s_curve', description='scenario to publish'),
        DeclareLaunchArgument('controller_preset', default_value='paper',
                              description='paper, enhanced or a preset .yaml'),
        DeclareLaunchArgument('params_file', default_value=params, description='ROS parameter file'),
    ]
    nodes = [
        Node(package=PACKAGE, executable=exe, name=exe, namespace=namespace, output='screen',
             parameters=[LaunchConfiguration('params_file'),
                         {'use_sim_time': sim_time,
                          'controller_preset': LaunchConfiguration('controller_preset')},
                         *([{'scenario': LaunchConfiguration('scenario')}]
                           if exe == 'path_publisher' else [])])
        for exe, sim_time in NODES
    ]
    return LaunchDescription(args + nodes)
