# The issue-22 trial's synchrotron mirror hexapod (a new user's own problem): a ~250 mm platform,
# fine positioning over a few mm and a few degrees, strokes 255 .. 285 mm (absolute leg lengths).
name: mirror_box
model: hexapod
description: >-
  Synchrotron mirror positioning hexapod, mm/deg, continuous box workspace.
units: {length: mm, angle: deg}

design:
  base_radius:      {initial: 170, lower: 140, upper: 200}
  platform_radius:  {initial: 110, lower: 80,  upper: 125}
  base_spacing:     {initial: 30,  lower: 15,  upper: 60}
  platform_spacing: {initial: 30,  lower: 15,  upper: 60}

hexapod:
  leg_type: UPS
  layout:
    kind: semi_regular
    base_radius: base_radius
    platform_radius: platform_radius
    base_spacing: base_spacing
    platform_spacing: platform_spacing

platform:
  point: [0, 0, 0]
  euler: zyx

poses: []
workspace:
  box: {x: [-5, 5], y: [-5, 5], z: [245, 255], phi: [-3, 3], psi: [-2, 2], theta: [-2, 2]}

constraints:
  stroke: [[255, 285], [255, 285], [255, 285], [255, 285], [255, 285], [255, 285]]
  joint_cones:
    base: {max_angle_deg: 30, axis: normal}
    platform: {max_angle_deg: 30, axis: normal}
  leg_clearance: {radius: 15, clearance: 3, pairs: all}

accuracy:
  actuator_resolution: 0.0005
