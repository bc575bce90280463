# A slalom: a straight run-in, then arcs of 0.8 m radius that alternate left
# and right (60 degrees each; half sweeps at the ends, so the heading swings
# about the straight's direction), and a straight run-out, at 0.45 m/s. Held
# out of `hfuzzy-nav tune`'s default tuning set: the curvature reverses every
# 0.84 m, which none of the tuning scenarios does.
description: a slalom of alternating 0.8 m arcs at 0.45 m/s
speed_mps: 0.45
accel_mps2: 0.5
path:
  - line: {length_m: 1.0}
  - arc: {radius_m: 0.8, angle_rad: 0.5236}
  - arc: {radius_m: 0.8, angle_rad: -1.0472}
  - arc: {radius_m: 0.8, angle_rad: 1.0472}
  - arc: {radius_m: 0.8, angle_rad: -1.0472}
  - arc: {radius_m: 0.8, angle_rad: 1.0472}
  - arc: {radius_m: 0.8, angle_rad: -0.5236}
  - line: {length_m: 1.0}
