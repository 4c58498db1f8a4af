# An H-811-class positioning hexapod (the PI H-811: base ~140 mm, platform ~100 mm across,
# travel +-17 mm in x and y, a few mm in z, +-10 deg), written in metres.  h811_mm.yaml is
# this file with every length multiplied by 1000: the two must give the same design, scaled
# (casadi_pm/design/scaling.py; tests/oracles/test_scaling.py).
#
# Semi-regular 6-6 layout: base joints in pairs about 0/120/240 deg on a circle of radius
# 0.07 m, platform joints in pairs about 60/180/300 deg on a circle of radius
# platform_radius.  Workspace: a 3 x 3 x 3 grid of platform positions times 7 orientations
# (zero, +-10 deg about each axis): 189 poses, each solved by inverse kinematics.
name: h811_m
model: hexapod
description: >-
  H-811-class hexapod in metres: 3 design variables, min-max precision over 189 poses with
  strokes, 45 deg joint cones and leg clearance.

design:
  platform_radius:  {initial: 0.05, lower: 0.035, upper: 0.06}
  base_spacing:     {initial: 0.7, lower: 0.4, upper: 1.2}    # rad between the two joints of a base pair
  platform_spacing: {initial: 0.7, lower: 0.4, upper: 1.2}    # rad between the two joints of a platform pair

hexapod:
  leg_type: UPS
  layout:
    kind: semi_regular
    base_radius: 0.07
    platform_radius: platform_radius
    base_spacing: base_spacing
    platform_spacing: platform_spacing

platform:
  point: [0, 0, 0]
  euler: zyx

poses: []
workspace:
  grid: {x: [-0.017, 0.017, 3], y: [-0.017, 0.017, 3], z: [0.0785, 0.0915, 3]}
  orientations:
    - [0, 0, 0]
    - [0.1745, 0, 0]
    - [-0.1745, 0, 0]
    - [0, 0.1745, 0]
    - [0, -0.1745, 0]
    - [0, 0, 0.1745]
    - [0, 0, -0.1745]

constraints:
  stroke: [[0.06, 0.14], [0.06, 0.14], [0.06, 0.14], [0.06, 0.14], [0.06, 0.14], [0.06, 0.14]]
  interference: {d_min: 0.004}
  joint_cones:
    base: {max_angle_deg: 45, axis: normal}
    platform: {max_angle_deg: 45, axis: normal}
  # leg bodies: capsules of 4 mm radius kept 1 mm apart; smoothing 0.1 mm
  leg_clearance: {radius: 0.004, clearance: 0.001, pairs: all, smoothing: 0.0001}

accuracy:
  actuator_resolution: 1.0e-7   # 0.1 um per actuator count
