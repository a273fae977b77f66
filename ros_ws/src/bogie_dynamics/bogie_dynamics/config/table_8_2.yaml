# Table 8.2 of the thesis (after Zhai et al. 2001, with the Class 5M carriage and bogie).
# Vehicle masses and inertias: WHOLE bodies (the half-vehicle model takes half of each).
# Suspension and track values: per rail side (one primary spring per wheel, one secondary
# spring per bogie side, one rail seat per sleeper). Lengths: full distances.
vehicle:
  carriage_mass_kg: 40500.0              # loaded: 30 500 kg tare + 160 x 65.6 kg (rounded)
  carriage_pitch_inertia_kg_m2: 2.312e6
  bogie_mass_kg: 2000.0
  bogie_pitch_inertia_kg_m2: 2200.0
  wheelset_mass_kg: 1900.0
  primary_stiffness_n_m: 2.312e6
  primary_damping_n_s_m: 1.2e5
  secondary_stiffness_n_m: 8.0e5
  secondary_damping_n_s_m: 2.174e5
  bogie_centre_distance_m: 16.0
  wheelbase_m: 2.75
  wheel_radius_m: 0.46                   # not in Table 8.2; used for wheel flats only
track:
  rail_bending_stiffness_n_m2: 6.62e6
  rail_mass_kg_m: 60.64
  sleeper_mass_kg: 118.5
  sleeper_spacing_m: 0.545
  pad_stiffness_n_m: 1.2e8
  pad_damping_n_s_m: 7.5e4
  ballast:
    mass_kg: 739.0
    stiffness_n_m: 1.82e8
    damping_n_s_m: 5.88e4
  subgrade_stiffness_n_m: 1.47e8
  subgrade_damping_n_s_m: 3.115e4
  shear_stiffness_n_m: 7.84e7
  shear_damping_n_s_m: 8.0e4
contact:
  law: hertz
  hertz_coefficient_n_m1_5: 87.0e9
solver:
  time_step_s: 1.0e-4
  modes: 186                            # 3 per sleeper bay: sleeper passing and P1 converged (README, validation)
  static_correction: true               # the modes left out as a static correction (mode acceleration)
  sleepers: 62                          # even: the wheels sit mid-bay as on any even window; 34.3 m (README)
  newton_tolerance_m: 1.0e-12
  newton_max_iterations: 50
gravity_m_s2: 9.81
