# Preset "paper": the hierarchy as published (Fig. 2). The paper gives the
# rule tables (config/rules/paper_rules.yaml) but not the membership
# functions' vertices, the output scales, K_i, C_i, Ts or the input scaling;
# the values below are this project's choices (README: "What the paper
# leaves open"). Angles in rad: 0.2618 = pi/12, 0.7854 = pi/4,
# 1.5708 = pi/2, 3.1416 = pi. Tuned so that the S-curve and left turn
# land where the paper's simulation column does (README).
description: the hierarchical fuzzy controller as published
sample_time_s: 0.01                 # Ts of odometry, FS, PFLC and PFAC
rules_file: rules/paper_rules.yaml  # relative to config/

odometry:
  integration: euler                # eq 23 as printed

steering:                           # FS, Table 2
  inference: min
  inputs:
    d_e:                            # m
      universe: [0.0, 5.0]
      terms:
        ZE: [0.0, 0.0, 0.2]
        PS: [0.0, 0.2, 0.4]
        PM: [0.2, 0.4, 0.6]
        PB: [0.4, 0.6, 5.0]
    phi:                            # rad, positive: reference to the left
      universe: [-3.1416, 3.1416]
      terms:
        NB: [-3.1416, -1.5708, -0.7854]
        NM: [-1.5708, -0.7854, -0.15]
        NS: [-0.7854, -0.15, 0.0]
        ZE: [-0.15, 0.0, 0.15]
        PS: [0.0, 0.15, 0.7854]
        PM: [0.15, 0.7854, 1.5708]
        PB: [0.7854, 1.5708, 3.1416]
  outputs:                          # equally spaced centres over the range
    v_d: {terms: [ZE, PS, PM, PB], range: [0.0, 1.2]}                 # m/s
    w_d: {terms: [NB, NM, NS, ZE, PS, PM, PB], range: [-1.0, 1.0]}    # rad/s
  lookahead_m: 0.0                  # enhanced: steer at a point ahead of the reference
  feedforward: false                # enhanced: add the reference's (v_r, w_r)

velocity_loops:                     # PFLC and PFAC, Table 1 for both
  inference: min
  inputs:
    r:                              # radius of (e/E, De/D)
      universe: [0.0, 2.0]
      terms:
        ZE: [0.0, 0.0, 0.5]
        PS: [0.0, 0.5, 1.0]
        PB: [0.5, 1.0, 2.0]
    theta:                          # rad, atan2(De/D, e/E)
      universe: [-3.1416, 3.1416]
      terms:
        NB: [-3.1416, -3.1416, -1.5708]
        NM: [-3.1416, -1.5708, 0.0]
        ZE: [-1.5708, 0.0, 1.5708]
        PM: [0.0, 1.5708, 3.1416]
        PB: [1.5708, 3.1416, 3.1416]
  outputs:
    u: {terms: [NB, NM, ZE, PM, PB], range: [-1.0, 1.0]}             # times C
  linear:                           # PFLC
    feedforward_gain_V_per_mps: 9.1       # K_v: about K_e r_g / r of the two motors
    output_scale_V: 6.0                   # C_v
    error_scale_mps: 0.1                  # E_v: e_v / E_v = 1 is "big"
    error_change_scale_mps: 0.06          # D_v: change of e_v per sample that is "big"
    integral_gain_V_per_m: 0.0            # enhanced: integral action, V per (m/s * s)
  angular:                          # PFAC
    feedforward_gain_V_per_radps: 2.4     # K_w: about b K_e r_g / r
    output_scale_V: 3.0                   # C_w
    error_scale_radps: 0.3                # E_w
    error_change_scale_radps: 0.4         # D_w
    integral_gain_V_per_rad: 0.0          # enhanced: integral action, V per (rad/s * s)
