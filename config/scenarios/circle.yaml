description: one full left circle of 1.5 m radius at 0.5 m/s
speed_mps: 0.5
path:
  - arc: {radius_m: 1.5, angle_rad: 6.2832}
