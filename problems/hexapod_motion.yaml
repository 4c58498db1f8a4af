# A motion-simulator hexapod moving a 300 kg cabin through a timed manoeuvre: the inverse
# dynamics along the trajectory (casadi_pm/precision/dynamics.py; README "Dynamics along a
# timed trajectory"), on the geometry and load case of hexapod_payload.yaml.
#
# Trajectory: one period of a surge/heave/pitch manoeuvre (x, z, theta about y) in 1.5 s,
# written as 31 waypoints that are also the 31 samples (a waypoint every 0.05 s), so the
# finite differences in time see the smooth curve, not the corners of a piecewise-linear path.  Peak surge
# acceleration 100 (2 pi / 1.5)^2 = 1755 mm/s^2 (0.18 g), heave 1053 mm/s^2.
#
# Objective: as hexapod_payload.yaml (the largest |dX|, |dY|, |dZ| under the static payload),
# here over the 31 poses of the trajectory.  report.md's "Dynamics along the trajectory"
# gives per leg the worst static and the worst dynamic force with its time and pose.
name: hexapod_motion
model: hexapod
description: >-
  Semi-regular 6-6 motion-platform hexapod (base radius 800 mm) carrying a 300 kg cabin
  through a 1.5 s surge/heave/pitch manoeuvre; min-max deflection along the trajectory, the
  dynamic leg forces of the initial and final designs in report.md.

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
  trajectory:
    duration: 1.5      # s for the whole path: the 31 samples are 0.05 s apart, one per waypoint
    samples: 31
    points:            # mm: surge x = 100 sin(2 pi t / 1.5), heave z = 1100 + 60 (1 - cos(2 pi t / 1.5))
      - [0.0, 0, 1100.0]
      - [20.7912, 0, 1101.3111]
      - [40.6737, 0, 1105.1873]
      - [58.7785, 0, 1111.459]
      - [74.3145, 0, 1119.8522]
      - [86.6025, 0, 1130.0]
      - [95.1057, 0, 1141.459]
      - [99.4522, 0, 1153.7283]
      - [99.4522, 0, 1166.2717]
      - [95.1057, 0, 1178.541]
      - [86.6025, 0, 1190.0]
      - [74.3145, 0, 1200.1478]
      - [58.7785, 0, 1208.541]
      - [40.6737, 0, 1214.8127]
      - [20.7912, 0, 1218.6889]
      - [0.0, 0, 1220.0]
      - [-20.7912, 0, 1218.6889]
      - [-40.6737, 0, 1214.8127]
      - [-58.7785, 0, 1208.541]
      - [-74.3145, 0, 1200.1478]
      - [-86.6025, 0, 1190.0]
      - [-95.1057, 0, 1178.541]
      - [-99.4522, 0, 1166.2717]
      - [-99.4522, 0, 1153.7283]
      - [-95.1057, 0, 1141.459]
      - [-86.6025, 0, 1130.0]
      - [-74.3145, 0, 1119.8522]
      - [-58.7785, 0, 1111.459]
      - [-40.6737, 0, 1105.1873]
      - [-20.7912, 0, 1101.3111]
      - [0.0, 0, 1100.0]
    euler:             # deg (phi, psi, theta): pitch theta (about y, zyx) = 3 sin(2 pi t / 1.5)
      - [0, 0, 0.0]
      - [0, 0, 0.6237]
      - [0, 0, 1.2202]
      - [0, 0, 1.7634]
      - [0, 0, 2.2294]
      - [0, 0, 2.5981]
      - [0, 0, 2.8532]
      - [0, 0, 2.9836]
      - [0, 0, 2.9836]
      - [0, 0, 2.8532]
      - [0, 0, 2.5981]
      - [0, 0, 2.2294]
      - [0, 0, 1.7634]
      - [0, 0, 1.2202]
      - [0, 0, 0.6237]
      - [0, 0, 0.0]
      - [0, 0, -0.6237]
      - [0, 0, -1.2202]
      - [0, 0, -1.7634]
      - [0, 0, -2.2294]
      - [0, 0, -2.5981]
      - [0, 0, -2.8532]
      - [0, 0, -2.9836]
      - [0, 0, -2.9836]
      - [0, 0, -2.8532]
      - [0, 0, -2.5981]
      - [0, 0, -2.2294]
      - [0, 0, -1.7634]
      - [0, 0, -1.2202]
      - [0, 0, -0.6237]
      - [0, 0, 0.0]

# Legs: steel actuator rods, E = 210 GPa, a 120 mm^2 effective section (the rod and the
# screw in series, as one number); k_i = E A / L_i at each pose, ~2e7 N/m at 1.25 m.
# SI as written (Pa, m^2): E A = 25.2 kN is a force, L_i the leg length in mm.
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
  max_deflection: 0.05                 # mm per axis of P at every pose

solver:
  max_iter: 200
