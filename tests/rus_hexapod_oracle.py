"""The 6-RUS rotary hexapod's kinematics in plain NumPy (no casadi_pm), from the geometry
casadi_pm/spec/rus_hexapod.py documents (angles here in radians):

    motor    B_k = base_radius (cos g_k, sin g_k, 0),  g_k = c_k + side_k base_half_angle
    crank    C_k = B_k + crank (cos q_k u_k + sin q_k z),  u_k = cos d_k r_k + sin d_k t_k,
             d_k = side_k (pi/2 - crank_beta)  (r_k radial, t_k tangent at g_k)
    platform P_k = t + R p_k,  p_k = platform_radius (cos h_k, sin h_k, 0)
    rod      |P_k - C_k| = rod

Inverse kinematics in closed form (a cos q + b sin q = c per leg); forward kinematics by
Newton on the six rod equations (pose = t and a rotation vector)."""

import numpy as np

# (centre deg, side) of the motor and of the platform joint, leg by leg (the zig-zag)
LAYOUT = (((0, -1), (-60, 1)), ((0, 1), (60, -1)), ((120, -1), (60, 1)))
LAYOUT += (((120, 1), (180, -1)), ((240, -1), (180, 1)), ((240, 1), (300, -1)))
Z = np.array([0.0, 0.0, 1.0])


def geometry(base_radius, platform_radius, crank, rod, base_half_angle, platform_half_angle, crank_beta=0.0):
    """(B (6, 3), u (6, 3), p (6, 3) in the platform frame, crank, rod)."""
    B, U, P = [], [], []
    for (cb, sb), (cp, sp) in LAYOUT:
        g = np.radians(cb) + sb * base_half_angle
        r, t = np.array([np.cos(g), np.sin(g), 0.0]), np.array([-np.sin(g), np.cos(g), 0.0])
        d = sb * (np.pi / 2 - crank_beta)
        B.append(base_radius * r)
        U.append(np.cos(d) * r + np.sin(d) * t)
        h = np.radians(cp) + sp * platform_half_angle
        P.append(platform_radius * np.array([np.cos(h), np.sin(h), 0.0]))
    return np.array(B), np.array(U), np.array(P), crank, rod


def rotation(rotvec):
    """Rodrigues: the rotation of angle |w| about w."""
    w = np.asarray(rotvec, float)
    a = np.linalg.norm(w)
    if a < 1e-15:
        return np.eye(3)
    k = w / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def euler_zyx(phi, psi, theta):
    """R = Rz(phi) Ry(theta) Rx(psi): casadi_pm's zyx convention (phi about z, theta about y, psi about x)."""
    cz, sz, cy, sy, cx, sx = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def crank_tips(geo, q):
    B, U, _, crank, _ = geo
    q = np.asarray(q, float)[:, None]
    return B + crank * (np.cos(q) * U + np.sin(q) * Z)


def residual(geo, q, t, R):
    """|P_k - C_k| - rod, k = 1..6."""
    P = np.asarray(t, float) + geo[2] @ np.asarray(R, float).T
    return np.linalg.norm(P - crank_tips(geo, q), axis=1) - geo[4]


def ik(geo, t, R):
    """Both crank angles of every leg holding the platform at (t, R): (6, 2), the branch
    atan2(b, a) - acos(...) first; NaN where the leg cannot reach."""
    B, U, p, crank, rod = geo
    d = np.asarray(t, float) + p @ np.asarray(R, float).T - B
    a, b = 2 * crank * np.einsum("ij,ij->i", d, U), 2 * crank * d[:, 2]
    c = np.einsum("ij,ij->i", d, d) + crank**2 - rod**2
    with np.errstate(invalid="ignore"):
        w = np.arccos(c / np.hypot(a, b))
    base = np.arctan2(b, a)
    return np.column_stack([base - w, base + w])


def fk(geo, q, t0, R0=None, iterations=50):
    """(t, R) from the guess (t0, R0) by damped Newton on the rod equations (central-difference
    Jacobian in t and a rotation vector applied on the left)."""
    t, R = np.asarray(t0, float).copy(), np.eye(3) if R0 is None else np.asarray(R0, float).copy()
    h = 1e-7
    for _ in range(iterations):
        f = residual(geo, q, t, R)
        if np.max(np.abs(f)) < 1e-12:
            break
        J = np.zeros((6, 6))
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            plus = residual(geo, q, t + e[:3], rotation(e[3:]) @ R)
            minus = residual(geo, q, t - e[:3], rotation(-e[3:]) @ R)
            J[:, j] = (plus - minus) / (2 * h)
        step = np.linalg.lstsq(J, -f, rcond=None)[0]
        lam = 1.0  # halved until |f| falls (the guess may be far)
        while lam > 1e-6:
            cand = t + lam * step[:3], rotation(lam * step[3:]) @ R
            if np.linalg.norm(residual(geo, q, *cand)) < np.linalg.norm(f):
                break
            lam /= 2
        t, R = cand
    return t, R
