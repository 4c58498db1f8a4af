model: hexapod
hexapod:
  layout: {kind: semi_regular, base_radius: 1, platform_radius: 0.5, base_spacing: 0.3, platform_spacing: 0.3}
poses:
  - q: [1.2, 1.2, 1.2, 1.2, 1.2, 1.2]
stiffness:
  leg: {k: 2.0e7}
payload:
  mass: 100
  inertia: [[1, 0.1, 0], [0.2, 1, 0], [0, 0, 1]]
