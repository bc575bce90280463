# A scenario of your own (docs/nodes_and_parameters.md lists every key):
# 2 m straight, a half circle to the left, 2 m back, at 0.4 m/s, on a plant
# 30 kg heavier than the robot the controllers read.
name: my_scenario
description: out, a half turn to the left, and back
speed_mps: 0.4
accel_mps2: 0.5
path:
  - line: {length_m: 2.0}
  - arc: {radius_m: 0.75, angle_rad: 3.1416}
  - line: {length_m: 2.0}
initial_pose: {x_m: 0.0, y_m: 0.0, theta_rad: 0.0}
plant: {payload_kg: 30}
