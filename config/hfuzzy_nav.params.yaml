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
    publish_tf: true                  # odom -> base_link on /tf, as diff_drive_controller does
    map_frame_id: map                 # pose_correction fixes move map -> odom; odom never jumps
    correction_gain: 1.0              # 1: the map pose moves to the fix

/**/fuzzy_steering:
  ros__parameters:
    done_after_s: 2.0                 # a path is done this long after its last pose stamp
    # The paper's steering sends its commands unlimited; the simulated runs
    # reproduce it. On a real base, set these to what it can do (the schema's
    # defaults are a cautious indoor robot's).
    max_speed_mps: 3.0
    max_rate_radps: 6.0
    max_accel_mps2: 1000.0
    max_angular_accel_radps2: 10000.0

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
