# The hexapod of hexapod_workspace.yaml designed for a continuous workspace: every pose of a
# box, not the points of a grid; written in millimetres and degrees.
#
# The workspace is a box of platform poses: x, y +-200 mm, z 1000..1300 mm, and +-3 deg
# about each Euler axis at once (phi, psi, theta; zyx).  casadi_pm designs it by
# semi-infinite exchange (casadi_pm/design/box_exchange.py): the NLP on a pose set that
# starts as the box's centre and 64 corners and grows by the poses of the box that beat
# its objective or violate a constraint (found each round by 1024 Sobol samples and local
# maximisation from the worst of them), until none is found; then the final design is
# certified over the whole box by interval branch and bound (casadi_pm/certify): a
# rigorous bound of the objective and proofs of the strokes, the joint cones and the
# regularity of dq/dx everywhere in the box.  report.md's "Continuous workspace" says how
# both went.
name: hexapod_region
model: hexapod
description: >-
  Semi-regular 6-6 hexapod in mm and deg, 3 design variables, min-max precision over a
  continuous 6-D box of poses (+-200 mm, 300 mm of height, +-3 deg about every axis) with
  strokes, interference, joint cones and leg clearance; certified over the box.

units: {length: mm, angle: deg}

design:
  platform_radius:  {initial: 600, lower: 300, upper: 800}
  base_spacing:     {initial: 34.4, lower: 8.6, upper: 103}   # deg between the two joints of a base pair
  platform_spacing: {initial: 34.4, lower: 8.6, upper: 103}   # deg between the two joints of a platform pair

hexapod:
  leg_type: UPS
  layout:
    kind: semi_regular
    base_radius: 1000
    platform_radius: platform_radius
    base_spacing: base_spacing
    platform_spacing: platform_spacing

platform:
  point: [0, 0, 0]     # P: the platform centre
  euler: zyx

poses: []
workspace:
  box: {x: [-200, 200], y: [-200, 200], z: [1000, 1300], phi: [-3, 3], psi: [-3, 3], theta: [-3, 3]}
  # the defaults, written out: Sobol samples per round, the exchange's relative tolerance,
  # its round limit, and the certificate's budget (0 s: no certificate)
  box_search: {samples: 1024, rtol: 0.001, max_rounds: 12, certify_seconds: 60, certify_boxes: 200000}

constraints:
  stroke: [[900, 1900], [900, 1900], [900, 1900], [900, 1900], [900, 1900], [900, 1900]]
  interference: {d_min: 50}
  # cones of 43 deg (hexapod_workspace.yaml has 40 deg for its orientation-free grid): the
  # +-3 deg turns bend the corner joints further
  joint_cones:
    base: {max_angle_deg: 43, axis: normal}
    platform: {max_angle_deg: 43, axis: normal}
  leg_clearance: {radius: 25, clearance: 10, pairs: all, smoothing: 1}

accuracy:
  actuator_resolution: 0.01   # 10 um per actuator count
