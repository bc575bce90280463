# The distributions of `hfuzzy-nav bench control --monte-carlo N [--seed S]`:
# every draw is one plant (config/robot.yaml with the drawn values as plant
# overrides) and one scenario, and every controller runs the same draws. The
# controllers always read the nominal robot.yaml: what is drawn is a model
# mismatch they were not tuned for.
#
# One entry per drawn quantity; the key carries the unit (`_scale`: a
# dimensionless factor on the nominal robot.yaml value). Kinds:
#   {low, high}            uniform on [low, high] (low == high: fixed)
#   {mean, sd, low, high}  normal, truncated to [low, high] (sd 0: the mean)
#   {choices: [...]}       one of the list, each equally likely
#   a probability          a coin with that chance of heads
# hfuzzy_nav/studies/monte_carlo.py (MONTE_CARLO_SCHEMA) bounds every value.
# The draws come from numpy's default_rng(seed), one uniform per quantity per
# draw, so draw i is the same whatever N is.

# Which path each draw follows, each equally likely: the position-mode built-in
# scenarios (slalom, newer, is left out: the tuning keeps it held out).
# velocity_profile is left out: it feeds v and w straight to the velocity
# loops, so it has no steering to compare and its position metrics measure
# dead reckoning, not tracking. The list is explicit, not "every built-in": a
# new scenario file must not change what a seed draws. Editing the list moves
# only the scenarios (one uniform each per draw); the plants drawn stay the
# same unless a scenario brings plant overrides of its own.
scenario:
  choices: [circle, figure_eight, left_turn, s_curve, square]

# Extra point mass at the centre of mass: empty to a 60 kg load on the 120 kg
# base (the fixed matrix's +50 kg case sits inside).
payload_kg:
  low: 0.0
  high: 60.0

# Wheel-axle friction is the least known part of the plant (robot.yaml chose
# it, the paper gives none): half to twice the nominal, both kinds drawn apart.
viscous_friction_scale:
  low: 0.5
  high: 2.0
coulomb_friction_scale:
  low: 0.5
  high: 2.0

# Per-motor factors, drawn apart for the left and the right motor (after the
# swap below). R_a: copper's +0.39 %/K over a 50 K warm-up is +20 %, and brush
# contact varies; sd 10 %, cut at 3 sd.
armature_resistance_scale:
  mean: 1.0
  sd: 0.1
  low: 0.7
  high: 1.3
# K_e = K_t: datasheet tolerance of about +-10 % and a warm magnet loses a few
# per cent; sd 5 %, cut at 3 sd.
back_emf_constant_scale:
  mean: 1.0
  sd: 0.05
  low: 0.85
  high: 1.15

# Table 4's motors differ (R_a 0.476 against 0.233 ohm): which one is on which
# side is an assembly accident, and nothing says which way round it is.
motor_swap_probability: 0.5

# Encoder resolution, 0 = ideal; typical incremental encoders on the wheel
# shaft. The fixed matrix's 512 ticks is among them.
encoder_ticks_per_rev:
  choices: [0, 512, 1024, 2048, 4096]
# Gaussian noise on each reading, up to twice the fixed matrix's 1 mrad.
encoder_noise_std_rad:
  low: 0.0
  high: 0.002

# Ground slope up to 0.05 rad (about 3 degrees, an accessibility ramp is 5),
# pulling towards any world direction.
slope_rad:
  low: 0.0
  high: 0.05
slope_downhill_direction_rad:
  low: -3.141592653589793
  high: 3.141592653589793

# Amplitudes of the sinusoidal disturbance (h-bar) at robot.yaml's 0.5 Hz: a
# push of up to 20 N along the heading (about 0.17 m/s^2 on the base) and up
# to 5 N m of yaw torque.
disturbance_force_N:
  low: 0.0
  high: 20.0
disturbance_torque_Nm:
  low: 0.0
  high: 5.0

# Longitudinal wheel slip, per wheel: off. Declared so it can be turned on,
# but at 0: the encoders are on the wheels, so slip (a differential one above
# all) becomes a dead-reckoning drift no controller can see. With 2.3 % / 0.7 %
# kanayama's circle ends 0.29 m off instead of 0.008 m, and every controller
# alike: the draws would measure odometry, not control. The fixed matrix keeps
# its 8 % / 3 % case for that.
slip_ratio:
  low: 0.0
  high: 0.0
