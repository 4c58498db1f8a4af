# A 3-PRS parallel manipulator (model: prs3, casadi_pm/spec/prs3.py), the tilt-and-heave
# stage of machine-tool heads and positioners, designed for precision over five poses.
#
# Mechanism: three vertical rails at 0, 120 and 240 deg about the base's z axis, at
# base_radius from the centre (prs3.rail_angle: 0; a positive angle leans them outwards).
# On rail k a slider (its travel q_k along the rail, the actuator) carries a revolute joint
# about the horizontal tangent; a rod (length rod) joins it to a spherical joint on the
# platform, at platform_radius from the platform centre in the same direction.  Each
# revolute keeps its rod in the vertical plane of its rail, so the platform has three
# degrees of freedom: its height Z and its tilts psi (about x) and theta (about y),
# platform.dof [Z, psi, theta] (set by the template); X, Y and the yaw phi follow them
# (the parasitic motions, in the report's poses).  The template writes the three legs as
# two DH loops (leg 1 out to the platform, legs 2 and 3 back): 12 closure equations for the
# 12 passive joint angles (the revolute and three for each spherical joint).
#
# Design: the rails' radius and the rod length; the platform radius is fixed (a larger
# platform tilts less for the same slider error: the objective alone would grow it to its
# bound).  The start is rough (rods of 150 mm on rails 90 mm out from the platform joints:
# the rods lean 37 deg).
# Objective: the largest |dZ/dq_k|, |dpsi/dq_k|, |dtheta/dq_k| over the poses, the tilt
# rows times 80 mm (the platform radius) so that every entry is a length ratio (mm/mm).
name: prs3
model: prs3
description: >-
  3-PRS (two DH loops from the prs3 template), two design variables (rail radius, rod
  length), min-max precision of the height and the two tilts over five slider poses.

units: {length: mm, angle: deg}

design:
  base_radius: {initial: 170, lower: 110, upper: 220}   # mm: the rails from the base centre
  rod:         {initial: 150, lower: 120, upper: 300}   # mm: revolute to spherical joint

prs3:
  base_radius: base_radius
  platform_radius: 80     # mm: spherical joints from the platform centre
  rod: rod
  rail_angle: 0           # deg: vertical rails
  arm_angles: [0, 120, 240]   # deg
  actuators: [q_1, q_2, q_3]  # the sliders' travels along their rails, mm

platform:
  point: [0, 0, 0]   # P: the platform centre

# Slider travels (mm): level at mid-stroke, two tilts, a tilt with heave, the lowest level pose.
poses:
  - q: [100, 100, 100]
  - q: [85, 115, 100]
  - q: [115, 100, 85]
  - q: [100, 100, 125]
  - q: [75, 75, 75]

objective:
  kind: precision
  rows: [Z, psi, theta]
  characteristic_length: 80

# Up to 8 assembly modes a pose (each rod up or down, the platform upright or flipped): the
# one with the platform above the sliders, nearest this point, is analysed and tracked.
assembly:
  seed: 1
  starts: 200
  platform_point: [0, 0, 220]
