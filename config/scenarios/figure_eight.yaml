description: a figure eight of two 1 m circles at 0.4 m/s
speed_mps: 0.4
path:
  - arc: {radius_m: 1.0, angle_rad: 6.2832}
  - arc: {radius_m: 1.0, angle_rad: -6.2832}
