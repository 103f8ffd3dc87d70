# Child anthropometrics and body-segment parameters. SI units (m, kg, kg·m²).
# Read by the xacro macros (xacro.load_yaml) and by pedexo.child: one source of truth.

# Table 1 of the paper (census means, its reference [28]); mass [kg], height [m].
# Ages between the rows are interpolated linearly in age (pedexo.Child.from_age).
census:
  ages:    [6, 8, 11]            # [yr]
  mass:    [23.9, 31.6, 46.5]    # [kg]  Table 1 "Weight" 23.9 ± 5.2, 31.6 ± 9.3, 46.5 ± 20.5
  height:  [1.188, 1.321, 1.493] # [m]   Table 1 118.8 ± 6.2, 132.1 ± 8.7, 149.3 ± 11.2 cm
  mass_sd:   [5.2, 9.3, 20.5]    # [kg]
  height_sd: [0.062, 0.087, 0.112] # [m]
age_range: [6, 11]               # [yr] target population of the paper (Section 2.1)

# Winter, Biomechanics and Motor Control of Human Movement (4th ed., 2009), Table 4.1:
# segment mass / body mass, segment length / height, CoM / segment length from the proximal
# joint, radius of gyration about the CoM / segment length. The paper's reference [29].
# Reproduces Table 2 of the paper for the 8-year-old within 0.2 %.
segments:
  hat:                     # head, arms and trunk; proximal joint = hip
    mass_fraction: 0.678
    length_fraction: 0.470   # greater trochanter (0.530 H) to vertex (1.000 H)
    com_fraction: 0.626
    gyration_fraction: 0.496
  thigh:                   # hip to knee
    mass_fraction: 0.100
    length_fraction: 0.245   # greater trochanter (0.530 H) to femoral condyles (0.285 H)
    com_fraction: 0.433
    gyration_fraction: 0.323
  shank:                   # leg and foot, knee to floor (point foot at the sole)
    mass_fraction: 0.061     # leg 0.0465 + foot 0.0145
    length_fraction: 0.285   # femoral condyles height (0.285 H)
    com_fraction: 0.606
    gyration_fraction: 0.416

# Knee to ankle (lateral malleolus, 0.039 H): 0.285 - 0.039 (Winter). Checked against the
# exoskeleton shank subassembly's minimum length (Table 3).
knee_to_ankle_fraction: 0.246

# Hip width / height, derived from Table 3's anthropometric hip-width range 20.3-25.8 cm for the
# Table 1 heights 118.8-149.3 cm (20.3/118.8 = 0.1709, 25.8/149.3 = 0.1728).
hip_width_fraction: 0.172

# Plausibility limits for a measured child (beyond the target population, still a child).
measured_limits:
  height: [0.9, 1.8]   # [m]
  mass:   [12.0, 90.0] # [kg]
