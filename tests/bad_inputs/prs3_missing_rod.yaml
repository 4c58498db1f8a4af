model: prs3
units: {length: mm, angle: deg}
prs3:
  base_radius: 150
  platform_radius: 80
  rail_angle: 0
poses:
  - q: [100, 100, 100]
