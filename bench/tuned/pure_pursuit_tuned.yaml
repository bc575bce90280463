# Written by `hfuzzy-nav tune --preset pure_pursuit` (hfuzzy_nav/studies/tuning.py): the base preset with the best trial's values.
# Objective: mean over the scenarios x cases of max_position_error_m + 0.5 m x saturated_fraction (the share of control samples with a wheel command at the supply voltage),
# over scenarios s_curve, left_turn, circle x cases nominal, payload +50 kg, motors swapped.
# Best: trial 31 of 64, 0.00582353 (untuned 0.0780459); TPE seed 0, rounds of 8.
extends: ../../config/controllers/pure_pursuit.yaml
description: pure_pursuit tuned by hfuzzy-nav tune (seed 0, 64 trials, objective 0.00582
  against 0.07805 untuned)
steering:
  pure_pursuit:
    lookahead_time_s: 0.21779010133462123
    min_lookahead_m: 0.10279518120215811
    max_lookahead_m: 2.973691816425548
    regulated_min_radius_m: 0.0834948087862213
    along_track_gain_per_s: 1.558644826791113
velocity_loops:
  pi:
    proportional_gain_V_per_radps: 2.154105773880041
    integral_gain_V_per_rad: 89.55957253382645
    feedforward_gain_V_per_radps: 0.9789274328162448
