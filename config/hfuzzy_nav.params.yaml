# ROS 2 parameters of the hfuzzy_nav nodes (ros2 run ... --ros-args
# --params-file config/hfuzzy_nav.params.yaml; both launchers pass it first).
# Each key is declared once in the schema (README: Parameters), which gives
# its default, unit and range; a key no node declares stops the node with
# the nearest valid name. This file sets only what differs from the schema,
# each value with its reason (test_params_file.py keeps it so). The robot's
# numbers default to config/robot.yaml
# and the controller's to the preset named by controller; set any of
# their keys here to override them, e.g. `steering.lookahead_m: 0.3`.
# Node keys are written /**/name so that they also match namespaced nodes.
# What a run decides (controller, the scenario, its mode and initial
# pose, real_time_factor, use_sim_time) comes from the launchers' arguments,
# not from here: a node-specific key in this file would override them.

/**/fuzzy_steering:
  ros__parameters:
    # The paper's steering sends its commands unlimited and the simulated runs
    # reproduce it; the schema's defaults are a cautious indoor robot's (on a
    # real base, set what it can do).
    max_speed_mps: 3.0                # velocity_controller's own max_speed_mps: no tighter cap
    max_rate_radps: 6.0               # velocity_controller's own max_rate_radps: no tighter cap
    max_accel_mps2: 1000.0            # the top of its range: no acceleration limit
    max_angular_accel_radps2: 10000.0 # the top of its range: no angular acceleration limit
