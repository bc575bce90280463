<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hfuzzy_nav</name>
  <version>0.1.0</version>
  <description>Hierarchical fuzzy navigation of differential-drive robots (Lin, Huang and Chuang 2005): odometry, fuzzy steering, PFLC/PFAC velocity control and a simulated plant as ROS 2 nodes.</description>
  <maintainer email="hfuzzy-nav@example.org">hfuzzy_nav developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>nav2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- mcap, mcap-ros2-support and rosbags (bags) come from pip: requirements.txt -->
  <!-- optuna (the tuner's TPE sampler and study) and dask[distributed] (its trials on a Dask cluster) come from pip: requirements.txt -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>action_msgs</test_depend>
  <!-- pyfuzzylite (the fuzzy oracle), simpful (the compute benchmark's baseline), colcon-core and colcon-ros (the colcon build test) come from pip: requirements-test.txt -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
