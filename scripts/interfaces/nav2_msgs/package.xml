<?xml version="1.0"?>
<!--
  A minimal nav2_msgs of ROS 2 Jazzy: only the action FollowPath (the
  controller server's action), because that is all this project uses and the
  full package needs geographic_msgs and a nav2 build setup that the PyPI
  wheels do not have. scripts/build-interfaces builds it only where
  `import nav2_msgs` fails; a full ROS install uses its own nav2_msgs. The
  definition is Jazzy's (ros-navigation/navigation2, branch jazzy), so its type
  hashes are those of a real Jazzy controller server.
-->
<package format="3">
  <name>nav2_msgs</name>
  <version>1.3.13</version>
  <description>nav2_msgs/action/FollowPath of ROS 2 Jazzy (only that action)</description>
  <maintainer email="hfuzzy_nav@example.com">hfuzzy_nav</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>action_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
