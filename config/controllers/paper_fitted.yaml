# Preset "paper_fitted": written by `hfuzzy-nav bench calibrate --write-preset`
# (hfuzzy_nav/studies/calibration.py); do not edit by hand. The principled
# `paper` preset with three open choices fitted to Fig. 8 alone (S-curve:
# max position error 0.28 m, max orientation error <= 0.07 rad) on a fixed grid;
# the fit reached 0.264 m and 0.078 rad. Fig. 7 and Fig. 6 are predictions.
extends: paper.yaml
description: the paper's hierarchy with its S-curve calibrated to Fig. 8
steering:
  inputs:
    phi:
      terms:
        NB: [-3.1416, -0.9818, -0.6545]
        NM: [-0.9818, -0.6545, -0.3272]
        NS: [-0.6545, -0.3272, 0]
        ZE: [-0.3272, 0, 0.3272]
        PS: [0, 0.3272, 0.6545]
        PM: [0.3272, 0.6545, 0.9818]
        PB: [0.6545, 0.9818, 3.1416]
  outputs:
    v_d: {range: [0.0, 1.55]}                  # m/s
    w_d: {range: [-1.5, 1.5]}                 # rad/s
