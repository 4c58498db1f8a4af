"""design/box_minimize.py: the box search's projected BFGS against minima known another way."""

import itertools

import numpy as np

from casadi_pm.design.box_minimize import PGTOL, minimize_unit_box


def _quadratic(q, c):
    def fun(u):
        r = u - c
        return 0.5 * float(r @ q @ r), q @ r

    return fun


def test_separable_quadratic_lands_on_the_clipped_centre():
    # separable: the box minimiser is the unconstrained one clipped coordinate by coordinate
    q = np.diag([1.0, 4.0, 0.25, 9.0, 2.0, 1e-2])
    c = np.array([0.3, 1.7, -0.4, 0.55, 1.0, 0.9])
    u = minimize_unit_box(_quadratic(q, c), np.full(6, 0.5))
    np.testing.assert_allclose(u, np.clip(c, 0, 1), atol=1e-5)


def test_coupled_quadratic_meets_the_kkt_conditions_and_beats_a_dense_grid():
    rng = np.random.default_rng(3)
    m = rng.normal(size=(3, 3))
    q = m @ m.T + 0.1 * np.eye(3)
    c = np.array([1.4, -0.3, 0.6])
    fun = _quadratic(q, c)
    u = minimize_unit_box(fun, np.array([0.9, 0.9, 0.1]))
    f, g = fun(u)
    # KKT over the box: zero gradient off the bounds, the gradient pointing out on them
    assert np.all((u > 0) & (u < 1) | np.isclose(u, 0) | np.isclose(u, 1))
    for ui, gi in zip(u, g):
        if 1e-9 < ui < 1 - 1e-9:
            assert abs(gi) <= 10 * PGTOL
        elif ui <= 1e-9:
            assert gi >= -10 * PGTOL
        else:
            assert gi <= 10 * PGTOL
    grid = np.linspace(0, 1, 41)
    best = min(fun(np.array(p))[0] for p in itertools.product(grid, grid, grid))
    assert f <= best + 1e-12


def test_rosenbrock_in_the_box():
    # minimum (1, 1) of the Rosenbrock function is the box's corner; from the far corner
    def fun(u):
        x, y = u
        f = (1 - x) ** 2 + 100 * (y - x * x) ** 2
        return f, np.array([-2 * (1 - x) - 400 * x * (y - x * x), 200 * (y - x * x)])

    u = minimize_unit_box(fun, np.array([0.0, 1.0]))
    np.testing.assert_allclose(u, [1.0, 1.0], atol=1e-3)
