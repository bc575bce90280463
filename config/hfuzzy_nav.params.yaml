# ROS 2 parameters of every hfuzzy_nav node (ros2 run ... --ros-args
# --params-file config/hfuzzy_nav.params.yaml; `hfuzzy-nav launch` passes it).
# The robot's numbers default to config/robot.yaml and the controller's to
# config/controllers/<controller_preset>.yaml; set any of their keys here to
# override them, e.g. `steering.lookahead_m: 0.3` or `wheel_radius_m: 0.1`.
# Node keys are written /**/name so that they also match namespaced nodes.
/**:
  ros__parameters:
    controller_preset: paper          # paper, enhanced or a preset .yaml path

/**/odometry:
  ros__parameters:
    frame_id: odom
    child_frame_id: base_link
    left_joint: left_wheel_joint
    right_joint: right_wheel_joint
    correction_gain: 1.0              # 1: a pose_correction replaces the estimate

/**/fuzzy_steering:
  ros__parameters:
    mode: position                    # position: track reference_path; velocity: relay cmd_vel_in
    done_after_s: 2.0                 # a path is done this long after its last pose stamp

/**/velocity_controller:
  ros__parameters:
    cmd_vel_stamped: false            # true: geometry_msgs/TwistStamped (diff_drive_controller style)
    cmd_vel_timeout_s: 0.5
    encoder_timeout_s: 0.1
    left_joint: left_wheel_joint
    right_joint: right_wheel_joint

/**/diff_drive_sim:
  ros__parameters:
    publish_period_s: 0.01            # encoders and ground truth at 100 Hz
    real_time_factor: 1.0
    publish_clock: true
    frame_id: odom
    child_frame_id: base_link

/**/path_publisher:
  ros__parameters:
    scenario: s_curve
    start_delay_s: 1.0                # the path's first stamp is this far after publishing
    sample_period_s: 0.05             # spacing of the path's pose stamps
    min_subscribers: 1                # wait for this many subscribers before publishing
    frame_id: odom
