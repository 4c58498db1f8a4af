"""The planar 3-RPR family (model: planar_3rpr, spec/planar_3rpr.py) against ALIAS's example
and an independent NumPy solution of its direct kinematics.

ALIAS library manual (J-P. Merlet, INRIA, COPRIN project), the 3-RPR direct kinematics
example: base points A = (0,0), (10,0), (3,10), platform points B = (0,0), (4,0), (2,2),
squared leg lengths 50, 26, 25; exactly two real solutions (x, y, theta):
(5, 5, 0) and (3.369707132, 6.216516219, -0.8067834380).
"""

import numpy as np
import pytest
from numpy.polynomial import Polynomial as P

import casadi_pm
from casadi_pm.errors import AssemblyError
from casadi_pm.model import build_model
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import planar_3rpr

BASE = [[0, 0], [10, 0], [3, 10]]  # ALIAS manual (Merlet, INRIA), 3-RPR example
PLATFORM = [[0, 0], [4, 0], [2, 2]]  # ALIAS manual
SQUARED_LENGTHS = [50.0, 26.0, 25.0]  # ALIAS manual
ALIAS_SOLUTIONS = [(5.0, 5.0, 0.0), (3.369707132, 6.216516219, -0.8067834380)]  # ALIAS manual: the two real ones


def alias_problem(**extra):
    data = {
        "name": "alias_3rpr",
        "model": "planar_3rpr",
        "planar_3rpr": {"base": BASE, "platform": PLATFORM},
        "poses": [{"q": [float(np.sqrt(v)) for v in SQUARED_LENGTHS]}],
        "assembly": {"seed": 1, "starts": 200},
    }
    data.update(extra)
    return data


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


def test_numpy_oracle_finds_aliases_two_real_solutions():
    """The oracle itself: 6 complex solutions, exactly the two real ones ALIAS gives."""
    roots, real = numpy_direct_kinematics(SQUARED_LENGTHS)
    assert len(roots) == 6
    assert len(real) == 2
    for x, y, phi in real:
        assert np.allclose(np.sum(numpy_legs(x, y, phi) ** 2, axis=1), SQUARED_LENGTHS, atol=1e-9)
    assert np.allclose(real, sorted(ALIAS_SOLUTIONS), atol=1e-8)


def modes_of(problem):
    result = casadi_pm.analyze(problem)
    return sorted(
        (m.platform_point[0], m.platform_point[1], m.euler.phi) for m in result.poses[0].initial.modes
    ), result


@pytest.mark.parametrize("loops", ["declared", "bare"])
def test_analysis_finds_exactly_aliases_two_modes(monkeypatch, loops):
    """The analysis's mode enumeration finds two modes, ALIAS's two real solutions (the
    oracle says there are no others); with bare-list loops the rank check reduces the 12
    equations to the same 6."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = alias_problem()
    if loops == "bare":
        data = planar_3rpr.expand(data)
        data["loops"] = [loop["matrices"] for loop in data["loops"]]
    problem = casadi_pm.load_problem(data)
    model = build_model(problem)
    assert model.closure.numel() == 6
    assert {lab.rsplit(" ", 1)[1] for lab in model.closure_labels} == {"t_x", "t_y", "g_z"}
    modes, result = modes_of(problem)
    _, oracle = numpy_direct_kinematics(SQUARED_LENGTHS)
    assert len(modes) == len(oracle) == 2
    assert np.allclose(modes, oracle, atol=1e-8)
    for m in result.poses[0].initial.modes:
        assert m.loop_product_error < 1e-10  # the dropped equations hold too: every 4x4 product is I
        assert abs(m.platform_point[2]) < 1e-12 and abs(m.euler.psi) < 1e-12 and abs(m.euler.theta) < 1e-12


def test_direct_kinematics_from_different_starts(monkeypatch):
    """Newton from scattered joint values converges to one of the two, and both are reached."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    analyzer = Analyzer(casadi_pm.load_problem(alias_problem()))
    kin, p = analyzer.kin, np.asarray(analyzer.problem.design_initial)
    q = np.sqrt(SQUARED_LENGTHS)
    rng = np.random.default_rng(3)
    found = []
    for _ in range(40):
        try:
            conf = kin.solve_fk(q, p, rng.uniform(-np.pi, np.pi, 6))
        except AssemblyError:
            continue
        point, _, euler = kin.pose(conf.theta, conf.q, p)[:3]
        pose = (point[0], point[1], euler[0])
        assert min(np.max(np.abs(np.subtract(pose, s))) for s in ALIAS_SOLUTIONS) < 1e-8
        found.append(int(np.argmin([np.max(np.abs(np.subtract(pose, s))) for s in ALIAS_SOLUTIONS])))
    assert set(found) == {0, 1}


def numpy_pose(sq, guess):
    """(x, y, phi) by Newton on the three squared leg lengths, in NumPy, from ``guess``."""
    x = np.array(guess, float)
    for _ in range(50):
        legs = numpy_legs(*x)
        f = np.sum(legs**2, axis=1) - sq
        c, s = np.cos(x[2]), np.sin(x[2])
        db = np.asarray(PLATFORM, float) @ np.array([[-s, -c], [c, -s]]).T  # d(R b)/dphi
        jac = 2 * np.column_stack([legs[:, 0], legs[:, 1], np.sum(legs * db, axis=1)])
        x = x - np.linalg.solve(jac, f)
        if np.max(np.abs(f)) < 1e-13:
            break
    return x


def test_jacobian_against_finite_differences(monkeypatch):
    """d(X, Y, phi)/d(rho) of each mode against central differences of the NumPy pose
    solver in the leg lengths; the rows outside platform.dof (Z, psi, theta) are zero."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    _, result = modes_of(casadi_pm.load_problem(alias_problem()))
    rho, h = np.sqrt(SQUARED_LENGTHS), 1e-6
    for m in result.poses[0].initial.modes:
        jac = np.asarray(m.jacobian)
        start = (m.platform_point[0], m.platform_point[1], m.euler.phi)
        fd = np.zeros((3, 3))
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            fd[:, i] = (numpy_pose((rho + step) ** 2, start) - numpy_pose((rho - step) ** 2, start)) / (2 * h)
        assert np.allclose(jac[[0, 1, 3], :], fd, atol=1e-6, rtol=1e-6)
        assert np.allclose(jac[[2, 4, 5], :], 0.0, atol=1e-12)


def test_general_geometry_modes_match_the_oracle(monkeypatch):
    """Away from ALIAS's special case (A_1 = B_1 = 0): every real root of the oracle's
    polynomial is a mode of the analysis and no mode is missing or extra."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    base, plat, sq = [[0, 0], [10, 0], [3, 10]], [[1, 0.5], [4, 0], [2, 2]], [40.0, 30.0, 20.0]
    data = alias_problem(planar_3rpr={"base": base, "platform": plat}, poses=[{"q": np.sqrt(sq).tolist()}])
    modes, _ = modes_of(casadi_pm.load_problem(data))
    roots, oracle = numpy_direct_kinematics(sq, base, plat)
    assert len(roots) == 6 and len(oracle) >= 1
    assert len(modes) == len(oracle)
    assert np.allclose(modes, oracle, atol=1e-8)
