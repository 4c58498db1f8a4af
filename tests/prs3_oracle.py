"""The 3-PRS's kinematics in plain NumPy (no casadi_pm), from the geometry
casadi_pm/spec/prs3.py documents (angles in radians):

    rail     B_k = base_radius u_k,  d_k = sin(rail_angle) u_k + cos(rail_angle) z
    slider   S_k = B_k + q_k d_k,  its revolute about a_k = z x u_k
    platform P_k = t + R p_k,  p_k = platform_radius u_k,  R = Rz(phi) Ry(theta) Rx(psi)
    leg      (P_k - B_k) . a_k = 0,   |P_k - S_k| = rod

Inverse kinematics in closed form (the slider below the spherical joint: the smaller root
of the quadratic in q_k); forward kinematics by Newton on the six leg equations in the
pose (x, y, z, phi, psi, theta)."""

import numpy as np
from rus_hexapod_oracle import euler_zyx  # the same NumPy zyx rotation, one copy

GAMMA = np.radians([0.0, 120.0, 240.0])
Z = np.array([0.0, 0.0, 1.0])


def geometry(base_radius, platform_radius, rod, rail_angle=0.0, gamma=GAMMA):
    """(B, d, a, p, rod): rail feet, rail directions, revolute axes, platform points (3, 3) each."""
    u = np.column_stack([np.cos(gamma), np.sin(gamma), np.zeros(3)])
    a = np.cross(Z, u)
    d = np.sin(rail_angle) * u + np.cos(rail_angle) * Z
    return base_radius * u, d, a, platform_radius * u, rod


def platform_points(geo, pose):
    """P_k (3, 3) of the pose (x, y, z, phi, psi, theta)."""
    _, _, _, p, _ = geo
    return np.asarray(pose[:3], float) + p @ euler_zyx(*pose[3:]).T


def leg_equations(geo, pose, q):
    """The six leg equations (the three plane conditions, then the three rod lengths squared minus rod^2)."""
    B, d, a, _, rod = geo
    P = platform_points(geo, pose)
    plane = np.sum((P - B) * a, axis=1)
    rods = np.sum((P - B - np.asarray(q, float)[:, None] * d) ** 2, axis=1) - rod**2
    return np.concatenate([plane, rods])


def inverse_kinematics(geo, pose):
    """q_k of a pose (which must satisfy the plane conditions): |w - q d| = rod, w = P_k - B_k."""
    B, d, _, _, rod = geo
    w = platform_points(geo, pose) - B
    wd = np.sum(w * d, axis=1)
    return wd - np.sqrt(wd**2 - np.sum(w * w, axis=1) + rod**2)


def forward_kinematics(geo, q, guess):
    """The pose (x, y, z, phi, psi, theta) at slider travels ``q``: Newton from ``guess``
    (central-difference Jacobian of :func:`leg_equations`)."""
    x = np.array(guess, float)
    for _ in range(60):
        f = leg_equations(geo, x, q)
        if np.max(np.abs(f)) < 1e-10 * geo[4] ** 2:
            break
        jac = np.zeros((6, 6))
        for i in range(6):
            h = np.zeros(6)
            h[i] = 1e-7 * max(1.0, abs(x[i]))
            jac[:, i] = (leg_equations(geo, x + h, q) - leg_equations(geo, x - h, q)) / (2 * h[i])
        x = x - np.linalg.solve(jac, f)
    return x
