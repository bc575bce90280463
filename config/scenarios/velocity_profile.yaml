# Fig. 6: a trapezoidal linear velocity up to 0.8 m/s and, at the same time,
# a trapezoidal angular velocity down to -1.5 rad/s, tracked in velocity mode.
description: velocity profile tracking, the paper's Fig. 6
mode: velocity
v_mps: [[0.0, 0.0], [1.0, 0.0], [3.0, 0.8], [7.0, 0.8], [9.0, 0.0]]
w_radps: [[0.0, 0.0], [2.0, 0.0], [4.0, -1.5], [6.0, -1.5], [8.0, 0.0]]
duration_s: 11.0
