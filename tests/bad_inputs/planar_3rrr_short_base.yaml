model: planar_3rrr
planar_3rrr:
  base: [[0, 0], [1, 0]]
  platform: [[0, 0], [0.2, 0], [0.1, 0.2]]
  proximal: 0.5
  distal: 0.5
poses:
  - q: [0.5, 2.0, 3.5]
