# Preset "paper": the hierarchy as published (Fig. 2), with every value the
# paper leaves open chosen by a stated principle, without looking at the
# paper's result figures (README: "What the paper leaves open"). The paper
# gives the rule tables (config/rules/paper_rules.yaml) but not the
# membership functions' vertices, the output ranges, K_i, C_i, Ts or the
# input scaling. The principles use the robot (config/robot.yaml: half track
# b = 0.265 m, motors, 24 V) and the fastest reference of the position-mode
# runs: Fig. 7's 0.8 m/s, through the 0.3 m corner this project chose for
# it (the paper prints no radius): 2.67 rad/s. Ts (10 ms) and the r
# vertices are conventions. paper_fitted.yaml is the calibration to Fig. 8.
# Angles in rad: pi/6 = 0.5236, pi/3 = 1.0472, pi/2 = 1.5708, pi = 3.1416.
description: the hierarchical fuzzy controller as published
sample_time_s: 0.01                 # Ts of odometry, FS, PFLC and PFAC
rules_file: rules/paper_rules.yaml  # relative to config/

odometry:
  integration: euler                # eq 23 as printed

steering:                           # FS, Table 2
  inference: min
  inputs:
    d_e:                            # m; vertices every b (the half track): one b is small, three big
      universe: [0.0, 5.0]
      terms:
        ZE: [0.0, 0.0, 0.265]
        PS: [0.0, 0.265, 0.53]
        PM: [0.265, 0.53, 0.795]
        PB: [0.53, 0.795, 5.0]
    phi:                            # rad, positive: reference to the left; the front half-plane in
      universe: [-3.1416, 3.1416]   # equal pi/6 steps, beside and behind are NB/PB (Table 2: v_d ZE)
      terms:
        NB: [-3.1416, -1.5708, -1.0472]
        NM: [-1.5708, -1.0472, -0.5236]
        NS: [-1.0472, -0.5236, 0.0]
        ZE: [-0.5236, 0.0, 0.5236]
        PS: [0.0, 0.5236, 1.0472]
        PM: [0.5236, 1.0472, 1.5708]
        PB: [1.0472, 1.5708, 3.1416]
  outputs:                          # equally spaced centres over the range; PM = the fastest reference
    v_d: {terms: [ZE, PS, PM, PB], range: [0.0, 1.2]}                 # m/s: PM 0.8 (Fig. 7)
    w_d: {terms: [NB, NM, NS, ZE, PS, PM, PB], range: [-4.0, 4.0]}    # rad/s: PM 2.67 (the 0.3 m corner)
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
  # K: the motors' steady state (mean K_e r_g / r of the two motors; b times it).
  # E: an eighth of the fastest reference (0.8 m/s, 2.67 rad/s) is a big error.
  # C: the headroom the feed-forward leaves at the fastest reference,
  #    24 - (9.07 * 0.8 + 2.40 * 2.67) = 10.3 V, two thirds to v, one third to w.
  # D: one sample of full correction (g C, g the model's velocity change per
  #    volt in one 10 ms sample from rest: 0.0041 m/s, 0.041 rad/s) is half of D.
  linear:                           # PFLC
    feedforward_gain_V_per_mps: 9.07      # K_v
    output_scale_V: 6.89                  # C_v
    error_scale_mps: 0.1                  # E_v: e_v / E_v = 1 is "big"
    error_change_scale_mps: 0.0566        # D_v: change of e_v per sample that is "big"
    integral_gain_V_per_m: 0.0            # enhanced: integral action, V per (m/s * s)
  angular:                          # PFAC
    feedforward_gain_V_per_radps: 2.40    # K_w
    output_scale_V: 3.44                  # C_w
    error_scale_radps: 0.333              # E_w
    error_change_scale_radps: 0.285       # D_w
    integral_gain_V_per_rad: 0.0          # enhanced: integral action, V per (rad/s * s)
