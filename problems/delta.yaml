# A rotary Delta robot (model: delta, casadi_pm/spec/delta.py), designed for precision over
# five crank poses.
#
# Mechanism: three arms at 0, 120 and 240 deg about the base's z axis.  Arm k: a motor at
# B_k on a circle of radius base_radius turns its crank (length crank, angle q_k about the
# horizontal tangent a_k, zero horizontal and outwards, positive downwards); at the elbow a
# parallelogram (upper bar along a_k, of length rod_spacing, hinged to the crank about a_k;
# two rods of length rod; the lower bar hinged to the platform about a_k at the platform
# point P_k, on a circle of radius platform_radius) carries the platform, which therefore
# only translates: platform.dof is [X, Y, Z].  The template writes the arms as DH loops:
# each parallelogram a planar four-bar loop, arm 1 + arm 2 and arm 1 + arm 3 two loops
# with their independent rows declared, 18 equations for the 18 passive hinges.
#
# Design: the base radius and the rod length; crank, platform radius and rod spacing are
# fixed.  (Only base_radius - platform_radius enters the kinematics, so the two radii are
# not both free; with the crank free the objective only shrinks it, dX/dq scaling with it.)
# Over these poses the objective falls with a larger base (the base radius ends on its upper
# bound, which stands for what the objective does not see: the motors' room, the frame), and
# the rod length ends inside its bounds, where the symmetric pose's dZ/dq and pose 5's
# dX/dq_1 balance.
# Objective: the largest |dX/dq_k|, |dY/dq_k|, |dZ/dq_k| (m/rad) over the poses, in the
# assembly mode with the platform below the base (assembly.platform_point picks it: the
# model also has the platform above the base and the parallelograms crossed).
name: delta
model: delta
description: >-
  Rotary Delta (R-R-Pa-R arms as DH loops from the delta template), two design variables
  (base radius, rod length), min-max precision of X, Y, Z over five crank poses.

design:
  base_radius: {initial: 0.2, lower: 0.1,  upper: 0.3}   # m: motor axes from the base centre
  rod:         {initial: 0.5, lower: 0.35, upper: 0.7}   # m: length of the parallelograms' rods

delta:
  base_radius: base_radius
  platform_radius: 0.05   # m: lower-bar centres from the platform centre
  crank: 0.2              # m
  rod: rod
  rod_spacing: 0.06       # m: distance between the two rods of a parallelogram
  actuators: [q_1, q_2, q_3]   # crank angles, rad

platform:
  point: [0, 0, 0]   # P: the platform centre

# Crank angles (rad): the symmetric pose and four around it.
poses:
  - q: [0.5, 0.5, 0.5]
  - q: [0.3, 0.6, 0.5]
  - q: [0.6, 0.3, 0.5]
  - q: [0.5, 0.6, 0.3]
  - q: [0.7, 0.7, 0.7]

# The platform below the base (z < 0): the mode nearest to this point is analysed and
# tracked; 300 starts of the multi-start (18 passive hinges, no homotopy for this model).
assembly:
  seed: 1
  starts: 300
  platform_point: [0, 0, -0.5]
