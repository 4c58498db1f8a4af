# A rotary Delta robot (model: delta, casadi_pm/spec/delta.py) designed for precision over a
# workspace of platform points instead of crank angles: the points stay where the task
# needs them while the design moves.  (problems/delta.yaml gives crank angles: there the
# platform points those angles produce move with the design, and the optimiser can gain
# "precision" by shrinking the motion itself; docs/howto/workspace.md, "Pitfall".)
#
# Mechanism: problems/delta.yaml's: three arms at 0, 120 and 240 deg, each a crank (angle q_k
# about the horizontal tangent, positive downwards) carrying a parallelogram to the platform,
# which therefore only translates: platform.dof is [X, Y, Z].  A pose prescribes the platform
# point only; the orientation is the parallelograms' (zero), and a pose asking for another is
# refused.
#
# Poses: a 3 x 3 x 3 grid of points, x and y within +-80 mm, z from -520 to -420 mm (below the
# base): 27 poses, each solved by inverse kinematics from the closed form (per arm
# a cos q + b sin q = c, casadi_pm/model/delta_ik.py) on the working mode delta.yaml is
# analysed in (the elbows outside the rods).
#
# Design: the base radius and the rod length, as in delta.yaml.  Objective: the largest
# |dX/dq_k|, |dY/dq_k|, |dZ/dq_k| (m/rad) over the poses.  Both end on their upper bounds.
# The rod's (0.6 m) stands for a reach margin the objective does not see: with the bound at
# 0.7 m the optimum (rod 0.6436 m) put the top corners (x or y -80 mm, z -420 mm) on an arm's
# serial singularity, crank and rod aligned (the two crank angles of that arm one double
# root), where dX/dq vanishes and the corner is only just reachable.
name: delta_workspace
model: delta
description: >-
  Rotary Delta (R-R-Pa-R arms as DH loops from the delta template), two design variables
  (base radius, rod length), min-max precision of X, Y, Z over a 27-point workspace grid.

design:
  base_radius: {initial: 0.2, lower: 0.1,  upper: 0.3}   # m: motor axes from the base centre
  rod:         {initial: 0.5, lower: 0.35, upper: 0.6}   # m: length of the parallelograms' rods

delta:
  base_radius: base_radius
  platform_radius: 0.05   # m: lower-bar centres from the platform centre
  crank: 0.2              # m
  rod: rod
  rod_spacing: 0.06       # m: distance between the two rods of a parallelogram
  actuators: [q_1, q_2, q_3]   # crank angles, rad

platform:
  point: [0, 0, 0]   # P: the platform centre

poses: []   # the workspace gives them

# Platform points (m); the orientation stays level (euler left out: 0).
workspace:
  grid:
    x: [-0.08, 0.08, 3]
    y: [-0.08, 0.08, 3]
    z: [-0.52, -0.42, 3]
