# h811_m.yaml with every length multiplied by 1000 (millimetres); angles (spacings,
# orientations, cones) unchanged.  The two must give the same design, scaled
# (casadi_pm/design/scaling.py; tests/oracles/test_scaling.py).
name: h811_mm
model: hexapod
description: >-
  H-811-class hexapod in millimetres: 3 design variables, min-max precision over 189 poses
  with strokes, 45 deg joint cones and leg clearance.

design:
  platform_radius:  {initial: 50, lower: 35, upper: 60}
  base_spacing:     {initial: 0.7, lower: 0.4, upper: 1.2}    # rad
  platform_spacing: {initial: 0.7, lower: 0.4, upper: 1.2}    # rad

hexapod:
  leg_type: UPS
  layout:
    kind: semi_regular
    base_radius: 70
    platform_radius: platform_radius
    base_spacing: base_spacing
    platform_spacing: platform_spacing

platform:
  point: [0, 0, 0]
  euler: zyx

poses: []
workspace:
  grid: {x: [-17, 17, 3], y: [-17, 17, 3], z: [78.5, 91.5, 3]}
  orientations:
    - [0, 0, 0]
    - [0.1745, 0, 0]
    - [-0.1745, 0, 0]
    - [0, 0.1745, 0]
    - [0, -0.1745, 0]
    - [0, 0, 0.1745]
    - [0, 0, -0.1745]

constraints:
  stroke: [[60, 140], [60, 140], [60, 140], [60, 140], [60, 140], [60, 140]]
  interference: {d_min: 4}
  joint_cones:
    base: {max_angle_deg: 45, axis: normal}
    platform: {max_angle_deg: 45, axis: normal}
  leg_clearance: {radius: 4, clearance: 1, pairs: all, smoothing: 0.1}

accuracy:
  actuator_resolution: 1.0e-4   # 0.1 um per actuator count
