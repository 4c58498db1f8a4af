model: delta
delta:
  base_radius: 0.2
  platform_radius: 0.05
  crank: 0.2
  rod: 0.5
  rod_spacing: 0.06
platform:
  point: [0, 0, 0]
poses:
  - q: [0.5, 0.5, 0.5]
constraints:
  stroke: [[-30, 90], [-30, 90], [-30, 90]]   # degrees written in a radian file
