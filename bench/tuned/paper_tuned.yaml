# Written by `hfuzzy-nav tune --preset paper` (hfuzzy_nav/studies/tuning.py): the base preset with the best trial's values.
# Objective: mean over the scenarios x cases of max_position_error_m + 0.5 m x saturated_fraction (the share of control samples with a wheel command at the supply voltage),
# over scenarios s_curve, left_turn, circle x cases nominal, payload +50 kg, motors swapped.
# Best: trial 45 of 64, 0.0917221 (untuned 0.393643); TPE seed 0, rounds of 8.
extends: ../../config/controllers/paper.yaml
description: paper tuned by hfuzzy-nav tune (seed 0, 64 trials, objective 0.09172
  against 0.39364 untuned)
steering:
  inputs:
    phi:
      scale: 1.166167502031488
    d_e:
      scale: 0.6248666114479876
  outputs:
    v_d:
      scale: 1.8468943760686873
    w_d:
      scale: 1.1835035942697698
  lookahead_m: 0.07562432891449647
velocity_loops:
  linear:
    feedforward_gain_V_per_mps: 11.366636472131935
    output_scale_V: 6.151807742741496
    error_scale_mps: 0.04428940368035548
    error_change_scale_mps: 0.1834996729953291
    integral_gain_V_per_m: 78.71803444934676
  angular:
    feedforward_gain_V_per_radps: 4.410304734107088
    output_scale_V: 4.376171246429004
    error_scale_radps: 0.0932175081314849
    error_change_scale_radps: 0.13195190372107113
    integral_gain_V_per_rad: 28.091482134808466
