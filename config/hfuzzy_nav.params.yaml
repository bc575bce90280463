# ROS 2 parameters of the hfuzzy_nav nodes (ros2 run ... --ros-args
# --params-file config/hfuzzy_nav.params.yaml; both launchers pass it first).
# Each key is declared once in the schema (README: Parameters), which gives
# its default, unit and range; a key no node declares stops the node with
# the nearest valid name. The robot's numbers default to config/robot.yaml
# and the controller's to the preset named by controller_preset; set any of
# their keys here to override them, e.g. `steering.lookahead_m: 0.3`.
# Node keys are written /**/name so that they also match namespaced nodes.
# What a run decides (controller_preset, the scenario, its mode and initial
# pose, real_time_factor, use_sim_time) comes from the launchers' arguments,
# not from here: a node-specific key in this file would override them.

/**/odometry:
  ros__parameters:
    frame_id: odom
    child_frame_id: base_link
    left_joint: left_wheel_joint
    right_joint: right_wheel_joint
    correction_gain: 1.0              # 1: a pose_correction replaces the estimate

/**/fuzzy_steering:
  ros__parameters:
    done_after_s: 2.0                 # a path is done this long after its last pose stamp

/**/velocity_controller:
  ros__parameters:
    cmd_vel_stamped: false            # true: geometry_msgs/TwistStamped (diff_drive_controller style)
    cmd_vel_timeout_s: 0.3
    encoder_timeout_s: 0.1
    left_joint: left_wheel_joint
    right_joint: right_wheel_joint

/**/diff_drive_sim:
  ros__parameters:
    publish_period_s: 0.01            # encoders and ground truth at 100 Hz
    publish_clock: true
    frame_id: odom
    child_frame_id: base_link

/**/path_publisher:
  ros__parameters:
    start_delay_s: 1.0                # the path's first stamp is this far after publishing
    sample_period_s: 0.05             # spacing of the path's pose stamps
    frame_id: odom
