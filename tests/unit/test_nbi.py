"""Normal boundary intersection's transcription (casadi_pm/design/nbi.py) on a tiny CasADi NLP
whose front is known in closed form and non-convex: min-max objectives f1 = |x|,
f2 = max(|1 - x^2|, |(1 - x^2) / 2|) on 0 <= x <= 1, front f2 = 1 - f1^2 (concave: a
weighted sum finds only its ends).  Anchors (0, 1) and (1, 0), utopia (0, 0), Phi = [[0, 1],
[1, 0]], n = -(1, 1): the point of beta = (b1, b2) solves b1 - t = 1 - (b2 - t)^2, so its
f1 = u = (-1 + sqrt(1 + 8 b2)) / 2 (Das & Dennis 1998 by hand)."""

import casadi as ca
import numpy as np
import pytest

from casadi_pm.design import nbi
from casadi_pm.design.epigraph import Epigraph


def _entries(x):
    return ca.vertcat(x), ca.vertcat(1 - x**2, 0.5 * (1 - x**2))


def _solve(minimise: int, bound=None, x0=0.5):
    """min s s.t. |e_minimise| <= s (the epigraph), and with ``bound`` = (a, c) NBI's rows on
    the other objective; (x, s, IPOPT status, its KKT dual infeasibility)."""
    x, s = ca.SX.sym("x"), ca.SX.sym("s")
    e1, e2 = _entries(x)
    own, other = (e1, e2) if minimise == 1 else (e2, e1)
    g, lb, ub = Epigraph.rows(own, s)
    if bound is not None:
        rows, rlb, rub = nbi.bound_rows(other, s, *bound)
        g, lb, ub = ca.vertcat(g, rows), lb + rlb, ub + rub
    solver = ca.nlpsol(
        "tiny_nbi",
        "ipopt",
        {"x": ca.vertcat(x, s), "f": s, "g": g},
        {"print_time": False, "ipopt.print_level": 0, "ipopt.tol": 1e-12},
    )
    sol = solver(x0=[x0, 2.0], lbx=[0, -10], ubx=[1, 10], lbg=lb, ubg=ub)
    st = solver.stats()
    return float(sol["x"][0]), float(sol["x"][1]), st["return_status"], st["iterations"]["inf_du"][-1]


def _values(x):
    return abs(x), max(abs(1 - x**2), abs(0.5 * (1 - x**2)))


def test_nbi_points_lie_on_the_closed_form_non_convex_front():
    x1, _, st1, _ = _solve(1, x0=0.7)
    x2, _, st2, _ = _solve(2, x0=0.3)
    assert st1 == st2 == "Solve_Succeeded"
    a1, a2 = _values(x1), _values(x2)
    assert a1 == pytest.approx((0, 1), abs=1e-8) and a2 == pytest.approx((1, 0), abs=1e-8)
    u = nbi.utopia(a1, a2)
    assert u.f_star == pytest.approx((0, 0), abs=1e-8) and u.span == pytest.approx((1, 1), abs=1e-8)
    assert u.normal == pytest.approx([-1, -1], abs=1e-8)
    x = x1
    f1s = []
    for b1 in nbi.betas(9):
        a, c = nbi.line_bound(u, b1)
        x, s, status, inf_du = _solve(1, (a, c), x0=x)  # warm-started from the previous point
        assert status == "Solve_Succeeded" and inf_du < 1e-9
        f = _values(x)
        b2 = 1 - b1
        ref = (-1 + np.sqrt(1 + 8 * b2)) / 2
        assert f[0] == pytest.approx(ref, abs=1e-8) and s == pytest.approx(ref, abs=1e-8)
        assert f[1] == pytest.approx(1 - ref**2, abs=1e-8)
        # on the quasi-normal through the point's foot: Phi beta + t n = F - F*
        t = nbi.t_of(u, b1, f[0])
        assert np.allclose(nbi.reference(u, b1) + t * u.normal, f, atol=1e-8)
        assert nbi.normal_residual(u, b1, f) < 1e-8
        assert t < 0  # the concave front lies beyond the utopia line, away from the utopia point
        f1s.append(f[0])
    assert all(b > a for a, b in zip(f1s, f1s[1:]))  # monotone from anchor 1 to anchor 2


def test_the_front_is_non_convex_a_weighted_sum_finds_only_its_ends():
    """The reason for NBI: min w f1 + (1 - w) f2 = w x + (1 - w)(1 - x^2) is concave in x, so
    every weight's minimiser is an end of [0, 1] (checked on a fine grid, no solver)."""
    xs = np.linspace(0, 1, 2001)
    for w in np.linspace(0.05, 0.95, 19):
        best = xs[np.argmin(w * xs + (1 - w) * (1 - xs**2))]
        assert best in (0.0, 1.0)


def test_a_dominated_equality_point_is_found_off_the_normal_as_reported():
    """The second row kept as <= (module docstring): a bound looser than the front is slack,
    the point better than the equality's, and normal_residual says how far off the line."""
    u = nbi.two(1.0, 1.0)
    # b1 = 0.5, f1 = 0.5: t = 0, the foot (0.5, 0.5) itself; f2 = 0.25 is below the line's 0.5 (slack)
    assert nbi.normal_residual(u, 0.5, (0.5, 0.5)) == pytest.approx(0.0)
    assert nbi.normal_residual(u, 0.5, (0.5, 0.25)) == pytest.approx(0.25)
    assert nbi.degenerate(nbi.utopia((1.0, 2.0), (1.0, 1.0)))
    assert not nbi.degenerate(u) and nbi.betas(5) == pytest.approx([0.75, 0.5, 0.25])


def test_the_simplex_lattice_is_a_snake_with_the_anchors_at_its_ends_and_corner():
    m, lattice = nbi.simplex(12)  # 10 points of 3 divisions (15 would need 4)
    assert m == 3 and len(lattice) == 10 and len(set(lattice)) == 10
    assert all(sum(b) == pytest.approx(1) and min(b) >= 0 for b in lattice)
    assert nbi.anchor_indices(lattice) == [0, 3, 9]
    steps = [np.abs(np.subtract(a, b)).max() for a, b in zip(lattice, lattice[1:])]
    assert max(steps) == pytest.approx(1 / 3)  # each point a lattice neighbour of the one before


def test_three_objective_bounds_put_the_point_on_its_normal():
    """Hand-made anchors (1, 4, 3), (3, 0, 5), (2, 6, 1): F* = (1, 0, 1); a point F on the line
    F* + Phi beta + t n meets every bound a_k + c_k f1 with equality."""
    u = nbi.utopia((1, 4, 3), (3, 0, 5), (2, 6, 1))
    assert u.f_star == (1, 0, 1) and np.allclose(u.matrix, [[0, 2, 1], [4, 0, 6], [2, 4, 0]])
    beta, t = np.array([0.2, 0.5, 0.3]), 0.4
    f = nbi.reference(u, beta) + t * u.normal
    assert nbi.t_of(u, beta, f[0]) == pytest.approx(t)
    for (a, c), fk in zip(nbi.line_bounds(u, beta), f[1:]):
        assert a + c * f[0] == pytest.approx(fk)
    assert nbi.normal_residual(u, beta, f) == pytest.approx(0, abs=1e-12)
