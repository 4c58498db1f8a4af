# The tutorial's problem (docs/tutorial.md): a desktop positioning hexapod designed from
# scratch, written in millimetres and degrees.
#
# The machine: six UPS legs between a base of radius 120 mm and a platform whose radius is
# designed; the joints sit in pairs (the semi-regular 6-6 layout).  The task: hold a
# payload anywhere in a 40 x 40 x 20 mm block and turn it by up to 8 deg about each axis,
# as precisely as possible: the design minimises the largest |dX/dq|, |dY/dq|, |dZ/dq|
# over every pose, the mm of platform motion per mm of actuator error.
name: positioning_hexapod
model: hexapod
description: >-
  Desktop positioning hexapod in mm and deg: 3 design variables, min-max precision over
  63 poses (a 3 x 3 x 1 grid, 7 orientations of up to 8 deg) with strokes, joint cones
  and leg clearance.

units: {length: mm, angle: deg}

design:
  platform_radius:  {initial: 80, lower: 50, upper: 100}   # mm
  base_spacing:     {initial: 40, lower: 20, upper: 70}    # deg between the two joints of a base pair
  platform_spacing: {initial: 40, lower: 20, upper: 70}    # deg between the two joints of a platform pair

hexapod:
  leg_type: UPS
  layout:
    kind: semi_regular
    base_radius: 120
    platform_radius: platform_radius
    base_spacing: base_spacing
    platform_spacing: platform_spacing

platform:
  point: [0, 0, 0]     # P: the platform centre, where the precision is measured
  euler: zyx           # R = Rz(phi) Ry(theta) Rx(psi)

poses: []
workspace:
  grid: {x: [-20, 20, 3], y: [-20, 20, 3], z: [160, 160, 1]}
  orientations:        # [phi, psi, theta] in deg, each with every grid point
    - [0, 0, 0]
    - [8, 0, 0]
    - [-8, 0, 0]
    - [0, 8, 0]
    - [0, -8, 0]
    - [0, 0, 8]
    - [0, 0, -8]

constraints:
  stroke: [[120, 220], [120, 220], [120, 220], [120, 220], [120, 220], [120, 220]]   # mm
  joint_cones:         # the joints' rated bending angle, about their mounting normal
    base: {max_angle_deg: 40, axis: normal}
    platform: {max_angle_deg: 40, axis: normal}
  leg_clearance: {radius: 8, clearance: 2, pairs: all, smoothing: 0.2}   # 16 mm legs, 2 mm apart

accuracy:
  actuator_resolution: 0.001   # 1 um per actuator count
