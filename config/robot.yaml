# The robot of the paper's Tables 3 and 4, and what the simulated plant adds.
# SI units; names carry them. The controller reads the geometry and the supply
# from here too, so there is one place per fact. Scenarios override keys with
# `plant: {...}`, the command line with `--set plant.KEY=VALUE`.

# Geometry (Table 3)
wheel_radius_m: 0.125             # r
half_track_m: 0.265               # b: half the distance between the driving wheels
com_offset_m: 0.1                 # d: axle midpoint to centre of mass, along the heading

# Masses and inertias (Table 3)
body_mass_kg: 110.0               # m_c
wheel_mass_kg: 5.0                # m_w: one driving wheel with its motor
body_inertia_kgm2: 1.057          # I_c: about the vertical axis through the centre of mass
wheel_axle_inertia_kgm2: 0.004    # I_w: wheel about its axle
wheel_diameter_inertia_kgm2: 0.002  # I_m: wheel about a diameter
payload_kg: 0.0                   # extra point mass at the centre of mass

# Motors (Table 4; the table's "inductance, ohm" header is a typo for resistance)
gear_ratio: 21.0                  # r_g, wheel : rotor
left_motor:
  armature_resistance_ohm: 0.476
  armature_inductance_H: 0.000232
  back_emf_constant_Vs_per_rad: 0.057   # K_e = K_t in SI units
right_motor:
  armature_resistance_ohm: 0.233
  armature_inductance_H: 0.000230
  back_emf_constant_Vs_per_rad: 0.051
supply_voltage_V: 24.0            # not in the paper: a typical 24 V battery; voltages saturate at +-this

# Friction at each wheel axle (not in the paper; chosen, see README)
viscous_friction_Nms_per_rad: 0.05
coulomb_friction_Nm: 0.75         # about 1 % rolling resistance of 120 kg on 0.125 m wheels
coulomb_smoothing_radps: 0.1      # tanh(speed / this) instead of sign(speed): no chatter at rest

# Force-balance convention for Bbar: physical = (1/r)[[1,1],[-b,b]];
# paper_printed = the paper's eq 15, twice that.
bbar_convention: physical

# Bounded disturbance (h-bar): sinusoids, force along the heading and yaw torque
disturbance_force_N: 0.0
disturbance_torque_Nm: 0.0
disturbance_frequency_hz: 0.5

# A plane slope: gravity pulls towards the world-frame direction given
slope_rad: 0.0
slope_downhill_direction_rad: 0.0

# Encoders: 0 ticks = ideal; noise is Gaussian on each reading of the angle
encoder_ticks_per_rev: 0
encoder_noise_std_rad: 0.0

# Longitudinal wheel slip: the wheel turns 1/(1-s) times what the ground speed needs
left_slip_ratio: 0.0
right_slip_ratio: 0.0

plant_step_s: 0.0025              # integration step; test_plant_accuracy pins its error against Radau
random_seed: 1
