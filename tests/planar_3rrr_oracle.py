"""The planar 3-RRR's kinematics in plain NumPy (no casadi_pm), from the geometry
casadi_pm/spec/planar_3rrr.py documents (angles in radians):

    elbow     C_k = A_k + proximal (cos q_k, sin q_k)
    platform  B_k = X + R(phi) b_k,   |B_k - C_k| = distal

Inverse kinematics: the elbow is where the circles about A_k (radius proximal) and B_k
(radius distal) meet, two branches a leg.  Forward kinematics: at fixed q it is the 3-RPR's
with the elbows as base points and every leg of length distal
(tests/planar_3rpr_oracle.py: the degree-6 polynomial and a Newton pose solver)."""

import numpy as np
from planar_3rpr_oracle import numpy_direct_kinematics, numpy_pose


def elbows(base, proximal, q):
    q = np.asarray(q, float)
    return np.asarray(base, float) + proximal * np.column_stack([np.cos(q), np.sin(q)])


def platform_points(plat, pose):
    x, y, phi = pose
    c, s = np.cos(phi), np.sin(phi)
    return np.array([x, y]) + np.asarray(plat, float) @ np.array([[c, -s], [s, c]]).T


def circle_intersections(c1, r1, c2, r2):
    """Both points where the circle about c1 of radius r1 meets the one about c2 of radius r2
    (left of c1 -> c2 first); [] if they do not meet."""
    c1, c2 = np.asarray(c1, float), np.asarray(c2, float)
    d = np.linalg.norm(c2 - c1)
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h2 = r1 * r1 - a * a
    if h2 < 0:
        return []
    e = (c2 - c1) / d
    n = np.array([-e[1], e[0]])
    m = c1 + a * e
    return [m + np.sqrt(h2) * n, m - np.sqrt(h2) * n]


def inverse_kinematics(base, plat, proximal, distal, pose, branches):
    """q_k of the pose (x, y, phi), each leg's elbow on the branch ``branches[k]`` (0: left of
    A_k -> B_k, 1: right)."""
    b = platform_points(plat, pose)
    q = []
    for k in range(3):
        c = circle_intersections(base[k], proximal, b[k], distal)[branches[k]]
        q.append(np.arctan2(c[1] - base[k][1], c[0] - base[k][0]))
    return np.array(q)


def direct_kinematics(base, plat, proximal, distal, q):
    """Every real pose (x, y, phi) at the crank angles ``q`` (the 3-RPR polynomial)."""
    return numpy_direct_kinematics([distal**2] * 3, elbows(base, proximal, q), plat)[1]


def pose(base, plat, proximal, distal, q, guess):
    """The pose at ``q`` by Newton from ``guess``."""
    return numpy_pose(np.full(3, distal**2), guess, elbows(base, proximal, q), plat)
