"""An independent NumPy solution of the planar 3-RPR's direct kinematics (no casadi_pm):
the degree-6 polynomial in tan(phi / 2) and a Newton pose solver, for the tests of the
planar_3rpr family (tests/oracles/test_planar_3rpr.py, tests/regression/test_planar_3rpr_result.py).

ALIAS library manual (J-P. Merlet, INRIA, COPRIN project), the 3-RPR direct kinematics
example: base points A = (0,0), (10,0), (3,10), platform points B = (0,0), (4,0), (2,2),
squared leg lengths 50, 26, 25; exactly two real solutions (x, y, theta):
(5, 5, 0) and (3.369707132, 6.216516219, -0.8067834380).
"""

import numpy as np
from numpy.polynomial import Polynomial as P

BASE = [[0, 0], [10, 0], [3, 10]]  # ALIAS manual (Merlet, INRIA), 3-RPR example
PLATFORM = [[0, 0], [4, 0], [2, 2]]  # ALIAS manual
SQUARED_LENGTHS = [50.0, 26.0, 25.0]  # ALIAS manual
ALIAS_SOLUTIONS = [(5.0, 5.0, 0.0), (3.369707132, 6.216516219, -0.8067834380)]  # ALIAS manual: the two real ones


def numpy_legs(x, y, phi, base=BASE, plat=PLATFORM):
    """Leg vectors A_k -> B_k of the platform pose (x, y, phi), in NumPy."""
    c, s = np.cos(phi), np.sin(phi)
    rot = np.array([[c, -s], [s, c]])
    return np.array([x, y]) + np.asarray(plat, float) @ rot.T - np.asarray(base, float)


def numpy_direct_kinematics(sq, base=BASE, plat=PLATFORM):
    """All complex solutions of the 3-RPR direct kinematics as roots of one polynomial in
    t = tan(phi / 2), independent of the package.  Leg k: |X + R b_k - a_k|^2 = rho_k^2; legs
    2 and 3 minus leg 1 are linear in X = (x, y) (Cramer), leg 1 then gives a polynomial in
    (cos phi, sin phi); with cos = (1 - t^2)/W, sin = 2t/W, W = 1 + t^2 its W^3 factor (the
    circular points) divides out, leaving degree 6.  Returns (complex roots, real (x, y, phi))."""
    a, b = np.asarray(base, float), np.asarray(plat, float)
    c, s, w = P([1, 0, -1]), P([0, 2]), P([1, 0, 1])
    u = [c * b[k, 0] - s * b[k, 1] - w * a[k, 0] for k in range(3)]  # W (R b_k - a_k)_x
    v = [s * b[k, 0] + c * b[k, 1] - w * a[k, 1] for k in range(3)]  # W (R b_k - a_k)_y
    # W (|R b_k - a_k|^2 - rho_k^2), with |R b - a|^2 = |b|^2 + |a|^2 - 2 a.(R b)
    n = [
        w * (b[k] @ b[k] + a[k] @ a[k] - sq[k]) - 2 * (a[k, 0] * (u[k] + w * a[k, 0]) + a[k, 1] * (v[k] + w * a[k, 1]))
        for k in range(3)
    ]
    # legs 2, 3 minus leg 1, times W: 2 x (U_k - U_1) + 2 y (V_k - V_1) = -(N_k - N_1)
    m = [[2 * (u[k] - u[0]), 2 * (v[k] - v[0])] for k in (1, 2)]
    r = [-(n[k] - n[0]) for k in (1, 2)]
    det = m[0][0] * m[1][1] - m[0][1] * m[1][0]
    nx = r[0] * m[1][1] - m[0][1] * r[1]  # x = nx / det
    ny = m[0][0] * r[1] - r[0] * m[1][0]  # y = ny / det
    # leg 1: (x + U_1/W)^2 + (y + V_1/W)^2 = rho_1^2, times (det W)^2: degree 12
    poly = (nx * w + u[0] * det) ** 2 + (ny * w + v[0] * det) ** 2 - sq[0] * (det * w) ** 2
    while poly.degree() > 6:
        quo, rem = divmod(poly, w)
        if np.max(np.abs(rem.coef)) > 1e-9 * np.max(np.abs(poly.coef)):
            break
        poly = quo
    roots = poly.roots()
    real = []
    for t in roots[np.abs(roots.imag) < 1e-7].real:
        d = det(t)
        real.append((nx(t) / d, ny(t) / d, 2 * np.arctan(t)))
    return roots, sorted(real)


def numpy_pose(sq, guess, base=BASE, plat=PLATFORM):
    """(x, y, phi) by Newton on the three squared leg lengths, in NumPy, from ``guess``."""
    x = np.array(guess, float)
    for _ in range(50):
        legs = numpy_legs(*x, base, plat)
        f = np.sum(legs**2, axis=1) - sq
        c, s = np.cos(x[2]), np.sin(x[2])
        db = np.asarray(plat, float) @ np.array([[-s, -c], [c, -s]]).T  # d(R b)/dphi
        jac = 2 * np.column_stack([legs[:, 0], legs[:, 1], np.sum(legs * db, axis=1)])
        x = x - np.linalg.solve(jac, f)
        if np.max(np.abs(f)) < 1e-13:
            break
    return x
