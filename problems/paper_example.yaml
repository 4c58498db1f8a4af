# The worked example of section 4 of "Increase precision of parallel manipulators"
# (cited by its title: a clone holds no copy of the paper; docs/method.md gives its equations as implemented).
#
# Mechanism (section 2.1, eq. 1): five loops, loop i = leg 1 + leg i+1, closed through the
# base and the platform:  A_i1 A_12 A_13 A_14 A_15 A_i6 A_i7 A_i8 A_i9 A_i,10 A_i,11 A_i,12 = I.
# Leg 1 is S-P-U from the base: spherical joint theta_11, theta_12, theta_13 at 1 along z_1,
# prismatic s_14 = q1, universal joint theta_15, theta_16 on the platform.  Leg i+1 is
# S-P-U from the platform: spherical theta_i7, theta_i8, theta_i9, prismatic s_i,10 = q_(i+1),
# universal theta_i,11, theta_i,12 on the base.  Names: "A_1_12" stands for A_1,12.
# theta_i1 = theta_11 + u_i and theta_i6 = theta_16 + v_i (section 2.1), u_i = v_i = 0.
#
# Reading of the OCR'd text.  The paper prints "alpha_i6 = -pi i/2, alpha_i,12 = pi i/2".
# Taken literally, loop 4 gets alpha_46 = -2pi and alpha_4,12 = 2pi (both = 0 mod 2pi), so
# leg 5 would start and end exactly where leg 1 does (a_4,12 = 0) with a different length
# (q5 = -2.6 against q1 = 2.2): no assembly exists.  It would also fix alpha_16 = -pi/2,
# which section 4 makes a design variable starting at -pi/9, and contradict the paper's
# own relations alpha_36 = alpha_16 - 2pi/3, alpha_3,12 = alpha_1,12 + 2pi/3,
# alpha_56 = alpha_16 + 2pi/3, alpha_5,12 = alpha_1,12 + 4pi/3 (legs 4 and 6 at +-120 deg
# from leg 2).  The reading that is 3-fold symmetric and agrees with those relations puts
# legs 3 and 5 at +-120 deg from leg 1:
#   alpha_26 = -2pi/3, alpha_46 = -4pi/3, alpha_2,12 = 2pi/3, alpha_4,12 = 4pi/3.
# Geometry that follows (base frame 1; see results/paper_example.md):
#   base joint centre of leg k:  (-a_k, sin b_k, cos b_k), b = 0, alpha_1,12, 120 deg,
#     alpha_1,12 + 120 deg, 240 deg, alpha_1,12 + 240 deg  (radius 1, pairs 6-1, 2-3, 4-5);
#   platform joint centre of leg k, in the platform frame o7: 0.5 (0, sin c_k, -cos c_k),
#     c + alpha_16 = 0, alpha_16, -120 deg, alpha_16 - 120 deg, -240 deg, alpha_16 - 240 deg
#     (radius 0.5 about o7, pairs 1-2, 3-4, 5-6).
# The design variables are the paper's three (section 4); a_2,12 = a_4,12 = 0 by
# "all the other dimensions a, alpha and s are zero".
name: paper_example
description: >-
  Section 4 of the paper: 6-6 Gough-Stewart platform written as five DH loops,
  three design variables (a_1,12 = a_3,12 = a_5,12, alpha_16, alpha_1,12), one pose.

# Bounds (the paper gives none, and they matter: without them the optimum merges joint
# pairs).  a_1,12 in [0, 0.5] (half the base radius).  The angles keep the cyclic order
# of the legs on base and platform (leg 2 between legs 1 and 3) and keep any two joint
# centres at least 15 deg apart around the circle so two joints of size ~d_min fit:
# alpha_16 in [-2pi/3 + pi/12, -pi/12], alpha_1,12 in [pi/12, 2pi/3 - pi/12].
design:
  a_1_12:     {initial: 0.1,       lower: 0.0,            upper: 0.5}
  alpha_16:   {initial: -pi/9,     lower: -2*pi/3 + pi/12, upper: -pi/12}
  alpha_1_12: {initial: 10*pi/18,  lower: pi/12,          upper: 2*pi/3 - pi/12}

parameters:
  u_2: 0
  u_3: 0
  u_4: 0
  u_5: 0
  v_2: 0
  v_3: 0
  v_4: 0
  v_5: 0
  a_2_12: 0
  a_3_12: a_1_12
  a_4_12: 0
  a_5_12: a_1_12
  alpha_26: -2*pi/3
  alpha_36: alpha_16 - 2*pi/3
  alpha_46: -4*pi/3
  alpha_56: alpha_16 + 2*pi/3
  alpha_2_12: 2*pi/3
  alpha_3_12: alpha_1_12 + 2*pi/3
  alpha_4_12: 4*pi/3
  alpha_5_12: alpha_1_12 + 4*pi/3

# the 30 unknowns of system (1), section 2.1
joints: [theta_11, theta_12, theta_13, theta_15, theta_16,
         theta_17, theta_18, theta_19, theta_1_11, theta_1_12,
         theta_27, theta_28, theta_29, theta_2_11, theta_2_12,
         theta_37, theta_38, theta_39, theta_3_11, theta_3_12,
         theta_47, theta_48, theta_49, theta_4_11, theta_4_12,
         theta_57, theta_58, theta_59, theta_5_11, theta_5_12]
# generalized coordinates q1 = s_14, q_(j+1) = s_j,10 (section 3)
actuators: [s_14, s_1_10, s_2_10, s_3_10, s_4_10, s_5_10]

