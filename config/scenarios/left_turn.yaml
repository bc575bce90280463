# Fig. 7: keep v = 0.8 m/s through a left turn. The geometry is not printed;
# chosen and kept fixed: 3 m straight, a 90 degree left turn of 0.3 m radius
# (a street corner), 5 m straight.
description: left turn at 0.8 m/s, the paper's Fig. 7
speed_mps: 0.8
accel_mps2: 0.5
path:
  - line: {length_m: 3.0}
  - arc: {radius_m: 0.3, angle_rad: 1.5708}
  - line: {length_m: 5.0}
duration_s: 14.0
