"""Rotations and Euler angles, one implementation for CasADi symbols and NumPy numbers.

The paper reports orientation as (phi, psi, theta).  ``zyx``: ``R = Rz(phi) Ry(theta)
Rx(psi)`` (yaw, pitch, roll; regular near R = I, the default).  ``zxz``: ``R = Rz(phi)
Rx(theta) Rz(psi)`` (classical; singular at theta = 0).  The angles are always listed
in the paper's order phi, psi, theta.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def _ops(*values):
    """(backend, is_symbolic): CasADi for any symbolic input, else NumPy."""
    symbolic = any(isinstance(v, (ca.SX, ca.MX, ca.DM)) for v in values)
    return (ca if symbolic else np), symbolic


def _matrix(rows, symbolic):
    if symbolic:
        return ca.vertcat(*(ca.horzcat(*r) for r in rows))
    return np.array(rows, dtype=float)


def _rz(a, lib, symbolic):
    c, s = lib.cos(a), lib.sin(a)
    return _matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]], symbolic)


def _ry(a, lib, symbolic):
    c, s = lib.cos(a), lib.sin(a)
    return _matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]], symbolic)


def _rx(a, lib, symbolic):
    c, s = lib.cos(a), lib.sin(a)
    return _matrix([[1, 0, 0], [0, c, -s], [0, s, c]], symbolic)


def rotation(angles, convention="zyx"):
    """R from (phi, psi, theta) in the paper's order (CasADi or NumPy, as the input)."""
    phi, psi, theta = (angles[i] for i in range(3))
    lib, sym = _ops(phi, psi, theta)
    if not sym:
        phi, psi, theta = float(phi), float(psi), float(theta)
    mul = ca.mtimes if sym else np.matmul
    if convention == "zyx":
        return mul(_rz(phi, lib, sym), mul(_ry(theta, lib, sym), _rx(psi, lib, sym)))
    if convention == "zxz":
        return mul(_rz(phi, lib, sym), mul(_rx(theta, lib, sym), _rz(psi, lib, sym)))
    raise ValueError(f"unknown Euler convention {convention!r}")  # the spec layer validated it


def rotation_zyx(yaw, pitch, roll):
    """``Rz(yaw) Ry(pitch) Rx(roll)``: the hexapod's orientation unknowns."""
    return rotation((yaw, roll, pitch), "zyx")


def euler_angles(r, convention="zyx"):
    """(phi, psi, theta) of rotation ``r``: the inverse of :func:`rotation`."""
    lib, sym = _ops(r)
    atan2 = ca.atan2 if sym else np.arctan2
    if not sym:
        r = np.asarray(r, float)
    if convention == "zyx":
        out = (atan2(r[1, 0], r[0, 0]), atan2(r[2, 1], r[2, 2]), atan2(-r[2, 0], lib.sqrt(r[2, 1] ** 2 + r[2, 2] ** 2)))
    elif convention == "zxz":
        out = (atan2(r[0, 2], -r[1, 2]), atan2(r[2, 0], r[2, 1]), atan2(lib.sqrt(r[0, 2] ** 2 + r[1, 2] ** 2), r[2, 2]))
    else:
        raise ValueError(f"unknown Euler convention {convention!r}")
    return ca.vertcat(*out) if sym else np.array(out)


def rotation_from_euler(angles, convention):
    """NumPy R from (phi, psi, theta); kept for callers that hold plain numbers."""
    return rotation(tuple(float(a) for a in angles), convention)


def gibbs_vector(r):
    """Gibbs (Cayley) rotation vector ``vee(R - R^T) / (1 + tr R)`` = tan(phi/2) n.

    Zero only at R = I, equal to the rotation vector to first order there, so equations
    ``gibbs_vector(R) = 0`` linearise to the identity on the three rotations."""
    vee = ca.vertcat(r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
    return 2 * vee / (1 + r[0, 0] + r[1, 1] + r[2, 2])


def angular_velocity_map(angles, convention="zyx"):
    """E with omega = E (dphi, dpsi, dtheta)/dt: the platform's angular velocity in the fixed
    frame from the rates of its Euler angles, listed in the paper's order (CasADi or NumPy).

    ``zyx`` (R = Rz(phi) Ry(theta) Rx(psi)): omega = dphi z + dtheta Rz(phi) y + dpsi Rz(phi) Ry(theta) x,
    singular where cos(theta) = 0.  ``zxz`` (R = Rz(phi) Rx(theta) Rz(psi)):
    omega = dphi z + dtheta Rz(phi) x + dpsi Rz(phi) Rx(theta) z, singular where sin(theta) = 0."""
    phi, _psi, theta = (angles[i] for i in range(3))
    lib, sym = _ops(phi, theta)
    if not sym:
        phi, theta = float(phi), float(theta)
    cf, sf, ct, st = lib.cos(phi), lib.sin(phi), lib.cos(theta), lib.sin(theta)
    if convention == "zyx":  # columns: z, Rz Ry x, Rz y
        rows = [[0, cf * ct, -sf], [0, sf * ct, cf], [1, -st, 0]]
    elif convention == "zxz":  # columns: z, Rz Rx z, Rz x
        rows = [[0, sf * st, cf], [0, -cf * st, sf], [1, ct, 0]]
    else:
        raise ValueError(f"unknown Euler convention {convention!r}")
    return _matrix(rows, sym)
