description: a 2 m square with 0.2 m corner radii at 0.4 m/s
speed_mps: 0.4
path:
  - line: {length_m: 1.6}
  - arc: {radius_m: 0.2, angle_rad: 1.5708}
  - line: {length_m: 1.6}
  - arc: {radius_m: 0.2, angle_rad: 1.5708}
  - line: {length_m: 1.6}
  - arc: {radius_m: 0.2, angle_rad: 1.5708}
  - line: {length_m: 1.6}
  - arc: {radius_m: 0.2, angle_rad: 1.5708}
