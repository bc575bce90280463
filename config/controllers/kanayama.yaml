# Baseline "kanayama": Kanayama et al. (1990) tracking law over PI
# wheel-velocity loops, on the same plant and interfaces. The fuzzy sections
# are inherited from paper.yaml but unused. Gains chosen for this robot:
# K_y = K_theta^2 / 4 (critically damped lateral error at small errors),
# K_x gives a 0.7 s along-track time constant; tuned on the circle
# (test_baselines.py).
extends: paper.yaml
description: Kanayama tracking law over PI wheel-velocity loops

odometry:
  integration: exact_arc

steering:
  algorithm: kanayama
  kanayama:
    k_x_per_s: 1.5
    k_y_per_m2: 4.0
    k_theta_per_m: 4.0

velocity_loops:
  type: pi
  pi:
    proportional_gain_V_per_radps: 1.5     # per wheel
    integral_gain_V_per_rad: 15.0
    feedforward_gain_V_per_radps: 1.13     # K_e r_g, the mean of the two motors
