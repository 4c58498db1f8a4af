model: rus_hexapod
units: {length: mm, angle: deg}
rus_hexapod:
  base_radius: 150
  platform_radius: 100
  crank: 40
  base_half_angle: 12
  platform_half_angle: 35
poses:
  - q: [0, 0, 0, 0, 0, 0]
