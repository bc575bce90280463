# Written by `hfuzzy-nav tune --preset enhanced` (hfuzzy_nav/studies/tuning.py): the base preset with the best trial's values.
# Objective: mean over the scenarios x cases of max_position_error_m + 0.5 m x saturated_fraction (the share of control samples with a wheel command at the supply voltage),
# over scenarios s_curve, left_turn, circle x cases nominal, payload +50 kg, motors swapped.
# Best: trial 57 of 64, 0.00301277 (untuned 0.0133733); TPE seed 0, rounds of 8.
extends: ../../config/controllers/enhanced.yaml
description: enhanced tuned by hfuzzy-nav tune (seed 0, 64 trials, objective 0.00301
  against 0.01337 untuned)
steering:
  inputs:
    phi:
      scale: 0.7120854670465597
    d_e:
      scale: 0.5456391895443544
  outputs:
    v_d:
      scale: 1.505447758049196
    w_d:
      scale: 0.7122482784217217
  lookahead_m: 0.06539939818289714
velocity_loops:
  linear:
    feedforward_gain_V_per_mps: 7.668733803727789
    output_scale_V: 9.795724131197929
    error_scale_mps: 0.029258354977080417
    error_change_scale_mps: 0.17819703399878514
    integral_gain_V_per_m: 43.362591098226275
  angular:
    feedforward_gain_V_per_radps: 4.002265911297298
    output_scale_V: 3.66471737787754
    error_scale_radps: 0.09467143664055372
    error_change_scale_radps: 0.7574658157000704
    integral_gain_V_per_rad: 92.47336409779405
