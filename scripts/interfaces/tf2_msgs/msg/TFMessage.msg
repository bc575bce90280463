# ROS 2 Jazzy tf2_msgs/msg/TFMessage, from ros2/geometry2 branch jazzy (0.36.x).
# The message of /tf and /tf_static.
geometry_msgs/TransformStamped[] transforms
