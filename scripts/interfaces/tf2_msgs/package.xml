<?xml version="1.0"?>
<!--
  tf2_msgs of ROS 2 Jazzy, reduced to the one message this project uses
  (TFMessage, the type of /tf and /tf_static), for venvs built from the PyPI
  wheels, which have no tf2_msgs. scripts/build-interfaces builds it only where
  `import tf2_msgs` fails; a full ROS install uses its own tf2_msgs. The
  definition is Jazzy's (ros2/geometry2, branch jazzy), so the type hash and
  the wire format are those of a real Jazzy /tf.
-->
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.4</version>
  <description>tf2_msgs/msg/TFMessage of ROS 2 Jazzy (only that message)</description>
  <maintainer email="hfuzzy_nav@example.com">hfuzzy_nav</maintainer>
  <license>BSD</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
