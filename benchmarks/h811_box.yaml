# Issue 22's H-811-class 6-D region as a continuous box: tests/problems/h811_mm.yaml (mm)
# with its workspace grid replaced by x, y +-17 mm, z 78.5..91.5 mm and +-10 deg about every
# axis, and the joint cones widened from 45 to 50 deg: at 45 deg the cone check before the
# solve says no design of the design box keeps every joint in its cone over that region
# (design/cone_reach.py). Strokes, interference rule and leg clearance as in h811_mm.yaml.
# Used by benchmarks/box_targets.py.
extends: ../tests/problems/h811_mm.yaml
name: h811_box
units: {length: mm, angle: deg}
design:
  platform_radius:  {initial: 50, lower: 35, upper: 60}
  base_spacing:     {initial: 40, lower: 23, upper: 69}    # deg (0.7, 0.4, 1.2 rad as in h811_mm)
  platform_spacing: {initial: 40, lower: 23, upper: 69}    # deg
workspace:
  box: {x: [-17, 17], y: [-17, 17], z: [78.5, 91.5], phi: [-10, 10], psi: [-10, 10], theta: [-10, 10]}
constraints:
  stroke: [[60, 140], [60, 140], [60, 140], [60, 140], [60, 140], [60, 140]]
  interference: {d_min: 4}
  joint_cones:
    base: {max_angle_deg: 50, axis: normal}
    platform: {max_angle_deg: 50, axis: normal}
  leg_clearance: {radius: 4, clearance: 1, pairs: all, smoothing: 0.1}
