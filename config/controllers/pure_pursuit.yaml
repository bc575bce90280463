# Baseline "pure_pursuit": a regulated pure pursuit in the manner of Nav2's
# RPP (lookahead = speed x lookahead_time within [min, max], speed cut below
# regulated_min_radius_m) over the same PI wheel loops as "kanayama". Its
# speed is the reference's plus along_track_gain_per_s times the
# along-track error, so it keeps to a timed reference.
extends: paper.yaml
description: regulated pure pursuit over PI wheel-velocity loops

odometry:
  integration: exact_arc

steering:
  algorithm: pure_pursuit
  pure_pursuit:
    lookahead_time_s: 1.0
    min_lookahead_m: 0.25
    max_lookahead_m: 0.9
    regulated_min_radius_m: 0.5
    along_track_gain_per_s: 1.5
    max_speed_mps: 1.2

velocity_loops:
  type: pi
  pi:
    proportional_gain_V_per_radps: 1.5
    integral_gain_V_per_rad: 15.0
    feedforward_gain_V_per_radps: 1.13
