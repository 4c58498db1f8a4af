extends: mirror_box.yaml
name: mirror_big
design:
  base_radius:      {initial: 153.5695, lower: 140, upper: 200}
  platform_radius:  {initial: 98.04553, lower: 80,  upper: 125}
  base_spacing:     {initial: 15,  lower: 15,  upper: 60}
  platform_spacing: {initial: 19.76758,  lower: 15,  upper: 60}
workspace:
  box: {x: [-10, 10], y: [-10, 10], z: [240, 260], phi: [-5, 5], psi: [-4, 4], theta: [-4, 4]}
