"""The angle ranges of a family's passive revolute joints (``constraints.joint_limits.elbow``
of a ``planar_3rrr``, ``.revolute`` of a ``prs3``: :mod:`casadi_pm.spec.family_joints`),
symbolic and numeric.

The joint's angle is ``a = sign * theta_j + offset`` (theta_j the DH joint variable), its
range [lo, hi] with 0 < hi - lo < 2 pi.  With the middle m = (lo + hi) / 2 and the half
width h = (hi - lo) / 2 < pi, ``a`` (modulo 2 pi) lies in the range exactly when

    cos(a - m) - cos(h) >= 0

(cos decreases on [0, pi]): one smooth row a pose and joint, dimensionless, and the same on
every turn of theta_j (a variable bound on theta_j would hold on one turn only, and the
analysis may hand IPOPT a joint value a turn away).  The report re-checks each joint with
:func:`joint_angles`, the angle itself, taken into [m - pi, m + pi) by atan2.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

FORMULATION = "cos(a - m) - cos(h) >= 0, a = sign * joint + offset, m and h the range's middle and half width"


def _middle_half(limit):
    return 0.5 * (limit.lower + limit.upper), 0.5 * (limit.upper - limit.lower)


def angle_rows(limits, theta, names) -> list:
    """The g >= 0 rows of ``limits`` (CasADi), ``theta`` the passive joints in the order ``names``."""
    index = {n: i for i, n in enumerate(names)}
    rows = []
    for lim in limits:
        m, h = _middle_half(lim)
        a = lim.sign * theta[index[lim.joint]] + lim.offset
        rows.append(ca.cos(a - m) - math.cos(h))
    return rows


def joint_angles(limits, joint_values) -> np.ndarray:
    """Independent check (NumPy): the angle (rad) of every limited joint at every pose, in
    [m - pi, m + pi) of its range.  ``joint_values`` (K, ) mappings joint -> value -> (K, len(limits))."""
    out = np.empty((len(joint_values), len(limits)))
    for j, lim in enumerate(limits):
        m, _ = _middle_half(lim)
        a = np.array([lim.sign * float(v[lim.joint]) + lim.offset for v in joint_values], float)
        out[:, j] = m + np.arctan2(np.sin(a - m), np.cos(a - m))
    return out
