# A planar 3-RRR parallel manipulator (model: planar_3rrr, casadi_pm/spec/planar_3rrr.py),
# an XY-theta stage with its three motors on the base, designed for precision over five
# crank poses.
#
# Mechanism: three legs; leg k's motor at the base point A_k turns the proximal link
# (length proximal) to the crank angle q_k (the actuator, from the base's x axis,
# counter-clockwise); a passive revolute joint at its tip (the elbow) carries the distal
# link (length distal) to a passive revolute joint at the platform point B_k (platform
# frame).  Every axis is vertical, the platform moves in its plane: platform.dof is
# [X, Y, phi] (phi, the zyx Euler angle about z, is the platform's rotation), set by the
# template.  The template writes the legs as two planar DH loops (leg 1 out to the
# platform, legs 2 and 3 back), 3 of each loop's 6 closure equations: 6 equations for the
# 6 passive joints.  At fixed crank angles the platform is a 3-RPR's with the elbows as its
# base points and legs of length distal: up to 6 assembly modes (2 real ones at these poses).
#
# Geometry: base points on a circle of 250 mm at 90, 210 and 330 deg, platform points on a
# circle of 60 mm at the same angles.  Design: the two link lengths.  The start is rough
# (proximal 170 mm, distal 150 mm: the elbows near the reach of the links).  Over these
# poses the objective falls with a shorter proximal link (dX/dq scales with it: it ends on
# its lower bound, which stands for the workspace the objective does not see), and the
# distal link ends inside its bounds, where pose 4's dX/dq_2 and pose 5's dY/dq_3 balance.
# The poses are crank angles: with the final links they hold the platform turned by about
# 0.9-1.1 rad (the tracked mode), not at the start's orientations.
name: planar_3rrr
model: planar_3rrr
description: >-
  Planar 3-RRR (two planar DH loops from the planar_3rrr template), two design variables
  (proximal and distal link length), min-max precision of X, Y and the platform's
  rotation over five crank poses.

units: {length: mm, angle: deg}

design:
  proximal: {initial: 170, lower: 120, upper: 260}   # mm: motor to elbow
  distal:   {initial: 150, lower: 120, upper: 260}   # mm: elbow to platform joint

planar_3rrr:
  base:
    - [250*cos(pi/2), 250*sin(pi/2)]
    - [250*cos(7*pi/6), 250*sin(7*pi/6)]
    - [250*cos(11*pi/6), 250*sin(11*pi/6)]
  platform:
    - [60*cos(pi/2), 60*sin(pi/2)]
    - [60*cos(7*pi/6), 60*sin(7*pi/6)]
    - [60*cos(11*pi/6), 60*sin(11*pi/6)]
  proximal: proximal
  distal: distal
  actuators: [q_1, q_2, q_3]   # the crank angles, deg (units.angle)

platform:
  point: [0, 0, 0]   # P: the platform's centre (the origin of the platform points)

# Crank angles (deg): at the initial design these hold the platform at (x, y, phi) = (20, 10,
# 0), (0, 0, 0), (-15, 20, 10 deg), (10, -20, -8 deg) and (0, 25, 5 deg) (mm; the inverse
# kinematics of tests/planar_3rrr_oracle.py, each elbow left of its leg's line A_k -> B_k).
poses:
  - q: [-33.20, 74.15, -165.11]
  - q: [-41.14, 78.86, -161.14]
  - q: [-46.57, 83.52, -171.42]
  - q: [-40.32, 74.68, -151.31]
  - q: [-38.69, 80.94, -171.46]

# Precision: the largest |dX/dq_k|, |dY/dq_k| and |dphi/dq_k| over the poses (mm/rad), the
# rotation row times 60 mm (the platform radius) so that every entry is a length per radian.
objective:
  kind: precision
  rows: [X, Y, phi]
  characteristic_length: 60

# Two real assembly modes a pose: the working one with the platform near phi = 0, and one
# turned by about -85 deg.  At the symmetric pose (0, 0, 0) both have the platform's centre
# at the origin and the same condition number, so the first pose is (20, 10, 0), where the
# other mode's centre is at (11.0, 20.0): the mode nearest this point is analysed and tracked.
assembly:
  seed: 1
  starts: 100
  platform_point: [20, 10, 0]
