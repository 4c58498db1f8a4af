# A planar 3-RPR parallel manipulator (model: planar_3rpr, casadi_pm/spec/planar_3rpr.py),
# designed for precision over five leg-length poses.
#
# Mechanism: three legs join base points A_k (fixed frame) to platform points B_k (platform
# frame); each leg is a passive revolute joint at A_k, an actuated prismatic joint (its
# length rho_k) and a passive revolute joint at B_k, every axis vertical.  The template
# writes it as two DH loops (leg 1 out to the platform, leg 2 or 3 back to the base), each
# declared planar: 3 of its 6 closure equations (x, y and the rotation about z) for the 6
# passive joints.  The platform moves in the plane: platform.dof is [X, Y, phi] (phi, the
# zyx Euler angle about z, is the platform's rotation), set by the template.
#
# Geometry: base points on a circle of radius base_radius at 90, 210 and 330 deg, the two
# lower ones moved by +-base_skew towards each other's side (an isosceles base triangle
# when base_skew != 0); platform points on a circle of radius platform_radius at 90, 210 and
# 330 deg turned by twist = 0.5 rad, so that the legs are not concurrent at the central pose
# (with twist = 0 and equal legs all three leg lines pass through the centre: the platform's
# rotation is then not controlled, a singularity).
name: planar_3rpr
model: planar_3rpr
description: >-
  Planar 3-RPR (two planar DH loops from the planar_3rpr template), three design
  variables (base and platform radius, base skew), min-max precision of X, Y and the
  platform's rotation over five leg-length poses.

# Bounds: the platform no larger than 0.4 of the largest base (it would otherwise grow:
# a larger platform turns less for the same leg error), the base skew keeps the base
# triangle far from degenerate.
design:
  base_radius:     {initial: 10.0, lower: 8.0, upper: 12.0}
  platform_radius: {initial: 3.0,  lower: 1.5, upper: 4.8}
  base_skew:       {initial: 0.0,  lower: -0.4, upper: 0.4}   # rad

parameters:
  twist: 0.5   # rad: platform points turned against the base points

planar_3rpr:
  base:
    - [base_radius*cos(pi/2), base_radius*sin(pi/2)]
    - [base_radius*cos(pi/2 + 2*pi/3 + base_skew), base_radius*sin(pi/2 + 2*pi/3 + base_skew)]
    - [base_radius*cos(pi/2 + 4*pi/3 - base_skew), base_radius*sin(pi/2 + 4*pi/3 - base_skew)]
  platform:
    - [platform_radius*cos(pi/2 + twist), platform_radius*sin(pi/2 + twist)]
    - [platform_radius*cos(pi/2 + 2*pi/3 + twist), platform_radius*sin(pi/2 + 2*pi/3 + twist)]
    - [platform_radius*cos(pi/2 + 4*pi/3 + twist), platform_radius*sin(pi/2 + 4*pi/3 + twist)]
  actuators: [rho_1, rho_2, rho_3]   # the leg lengths, m

platform:
  point: [0, 0, 0]   # P: the platform's centre (the origin of the platform points)

# Leg lengths (m): the central pose (all legs 7.6 m) and four around it.
poses:
  - q: [7.6, 7.6, 7.6]
  - q: [7.1, 7.6, 8.1]
  - q: [8.1, 7.1, 7.6]
  - q: [7.6, 8.1, 7.1]
  - q: [7.2, 8.0, 7.8]

# Precision: the largest |dX/drho_k|, |dY/drho_k| and |dphi/drho_k| over the poses, the
# rotation row times 3 m (the initial platform radius) so that every entry is a length
# ratio (a rotation error of dphi moves a platform point 3 dphi).
objective:
  kind: precision
  rows: [X, Y, phi]
  characteristic_length: 3.0

# Each pose has two real assembly modes at these lengths; the analysis enumerates them and
# tracks the best-conditioned one through the optimisation.
assembly:
  seed: 1
  starts: 200
