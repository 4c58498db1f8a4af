"""Leg masses in the inverse dynamics (``payload.leg_mass``): each leg a point mass at the
midpoint of its joint centres, added by virtual work to the payload's wrench
(:mod:`casadi_pm.precision.dynamics`).

The model: leg i of mass m_i is lumped at x_i = (A_i + B_i) / 2, A_i its base joint centre
(fixed), B_i its platform joint centre (moving with the platform: B_i = P + r_i).  Its virtual
displacement is dx_i = dB_i / 2, so by virtual work (d'Alembert) the leg adds to the
generalised actuator forces exactly what a force

    F_i = m_i (a_x - g) / 2 = m_i (a_B / 4 - g / 2),   a_B = a_P + alpha x r_i + omega x (omega x r_i)

applied at B_i would: the wrench at P the legs must supply grows by (sum F_i, sum r_i x F_i).
This is the lumped simplification of L.-W. Tsai, "Solving the inverse dynamics of a
Stewart-Gough manipulator by the principle of virtual work", ASME J. Mech. Design 122(1),
2000, where each leg is two bodies (cylinder about A_i, piston moving with B_i) with their
own inertia: the midpoint mass keeps a leg's weight and the translational inertia of its
centre, not its rotational inertia about its own axis or the split between cylinder and
piston.

The same model in the statics and the natural frequencies (:func:`leg_static_function`):

* the legs' weight is a load at P, w_legs = sum_i (m_i g / 2, r_i x m_i g / 2) (the force
  m_i g / 2 at B_i that does the same virtual work), added to the payload's wrench w_p of
  :mod:`casadi_pm.precision.stiffness`: f = -J_t^T (w_p + w_legs) - J^T load, dx = C (w_p +
  w_legs); at rest the dynamic forces are the static ones exactly;
* the kinetic energy of leg i is m_i |v_B / 2|^2 / 2 = (m_i / 4) |v_B|^2 / 2: a point mass
  m_i / 4 at B_i, so the mass matrix at P gains
  M_legs = sum_i (m_i / 4) [[I, -[r_i]x], [[r_i]x, -[r_i]x^2]] (the inertia term of F_i above:
  m_i a_B / 4), and the frequencies solve K v = omega^2 (M + M_legs) v.

The sample's motion enters as a_SI = metres a_P (m/s^2) and Omega = metres ([alpha]x +
[omega]x^2) (m s^-2 per length unit), so a_B (m/s^2) = a_SI + Omega r_i with r_i in the
problem's length unit.  In the design NLP's dimensionless problem (design/scaling.py) lengths
are divided by L: Omega is multiplied by L there (:func:`motion_terms` numbers ride on each
pose, ``PlatformPose.motion``), and F_i comes out divided by 10**kf like every force.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def leg_wrench_function(masses, gravity) -> ca.Function:
    """``leg_wrench(B, P, a_SI, Omega) -> W`` (6): the legs' share of the wrench at P (module
    docstring); ``B`` the m x 3 platform joint centres, ``Omega`` 3 x 3."""
    n = len(masses)
    plat, point = ca.SX.sym("B", n, 3), ca.SX.sym("P", 3)
    acc, omega = ca.SX.sym("a_SI", 3), ca.SX.sym("Omega", 3, 3)
    g = ca.DM(np.asarray(gravity, float))
    force, moment = ca.SX.zeros(3), ca.SX.zeros(3)
    for i, m in enumerate(masses):
        r = plat[i, :].T - point
        f = float(m) * ((acc + ca.mtimes(omega, r)) / 4 - g / 2)
        force += f
        moment += ca.cross(r, f)
    return ca.Function(
        "leg_wrench", [plat, point, acc, omega], [ca.vertcat(force, moment)], ["B", "P", "a_SI", "Omega"], ["W"]
    )


def leg_static_function(masses, gravity) -> ca.Function:
    """``leg_statics(B, P, A) -> (w, M)``: the legs' weight as a wrench at P (6, N and N length
    unit) and their share of the mass matrix at P (6 x 6, kg and kg length unit^2), module
    docstring; ``B`` the m x 3 platform joint centres (base frame, length unit).  ``A`` (the base
    joint centres) is not used by the midpoint masses; it is there so that this Function and the
    rigid legs' of precision/leg_bodies.py are called alike."""
    n = len(masses)
    plat, point, base = ca.SX.sym("B", n, 3), ca.SX.sym("P", 3), ca.SX.sym("A", n, 3)
    g = ca.DM(np.asarray(gravity, float))
    force, moment, mass = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(6, 6)
    for i, m in enumerate(masses):
        r = plat[i, :].T - point
        f = float(m) * g / 2
        force += f
        moment += ca.cross(r, f)
        rx = ca.skew(r)
        top = ca.horzcat(ca.SX.eye(3), -rx)
        bottom = ca.horzcat(rx, -ca.mtimes(rx, rx))
        mass += float(m) / 4 * ca.vertcat(top, bottom)
    return ca.Function(
        "leg_statics", [plat, point, base], [ca.vertcat(force, moment), mass], ["B", "P", "A"], ["w_legs", "M_legs"]
    )


def _skew(v) -> np.ndarray:
    v = np.asarray(v, float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    return out - np.swapaxes(out, -1, -2)


def motion_terms(acc, omega, alpha, metres) -> tuple:
    """(a_SI (K, 3), Omega (K, 3, 3)) of K samples: a_P in length unit / s^2, omega, alpha in
    rad/s, rad/s^2 (module docstring)."""
    w = _skew(omega)
    return metres * np.asarray(acc, float), metres * (_skew(alpha) + w @ w)


def pose_motion(a_si, omega_m) -> tuple:
    """One sample's ``PlatformPose.motion``: a_SI then Omega column by column (12 numbers)."""
    return tuple(map(float, a_si)) + tuple(map(float, np.asarray(omega_m, float).ravel(order="F")))


def split_motion(motion):
    """(a_SI, Omega) of a ``PlatformPose.motion`` (numbers or a CasADi vector of 12)."""
    if isinstance(motion, (ca.SX, ca.MX)):
        return motion[:3], ca.reshape(motion[3:12], 3, 3)
    m = np.asarray(motion, float)
    return m[:3], m[3:12].reshape(3, 3, order="F")
