# ROS 2 parameters of the hfuzzy_nav nodes (ros2 run ... --ros-args
# --params-file config/hfuzzy_nav.params.yaml; both launchers pass it first).
# Each key is declared once in the schema (docs/nodes_and_parameters.md),
# which gives its default, unit and range; a key no node declares stops the
# node with the nearest valid name. This file sets only what differs from
# the schema, each value with its reason (test_params_file.py keeps it so):
# nothing today. The schema's defaults are those of a cautious indoor robot
# (0.5 m/s, 1 m/s^2, untimed paths at 0.3 m/s); on a real base, set here what
# it can do. The simulated scenario runs give the steering the paper's
# unlimited commands themselves (ros/graph.py SCENARIO_LIMITS), not through
# this file. The robot's numbers default to config/robot.yaml and the
# controller's to the preset named by `controller`; set any of their keys
# here to override them, e.g. `steering.lookahead_m: 0.3`.
# Node keys are written /**/name so that they also match namespaced nodes.
# What a run decides (controller, the scenario, its mode and initial pose,
# real_time_factor, use_sim_time) comes from the launchers' arguments, not
# from here: a node-specific key in this file would override them.

/**:
  ros__parameters: {}
