# Preset "enhanced": the paper's hierarchy and rule tables, plus additions
# that beat it on the same plant. Each addition is switchable here or with
# `--set KEY=VALUE`; everything not named is inherited from paper.yaml.
extends: paper.yaml
description: the paper's hierarchy with reference feed-forward, look-ahead and integral action

odometry:
  integration: exact_arc            # arc per interval instead of eq 23's Euler step

steering:
  lookahead_m: 0.2                  # bearing stays defined on the reference
  feedforward: true                 # (v_r, w_r) added; the FS corrects the error only

velocity_loops:
  linear:
    integral_gain_V_per_m: 60.0     # removes the steady error that K_v leaves (friction, motor mismatch)
  angular:
    integral_gain_V_per_rad: 20.0
