# The 6-RUS rotary hexapod of problems/rus_hexapod.yaml (model: rus_hexapod,
# casadi_pm/spec/rus_hexapod.py) designed for precision over a workspace of platform poses
# instead of crank angles: the poses stay where the designer wants them while the design
# moves (a crank-angle problem's platform poses move with the design).
#
# Mechanism: as in problems/rus_hexapod.yaml (six base motors in pairs about 0, 120 and
# 240 deg, cranks of 40 mm, rods to spherical joints on the platform in pairs about 60,
# 180 and 300 deg).  Each pose is solved by inverse kinematics (Newton on the five DH
# loops and the pose) from the closed form of casadi_pm/model/rus_ik.py: per leg
# a cos q + b sin q = c for the crank angle on the home configuration's branch (cranks
# horizontal at q = 0, the rods rising from the crank tips to the platform above them),
# then the universal and spherical joint angles from the geometry.
#
# Design: base radius, platform radius and rod length (the crank and the joint pairs'
# half-angles fixed).  Workspace: a 3 x 3 x 2 grid of points (x, y +-10 mm, z 185 and 200 mm)
# times two orientations (level, and turned by 3 deg about each axis): 36 poses, solved
# together in one NLP (about 10 s).
# Objective: the largest |dX/dq_k|, |dY/dq_k|, |dZ/dq_k| (mm/rad) over the poses.  The start
# is rough (1716 mm/rad at its worst pose, near a singularity at a corner of the grid); the
# objective falls with a smaller base (it ends on its lower bound, which stands for the
# motors' room the objective does not see) while the platform radius and the rod end inside
# their bounds.  The stroke keeps every crank within +-60 deg of horizontal.
name: rus_hexapod_workspace
model: rus_hexapod
description: >-
  6-RUS rotary hexapod (five DH loops from the rus_hexapod template), three design
  variables (base and platform radius, rod length), min-max precision of X, Y, Z over a
  36-pose workspace (18 points times two orientations), the crank angles from the
  closed-form inverse kinematics.

units: {length: mm, angle: deg}

design:
  base_radius:     {initial: 150, lower: 120, upper: 200}   # mm: motor positions from the base centre
  platform_radius: {initial: 100, lower: 70,  upper: 130}   # mm: spherical joints from the platform centre
  rod:             {initial: 200, lower: 150, upper: 260}   # mm: crank tip to platform joint

rus_hexapod:
  base_radius: base_radius
  platform_radius: platform_radius
  crank: 40                  # mm
  rod: rod
  base_half_angle: 12        # deg: each motor of a pair from the pair's centre
  platform_half_angle: 35    # deg: each spherical joint of a pair from the pair's centre
  crank_beta: 0              # deg: cranks along the tangent
  actuators: [q_1, q_2, q_3, q_4, q_5, q_6]   # the crank angles, deg (units.angle)

platform:
  point: [0, 0, 0]   # P: the platform centre

poses: []
workspace:
  grid: {x: [-10, 10, 3], y: [-10, 10, 3], z: [185, 200, 2]}   # mm
  orientations:               # Euler zyx (phi, psi, theta), deg
    - [0, 0, 0]
    - [3, -3, 3]

constraints:
  stroke: [[-60, 60], [-60, 60], [-60, 60], [-60, 60], [-60, 60], [-60, 60]]   # deg: each crank

objective:
  kind: precision
  rows: [X, Y, Z]
