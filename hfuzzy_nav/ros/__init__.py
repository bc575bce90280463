"""The ROS 2 shells: each node maps messages and parameters onto the core."""
