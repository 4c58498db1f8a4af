"""The rotary Delta's forward kinematics in closed form, in NumPy (no casadi_pm): the
platform centre t is where three spheres meet, of radius ``rod`` about the elbows moved
in by the platform radius, C_k = E_k - platform_radius u_k (|E_k - P_k| = rod with
P_k = t + platform_radius u_k, u_k = (cos gamma_k, sin gamma_k, 0)).  The geometry is
the one casadi_pm/spec/delta.py documents: motor B_k = base_radius u_k, crank about the
tangent a_k, E_k = B_k + crank (cos q_k u_k - sin q_k z) (q_k > 0 downwards)."""

import numpy as np

GAMMA = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])


def sphere_centres(q, base_radius, platform_radius, crank, gamma=GAMMA):
    u = np.column_stack([np.cos(gamma), np.sin(gamma), np.zeros(3)])
    elbows = base_radius * u + crank * (np.cos(q)[:, None] * u - np.sin(q)[:, None] * np.array([0, 0, 1.0]))
    return elbows - platform_radius * u


def three_spheres(centres, radius):
    """Both intersection points of three spheres of equal ``radius`` (trilateration in the
    frame of the centres: e_x towards C_2, e_y in their plane, e_z normal), lowest z first."""
    c1, c2, c3 = centres
    ex = (c2 - c1) / np.linalg.norm(c2 - c1)
    i = ex @ (c3 - c1)
    ey = c3 - c1 - i * ex
    ey /= np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    d, j = np.linalg.norm(c2 - c1), ey @ (c3 - c1)
    x = d / 2  # equal radii: r^2 - r^2 + d^2 over 2d
    y = (i * i + j * j - 2 * i * x) / (2 * j)
    h2 = radius**2 - x * x - y * y
    if h2 < 0:
        return []
    h = np.sqrt(h2)
    pts = [c1 + x * ex + y * ey + s * h * ez for s in (-1.0, 1.0)]
    return sorted(pts, key=lambda p: p[2])


def inverse(t, base_radius, platform_radius, crank, rod, gamma=GAMMA):
    """Both crank angles of each arm placing the platform centre at ``t`` (3 x 2; NaN where
    the rods cannot reach): |E_k(q) - (t + platform_radius u_k)| = rod with
    E_k = B_k + crank (cos q u_k - sin q z), i.e. A cos q + B sin q = C, solved by the
    half-angle tangent s = tan(q / 2): (C + A) s^2 - 2 B s + (C - A) = 0."""
    out = np.full((3, 2), np.nan)
    for k, g in enumerate(gamma):
        u = np.array([np.cos(g), np.sin(g), 0.0])
        d = np.asarray(t, float) + platform_radius * u - base_radius * u
        a, b = 2 * crank * (d @ u), -2 * crank * d[2]
        c = crank**2 + d @ d - rod**2
        disc = b * b - c * c + a * a
        if disc < 0:
            continue
        roots = [(b + s * np.sqrt(disc)) / (c + a) for s in (1.0, -1.0)]
        out[k] = [2 * np.arctan(s) for s in roots]
    return out