matrices:
  # fields default to 0; theta, s, a, alpha as in A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)
  A_11:   {theta: theta_11, s: 1, alpha: pi/2}
  A_21:   {theta: theta_11 + u_2, s: 1, alpha: pi/2}
  A_31:   {theta: theta_11 + u_3, s: 1, alpha: pi/2}
  A_41:   {theta: theta_11 + u_4, s: 1, alpha: pi/2}
  A_51:   {theta: theta_11 + u_5, s: 1, alpha: pi/2}
  A_12:   {theta: theta_12, alpha: -pi/2}
  A_13:   {theta: theta_13}
  A_14:   {s: s_14, alpha: pi/2}
  A_15:   {theta: theta_15, alpha: pi/2}
  A_16:   {theta: theta_16, s: 0.5, alpha: alpha_16}
  A_26:   {theta: theta_16 + v_2, s: 0.5, alpha: alpha_26}
  A_36:   {theta: theta_16 + v_3, s: 0.5, alpha: alpha_36}
  A_46:   {theta: theta_16 + v_4, s: 0.5, alpha: alpha_46}
  A_56:   {theta: theta_16 + v_5, s: 0.5, alpha: alpha_56}
  A_17:   {theta: theta_17, s: -0.5, alpha: -pi/2}
  A_18:   {theta: theta_18, alpha: pi/2}
  A_19:   {theta: theta_19}
  A_1_10: {s: s_1_10, alpha: pi/2}
  A_1_11: {theta: theta_1_11, alpha: -pi/2}
  A_1_12: {theta: theta_1_12, s: -1, a: a_1_12, alpha: alpha_1_12}
  A_27:   {theta: theta_27, s: -0.5, alpha: -pi/2}
  A_28:   {theta: theta_28, alpha: pi/2}
  A_29:   {theta: theta_29}
  A_2_10: {s: s_2_10, alpha: pi/2}
  A_2_11: {theta: theta_2_11, alpha: -pi/2}
  A_2_12: {theta: theta_2_12, s: -1, a: a_2_12, alpha: alpha_2_12}
  A_37:   {theta: theta_37, s: -0.5, alpha: -pi/2}
  A_38:   {theta: theta_38, alpha: pi/2}
  A_39:   {theta: theta_39}
  A_3_10: {s: s_3_10, alpha: pi/2}
  A_3_11: {theta: theta_3_11, alpha: -pi/2}
  A_3_12: {theta: theta_3_12, s: -1, a: a_3_12, alpha: alpha_3_12}
  A_47:   {theta: theta_47, s: -0.5, alpha: -pi/2}
  A_48:   {theta: theta_48, alpha: pi/2}
  A_49:   {theta: theta_49}
  A_4_10: {s: s_4_10, alpha: pi/2}
  A_4_11: {theta: theta_4_11, alpha: -pi/2}
  A_4_12: {theta: theta_4_12, s: -1, a: a_4_12, alpha: alpha_4_12}
  A_57:   {theta: theta_57, s: -0.5, alpha: -pi/2}
  A_58:   {theta: theta_58, alpha: pi/2}
  A_59:   {theta: theta_59}
  A_5_10: {s: s_5_10, alpha: pi/2}
  A_5_11: {theta: theta_5_11, alpha: -pi/2}
  A_5_12: {theta: theta_5_12, s: -1, a: a_5_12, alpha: alpha_5_12}

loops:
  - [A_11, A_12, A_13, A_14, A_15, A_16, A_17, A_18, A_19, A_1_10, A_1_11, A_1_12]
  - [A_21, A_12, A_13, A_14, A_15, A_26, A_27, A_28, A_29, A_2_10, A_2_11, A_2_12]
  - [A_31, A_12, A_13, A_14, A_15, A_36, A_37, A_38, A_39, A_3_10, A_3_11, A_3_12]
  - [A_41, A_12, A_13, A_14, A_15, A_46, A_47, A_48, A_49, A_4_10, A_4_11, A_4_12]
  - [A_51, A_12, A_13, A_14, A_15, A_56, A_57, A_58, A_59, A_5_10, A_5_11, A_5_12]

platform:
  # M = A_11 A_12 A_13 A_14 A_15 A_16 (eq. 5): frame o7 x7 y7 z7 attached to the platform
  frame: {loop: 1, after: A_16}
  point: [0, 0, 0]      # X_P7: the paper does not give P; we take the platform centre o7
  euler: zyx

# joint centres of each leg (section 3): O_12 = A_11 X_O, O_15 = A_11..A_14 X_O,
# O_i8 = A_i1..A_i7 X_O, O_i,11 = A_i1..A_i,10 X_O
legs:
  - {base: {loop: 1, after: A_11}, platform: {loop: 1, after: A_14}}
  - {base: {loop: 1, after: A_1_10}, platform: {loop: 1, after: A_17}}
  - {base: {loop: 2, after: A_2_10}, platform: {loop: 2, after: A_27}}
  - {base: {loop: 3, after: A_3_10}, platform: {loop: 3, after: A_37}}
  - {base: {loop: 4, after: A_4_10}, platform: {loop: 4, after: A_47}}
  - {base: {loop: 5, after: A_5_10}, platform: {loop: 5, after: A_57}}

poses:
  - q: [2.2, -2.3, -2.4, -2.5, -2.6, -2.7]   # section 4

assembly:
  seed: 1
  starts: 300

# Interference (section 3).  The paper gives no d_min; we take 0.1 (5 % of the base
# diameter, 1/22 of the shortest leg): two cylindrical actuator bodies of diameter 0.1
# touch when their axes are 0.1 apart.  Default pairs: consecutive legs 1-2, ..., 6-1.
# problems/paper_example_no_interference.yaml runs the same problem without it.
constraints:
  interference: {d_min: 0.1}
