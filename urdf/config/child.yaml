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

# Out-of-plane inertias (the URDF's ixx and izz; the planar model uses iyy only). Winter's
# radius of gyration above is the sagittal one and sets iyy, the inertia about the medio-lateral
# axis. The other two come from de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment
# inertia parameters", J. Biomech. 29(9):1223-1230, Table 4: radii of gyration about the
# sagittal, transverse and longitudinal axes / segment length, young adult females and males
# (values as transcribed in the Visual3D wiki and in R. Gurchiek's deleva.m lookup table; no
# comparable three-axis data for children). The two transverse radii differ by at most 7 % and
# the literature reads those two columns both ways, so the URDF takes each segment as a body of
# revolution about its long axis: ixx = iyy, and izz = iyy * k with
# k = mean over both sexes of r_lon^2 / ((r_sag^2 + r_trv^2) / 2):
# k = 0.262 (HAT, from the trunk; the arms and head are not included), 0.200 (thigh),
# 0.143 (shank, the foot is not included).
de_leva_gyration:        # [sagittal, transverse, longitudinal]
  hat:                   # trunk, suprasternale to mid-hip joint centre
    female: [0.357, 0.339, 0.171]
    male:   [0.372, 0.347, 0.191]
  thigh:                 # hip joint centre to knee joint centre
    female: [0.369, 0.364, 0.162]
    male:   [0.329, 0.329, 0.149]
  shank:                 # knee joint centre to lateral malleolus
    female: [0.271, 0.267, 0.093]
    male:   [0.255, 0.249, 0.103]

# The point foot at the shank tip (the contact point of the planar model), as a link that every
# URDF consumer takes as a physical body: an empty link gets a default 1 kg (and 1 kg·m²) in
# pybullet and urchin. Its mass is taken out of the shank link, so the shank + foot body that
# Pinocchio merges is Winter's shank to rounding (1e-16: the dynamics do not change). Its
# inertia is that of a solid sphere of the contact radius, 4e-11 kg·m²; MuJoCo rejects a body
# inertia below 1e-15 kg·m², so the foot cannot be made much lighter. The contact sphere (the
# collision geometry of simulators) is centred on the foot point, the same point the model pins
# to the ground: a point-like contact needs a small radius. Rolling on flat ground, the sphere's centre moves
# r * (stance shank rotation) per step instead of staying put: 0.74 rad in the 8-year-old's
# default gait, so 0.74 mm per step with r = 1 mm (0.16 % of its 0.47 m step), and it rides
# r = 1 mm above the ground (put the ground at z = -r to match the pinned model). MuJoCo and
# Bullet compute sphere-plane contacts analytically, so a larger sphere buys no robustness; 1 mm
# spheres are what the MuJoCo check of the walk used (29 steps and more, dt = 0.1 ms).
foot:
  mass: 1.0e-4           # [kg] 3e-6 of the body mass
  contact_radius: 0.001  # [m]

# The rocker foot (xacro foot:=rocker): the sole as a circular arc fixed to the shank that rolls
# on the ground, the model's stand-in for the child's ankle and foot: their "roll-over shape", the
# effective rocker the ankle-foot system conforms to from heel contact to opposite heel contact
# (the centre of pressure in shank coordinates; Hansen, Childress & Knox, Clin. Biomech.
# 19:407-414, 2004).
# Radius 0.18 H. Children's ankle-foot roll-over shapes have a radius of about 22 % of stature
# (Hansen & Meier, "Roll-over shapes of the ankle-foot and knee-ankle-foot systems of able-bodied
# children", Clin. Biomech. 25(3):248-255, 2010: weighted mean of the medians of 153 children
# aged 3-17, with no change between age groups); unimpaired adults' 20.0 % (SD 7 %) of body
# height, men's 18.5 % ("A study of the rollover shape in unimpaired persons", J. Prosthet.
# Orthot., July 2013). pedexo takes 0.18 H, within one SD of both, where its sweep
# (docs/rocker_geometry.txt) meets the device mode's targets at ages 6, 8 and 11 with the contact
# held on the sole (below) and no moment bound active: 0.20 H leaves the 8-year-old's stance knee
# 5.1 deg RMS from Schwartz's, 0.22 H puts every joint on its moment bound, and 0.159 H meets the
# targets only with the stance knee on its 1.45x bound. (Before the sole was enforced 0.20 H
# fitted best: its contact rolled to 0.92 foot lengths in front of the ankle, past the toe.
# Earlier pedexo used 0.3 leg lengths = 0.159 H, the radius that minimizes a rolling-foot
# walker's step-to-step transition work: Adamczyk, Collins & Kuo, J. Exp. Biol. 209:3953-3963,
# 2006; its stance knee stays 9 deg RMS straighter than Schwartz's.)
# Offset: the arc's centre lies 0.1 foot lengths in front of the shank axis. The centre of
# pressure runs from the heel, behind the ankle, to the forefoot, well in front of it, so a
# roll-over shape lies mostly in front of the ankle; the fraction is pedexo's, from the same sweep
# (0.10-0.15 foot lengths are alike; 0, the arc under the shank axis, keeps the stance knee near
# straight, and the knee moment then limits the tracking).
# Foot length 0.152 H and breadth 0.055 H: Winter (2009), Fig. 4.1 (the offset's unit, and the
# sole's heel-to-toe extent).
# The sole, heel to toe, about the shank axis (the ankle): the ankle joint centre lies 4.88 cm in
# front of the posterior heel (the calcaneus frame's origin) in the lower-limb model of Delp et
# al. (IEEE Trans. Biomed. Eng. 37(8):757-767, 1990; OpenSim's gait2392: the subtalar joint at
# (-0.04877, -0.04195, 0.00792) m in the talus frame, for an adult 1.8 m tall), 0.18 of Winter's
# foot length at that height (0.152 x 1.8 m = 27.4 cm); the toe is the rest, 0.82 foot lengths in
# front. The rocker's contact point must stay on this sole (the optimizer's sole_contact rows and
# the simulations' off_sole check): past the toe a real foot pivots about the toe (the heel rises),
# behind the heel about the heel. The sole is the foot link's visual box named <side>_sole.
rocker:
  radius_fraction: 0.18       # of the height
  offset_fraction: 0.10       # of the foot length, forward (+x of the shank)
  foot_length_fraction: 0.152 # of the height
  width_fraction: 0.055       # of the height
  heel_fraction: 0.18         # of the foot length, behind the shank axis
  toe_fraction: 0.82          # of the foot length, in front of the shank axis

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
