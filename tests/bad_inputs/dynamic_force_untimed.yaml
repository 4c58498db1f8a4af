model: hexapod
hexapod:
  layout: {kind: semi_regular, base_radius: 1, platform_radius: 0.5, base_spacing: 0.3, platform_spacing: 0.3}
poses:
  - q: [1.2, 1.2, 1.2, 1.2, 1.2, 1.2]
payload: {mass: 100}
objective: {kind: dynamic_force}
