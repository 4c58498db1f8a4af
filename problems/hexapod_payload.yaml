# A motion-platform-sized hexapod designed for precision under load: the platform point's
# deflection under a 300 kg payload, with the legs' axial stiffness from their material and
# section (casadi_pm/precision/stiffness.py; README "Precision under load").
#
# Geometry (model: hexapod, in millimetres): the semi-regular 6-6 layout, base joints in
# pairs about 0/120/240 deg on a circle of 800 mm, platform joints in pairs about
# 60/180/300 deg on a circle of platform_radius (design variable), UPS legs whose length
# is the actuator value.  Workspace: a 3 x 3 x 3 grid of positions (+-100 mm, heave
# 1000-1200 mm) times five orientations (level, +-5 deg roll and pitch): 135 poses.
#
# Objective (kind: compliance): the largest |dX|, |dY|, |dZ| of the platform point P under
# gravity on the payload, over every pose, minimised by the epigraph like the precision
# objective.  The static leg forces under the payload are bounded (max_leg_force: just above
# the start's worst, 875.6 N, so that it binds the optimum), the deflection per axis as well
# (max_deflection: a guard, the start's worst is 0.034 mm).  The first natural frequency of the
# payload on the legs is kept at 25 Hz or more at every pose (min_frequency;
# casadi_pm/precision/frequency.py): the start's lowest is 26.9 Hz, and the compliance optimum
# without it drops to 22.9 Hz (stiffer vertically, softer sideways), so it binds.
name: hexapod_payload
model: hexapod
description: >-
  Semi-regular 6-6 motion-platform hexapod (base radius 800 mm) carrying a 300 kg payload;
  leg stiffness E A / L; min-max deflection over a 135-pose workspace with strokes, a
  leg-force limit and a first natural frequency of at least 25 Hz.

units: {length: mm, angle: deg}

design:
  platform_radius: {initial: 500, lower: 300, upper: 700}    # mm
  base_spacing:    {initial: 20, lower: 8, upper: 60}        # deg between the two joints of a base pair
  platform_spacing: {initial: 20, lower: 8, upper: 60}       # deg between the two joints of a platform pair

hexapod:
  leg_type: UPS
  layout:
    kind: semi_regular
    base_radius: 800
    platform_radius: platform_radius
    base_spacing: base_spacing
    platform_spacing: platform_spacing

platform:
  point: [0, 0, 0]     # P: the platform centre (the deflection is P's)
  euler: zyx

poses: []
workspace:
  grid: {x: [-100, 100, 3], y: [-100, 100, 3], z: [1000, 1200, 3]}
  orientations: [[0, 0, 0], [0, 5, 0], [0, -5, 0], [0, 0, 5], [0, 0, -5]]   # (phi, psi, theta) deg

# Legs: steel actuator rods, E = 210 GPa, a 120 mm^2 effective section (the rod and the
# screw in series, as one number); k_i = E A / L_i at each pose, ~2e7 N/m at 1.25 m.
# SI as written (Pa, m^2): E A = 25.2 MN is a force, L_i the leg length in mm.
stiffness:
  leg: {E: 210.0e9, area: 1.2e-4}

# The payload: 300 kg (a cabin), its centre of mass 300 mm above the platform point,
# inertia about it in kg m^2 (SI), gravity along -z of the base (the default).
payload:
  mass: 300
  center_of_mass: [0, 0, 300]          # mm, platform frame
  inertia: [60, 60, 90, 0, 0, 0]       # kg m^2: Ixx, Iyy, Izz, Ixy, Ixz, Iyz about the CoM

objective: {kind: compliance}          # rows X, Y, Z of the deflection (mm)

constraints:
  stroke: [[950, 1650], [950, 1650], [950, 1650], [950, 1650], [950, 1650], [950, 1650]]   # mm
  max_leg_force: 878                   # N, every leg at every pose (static, under the payload)
  max_deflection: 0.05                 # mm per axis of P at every pose
  min_frequency: 25                    # Hz, the first natural frequency at every pose

solver:
  max_iter: 200
