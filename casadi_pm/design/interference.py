"""The paper's actuator-interference rule (section 3), symbolic and numeric.

Paper's rule: the distance d between the axes of two actuators must be >= d_min, taken
into account only if the common normal meets both axes between their joint centres.

Formulation for IPOPT (C2, documented): with the feet of the common normal at
fractions s and u along the two legs (0 at the base centre, 1 at the platform centre),
    d^2 - d_min^2 (2 W - 1) >= 0,   W = w(s) w(1-s) w(u) w(1-u),
    w(x) = smootherstep((x + eps) / eps) = 0 for x <= -eps, 1 for x >= 0, 6t^5 - 15t^4 + 10t^3 between.
Wherever the paper's rule applies (both feet between the joint centres) the weight is
exactly 1, so the paper's constraint holds exactly; it is switched off once a foot is
more than ``eps`` (``constraints.interference.smoothing``, a fraction of the leg length)
beyond a joint centre, and blended in that band: conservative, never laxer than the
paper.  Squared distances avoid the non-smooth |.|.  Where the rule is off (W = 0) the
constraint reads d^2 + d_min^2 >= 0: strictly satisfied, so IPOPT's barrier never sees
the degenerate d^2 >= 0 of two axes that intersect near a shared joint.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np


def common_normal(b1, c1, b2, c2):
    """Squared axis distance and foot fractions (s, u); works on CasADi and NumPy values."""
    d1, d2, r = c1 - b1, c2 - b2, b1 - b2
    if isinstance(d1, (ca.SX, ca.MX)):
        dot, cross = ca.dot, ca.cross
    else:
        dot, cross = np.dot, np.cross
    a, b, c = dot(d1, d1), dot(d1, d2), dot(d2, d2)
    d, e = dot(d1, r), dot(d2, r)
    den = a * c - b * b
    s = (b * e - c * d) / den
    u = (a * e - b * d) / den
    n = cross(d1, d2)
    dist2 = dot(r, n) ** 2 / dot(n, n)
    return dist2, s, u


def smooth_constraint(b1, c1, b2, c2, d_min, eps):
    """g >= 0 form of the paper's rule for IPOPT (see module docstring)."""
    dist2, s, u = common_normal(b1, c1, b2, c2)
    w = 1
    for x in (s, 1 - s, u, 1 - u):
        t = ca.fmin(ca.fmax((x + eps) / eps, 0), 1)
        w = w * t * t * t * (10 + t * (6 * t - 15))
    return dist2 - d_min**2 * (2 * w - 1)


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(a):
    n = math.sqrt(_dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def paper_rule(b1, c1, b2, c2):
    """Independent check, written the way section 3 states it (plain floats: it runs for
    every pair at every pose of a workspace, where NumPy's per-call cost dominated).

    Axis direction cosines (l, m, n), distance by the determinant formula, the feet R, Q
    of the common normal, and the rule "the constraint counts only if R lies between
    O_12 and O_15 and Q between O_18 and O_1,11" as coordinate-wise bounds.
    Returns (d, applies).
    """
    b1, c1, b2, c2 = (tuple(float(x) for x in v) for v in (b1, c1, b2, c2))
    e1, e2 = _unit(_sub(b1, c1)), _unit(_sub(b2, c2))
    minors = (e1[0] * e2[1] - e1[1] * e2[0], e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2])
    sin_angle = math.sqrt(_dot(minors, minors))
    r = _sub(b2, b1)
    if sin_angle < 1e-12:
        # parallel axes (issue 8: the formula divides by 0 and the feet are not unique): the
        # distance of the lines, and the rule applies if some common normal meets both legs
        # between their joint centres, i.e. the legs' projections on the axis overlap
        t = [_dot(_sub(v, b1), e1) for v in (b1, c1, b2, c2)]
        inside = max(min(t[:2]), min(t[2:])) <= min(max(t[:2]), max(t[2:])) + 1e-12
        along = _dot(r, e1)
        off = (r[0] - along * e1[0], r[1] - along * e1[1], r[2] - along * e1[2])
        return math.sqrt(_dot(off, off)), bool(inside)
    # |det[b1 - b2, e1, e2]| / |e1 x e2|
    d = abs(_dot(_sub(b1, b2), _cross(e1, e2))) / sin_angle
    # feet R = b1 + t1 e1 on axis 1 and Q = b2 + t2 e2 on axis 2 with R - Q along n = e1 x e2:
    # [e1 | -e2 | -n] (t1, t2, t3) = b2 - b1, by Cramer's rule
    n = _cross(e1, e2)
    det = _dot(e1, _cross(e2, n))
    t1 = _dot(r, _cross(e2, n)) / det
    t2 = -_dot(e1, _cross(r, n)) / det
    R = tuple(b1[i] + t1 * e1[i] for i in range(3))
    Q = tuple(b2[i] + t2 * e2[i] for i in range(3))
    tol = 1e-12
    inside = all(
        min(p[i], q[i]) - tol <= x[i] <= max(p[i], q[i]) + tol
        for x, p, q in ((R, b1, c1), (Q, b2, c2))
        for i in range(3)
    )
    return float(d), bool(inside)


def paper_rule_batch(b1, c1, b2, c2):
    """:func:`paper_rule` for arrays of pairs, (k, 3) each: (d (k,), applies (k,) bool).

    The same formulas, vectorised over the rows (a 10,000-pose workspace checks 60,000 pairs
    per design); rows whose axes are parallel (sin of the angle below 1e-12) go through
    :func:`paper_rule` itself."""
    b1, c1, b2, c2 = (np.asarray(v, float).reshape(-1, 3) for v in (b1, c1, b2, c2))
    with np.errstate(divide="ignore", invalid="ignore"):  # a leg of zero length gives nan, not a crash
        e1 = b1 - c1
        e1 = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
        e2 = b2 - c2
        e2 = e2 / np.linalg.norm(e2, axis=1, keepdims=True)
        n = np.cross(e1, e2)
        sin_angle = np.linalg.norm(n, axis=1)  # the three 2x2 minors of (e1, e2) are n up to sign and order
        parallel = sin_angle < 1e-12
        r = b2 - b1
        d = np.abs(np.einsum("ij,ij->i", b1 - b2, n)) / sin_angle
        e2n = np.cross(e2, n)
        det = np.einsum("ij,ij->i", e1, e2n)
        t1 = np.einsum("ij,ij->i", r, e2n) / det
        t2 = -np.einsum("ij,ij->i", e1, np.cross(r, n)) / det
        foot_r = b1 + t1[:, None] * e1
        foot_q = b2 + t2[:, None] * e2
    tol = 1e-12
    inside = np.all(
        (np.minimum(b1, c1) - tol <= foot_r)
        & (foot_r <= np.maximum(b1, c1) + tol)
        & (np.minimum(b2, c2) - tol <= foot_q)
        & (foot_q <= np.maximum(b2, c2) + tol),
        axis=1,
    )
    for i in np.where(parallel)[0]:
        d[i], inside[i] = paper_rule(b1[i], c1[i], b2[i], c2[i])
    return d, inside
