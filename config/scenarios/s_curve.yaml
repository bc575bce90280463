# Fig. 8: straight, a left arc of 1 m radius, the opposite arc, straight, at 0.5 m/s.
# The arcs' sweep is not printed; a quarter circle each is chosen and kept fixed.
description: S-curve of the paper's Fig. 8
speed_mps: 0.5
accel_mps2: 0.5
path:
  - line: {length_m: 1.5}
  - arc: {radius_m: 1.0, angle_rad: 1.5708}
  - arc: {radius_m: 1.0, angle_rad: -1.5708}
  - line: {length_m: 1.5}
duration_s: 16.0
