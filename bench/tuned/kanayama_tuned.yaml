# Written by `hfuzzy-nav tune --preset kanayama` (hfuzzy_nav/studies/tuning.py): the base preset with the best trial's values.
# Objective: mean over the scenarios x cases of max_position_error_m + 0.5 m x saturated_fraction (the share of control samples with a wheel command at the supply voltage),
# over scenarios s_curve, left_turn, circle x cases nominal, payload +50 kg, motors swapped.
# Best: trial 60 of 64, 0.00535649 (untuned 0.0140021); TPE seed 0, rounds of 8.
extends: ../../config/controllers/kanayama.yaml
description: kanayama tuned by hfuzzy-nav tune (seed 0, 64 trials, objective 0.00536
  against 0.01400 untuned)
steering:
  kanayama:
    k_x_per_s: 1.2361797930724985
    k_y_per_m2: 0.6007064339482514
    k_theta_per_m: 4.038096876041795
velocity_loops:
  pi:
    proportional_gain_V_per_radps: 1.526897702563059
    integral_gain_V_per_rad: 95.35363165974742
    feedforward_gain_V_per_radps: 0.7836577034686165
