# A 6-RUS rotary hexapod (model: rus_hexapod, casadi_pm/spec/rus_hexapod.py), the layout of
# motion simulators and camera mounts, designed for precision over five crank poses.
#
# Mechanism: six base motors in pairs about 0, 120 and 240 deg (each at +-base_half_angle
# about its pair's centre, on a circle of radius base_radius).  Motor k turns its crank
# (length crank; the actuator is the crank angle q_k, zero horizontal, positive lifting the
# tip) about a horizontal axis; with crank_beta = 0 the crank lies along the tangent of
# the base circle, the two cranks of a pair pointing away from each other.  A rod (length
# rod) joins the crank tip (universal joint) to the platform (spherical joint, on a circle
# of radius platform_radius, in pairs about 60, 180 and 300 deg at +-platform_half_angle;
# leg k goes to the platform pair next to its motor).  The template writes the six legs as
# five DH loops (leg 1 out to the platform, legs 2..6 back): 30 closure equations for the
# 30 passive joint angles.  At fixed crank angles each rod is a distance between a point
# the crank carries and a platform point, so the forward kinematics is a 6-6 distance
# problem: the analysis enumerates its modes by the 40-path homotopy.
#
# Design: base radius, platform radius and rod length; the crank (the motor's horn, 40 mm)
# and the joint pairs' half-angles are fixed.  With the crank free the objective would just
# shrink it (dX/dq is proportional to it); the stroke and the workspace it buys are what
# the objective does not see.  The start is rough (rods of 200 mm, a platform of 100 mm,
# the poses' worst entry 1335 mm/rad: at the start a crank turn moves the platform
# sideways 33 times the crank's length).  Over these poses the objective falls with a
# smaller base and shorter rods (both end on their lower bounds, which stand for what the
# objective does not see: the motors' room, the rods' clearance and the heave stroke); the
# platform radius ends inside its bounds.
# Objective: the largest |dX/dq_k|, |dY/dq_k|, |dZ/dq_k| (mm/rad) over the poses.
name: rus_hexapod
model: rus_hexapod
description: >-
  6-RUS rotary hexapod (five DH loops from the rus_hexapod template), three design
  variables (base and platform radius, rod length), min-max precision of X, Y, Z over
  five crank poses (the platform translated and turned).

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

# Crank angles (deg): at the initial design these hold the platform at home (192.2 mm above
# the base, level) and at four poses around it with orientations (the inverse kinematics of
# tests/rus_hexapod_oracle.py, the branch nearest q = 0), in an order that continuation
# in q (from one pose's mode to the next) can follow.  A DH problem is analysed at
# actuator values, so the platform poses move with the design; the comments give them at
# the start (point in mm, Euler zyx (phi, psi, theta) in deg).
poses:
  - q: [0, 0, 0, 0, 0, 0]                              # (0, 0, 192.2), level: home
  - q: [1.15, -3.54, -2.51, 1.09, 5.94, 4.63]          # (8, 8, 192.2), yaw phi 6
  - q: [9.64, -0.69, -4.03, 3.73, 17.64, 20.99]        # (-10, 5, 197.2), (phi, psi, theta) (-3, -4, 3)
  - q: [5.17, 17.88, 27.09, 20.23, 2.93, -3.24]        # (0, 0, 200.2), roll psi 6
  - q: [-23.72, -23.72, -10.52, -1.12, -1.12, -10.52]  # (0, 0, 184.2), pitch theta 5

objective:
  kind: precision
  rows: [X, Y, Z]

# Up to 40 assembly modes a pose (8 real ones at home); the one with the platform above the
# base, nearest this point, is analysed and tracked.
assembly:
  seed: 1
  platform_point: [0, 0, 190]
