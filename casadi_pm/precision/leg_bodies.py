"""Legs as rigid bodies (``payload.leg_mass: {cylinder, piston}``): each leg of a hexapod two
bodies turning about its base joint, in the static forces and the natural frequencies.

The model (the two-body leg of L.-W. Tsai, "Solving the inverse dynamics of a Stewart-Gough
manipulator by the principle of virtual work", ASME J. Mech. Design 122(1), 2000): leg i runs
from its base joint centre A_i (fixed) to its platform joint centre B_i = P + r_i, length
L = |B - A|, unit vector u = (B - A) / L.  The cylinder turns with the leg about A, its centre
of mass at c_1 from A along the leg; the piston slides in it and ends at B, its centre of mass
at c_2 from B:

    x_1 = A + c_1 u,   x_2 = B - c_2 u.

Their velocities follow from the platform joint's, v_B = v_P + w x r = T (v_P, w) with
T = [I, -[r]x], through the leg's velocity Jacobians (du = Q dB / L, Q = I - u u^T the
projector across the leg):

    v_1 = G_1 v_B,  G_1 = (c_1 / L) Q;      v_2 = G_2 v_B,  G_2 = I - (c_2 / L) Q,

and the leg's angular velocity (across the leg: its spin about its own axis is neglected, as
for a slender leg) is u x v_B / L, of squared norm v_B^T Q v_B / L^2.  With m_j the masses and
I_j the transverse moments of inertia about each body's centre of mass, the kinetic energy of
leg i is v_B^T H_i v_B / 2,

    H_i = m_1 G_1^T G_1 + m_2 G_2^T G_2 + (I_1 + I_2) Q / L^2,

so the mass matrix at P gains M_legs = sum_i T_i^T H_i T_i (the twist (v_P, w) as in
:mod:`casadi_pm.precision.stiffness`).  Gravity g does the virtual work
sum_j m_j g . dx_j = (m_1 G_1 + m_2 G_2) g . dB: the legs' weight is the force
F_i = (m_1 G_1 + m_2 G_2) g at B_i (G_j symmetric), i.e. the wrench at P

    w_legs = sum_i (F_i, r_i x F_i),

added to the payload's wrench as for the point masses of :mod:`casadi_pm.precision.leg_masses`
(f = -J_t^T (w_p + w_legs) - J^T load, dx = C (w_p + w_legs)).  A uniform slender rod of
length l (``{mass, length}``) has c = l / 2 and I = m l^2 / 12.

Limits: the natural frequencies are those of K v = omega^2 (M + M_legs) v about the pose, K the
legs' elastic stiffness: the change of the gravity forces with the pose (a geometric stiffness,
of order m g / L) is left out, as it is for the payload; the legs are rigid (their bending
under their own weight is not modelled, only their axial compliance); a leg's spin about its
axis and the joints' masses are left out.  The dynamics of a timed trajectory use the point
masses of :mod:`casadi_pm.precision.leg_masses` only (spec/loads.py refuses this form there).
Units: masses in kg, lengths in the problem's length unit, inertias in kg (length unit)^2;
F in N, M_legs in kg and kg length unit^2, as the payload's.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def leg_body_function(bodies, gravity) -> ca.Function:
    """``leg_statics(B, P, A) -> (w_legs, M_legs)`` (module docstring) of the legs ``bodies``
    (:class:`~casadi_pm.spec.schema.LegBodies`); ``B``, ``A`` the m x 3 platform and base joint
    centres (base frame), ``P`` the platform point.  Built once per load model."""
    n = len(bodies.cylinder_mass)
    plat, point, base = ca.SX.sym("B", n, 3), ca.SX.sym("P", 3), ca.SX.sym("A", n, 3)
    g = ca.DM(np.asarray(gravity, float))
    force, moment, mass = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(6, 6)
    eye = ca.DM.eye(3)
    for i in range(n):
        b = plat[i, :].T
        d = b - base[i, :].T
        length = ca.norm_2(d)
        u = d / length
        across = eye - ca.mtimes(u, u.T)  # Q
        m1, c1, i1 = bodies.cylinder_mass[i], bodies.cylinder_com[i], bodies.cylinder_inertia[i]
        m2, c2, i2 = bodies.piston_mass[i], bodies.piston_com[i], bodies.piston_inertia[i]
        g1 = (c1 / length) * across
        g2 = eye - (c2 / length) * across
        f = ca.mtimes(m1 * g1 + m2 * g2, g)
        r = b - point
        force += f
        moment += ca.cross(r, f)
        h = m1 * ca.mtimes(g1.T, g1) + m2 * ca.mtimes(g2.T, g2) + (i1 + i2) / length**2 * across
        t = ca.horzcat(eye, -ca.skew(r))
        mass += ca.mtimes([t.T, h, t])
    mass = 0.5 * (mass + mass.T)
    return ca.Function(
        "leg_body_statics",
        [plat, point, base],
        [ca.vertcat(force, moment), mass],
        ["B", "P", "A"],
        ["w_legs", "M_legs"],
    )
