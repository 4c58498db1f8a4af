"""A small local minimiser over the unit box, for the box search's local maximisations
(design/box_exchange.py, step 3).

The box search minimises a smooth function of at most 6 unit coordinates from a handful of
starts per round, with its exact gradient.  scipy's L-BFGS-B did this, but importing
``scipy.optimize`` costs 0.23-0.37 s CPU (measured on the 2-core machine: the docstrings
of every scipy.optimize/linalg/special/fft routine are parsed at import), about an eighth of
the whole H-811 box exchange, for a problem of six variables.  This is the projected BFGS
method of Bertsekas ("Projected Newton methods for optimization problems with simple
constraints", SIAM J. Control Optim. 20, 1982) in its plainest form:

* the bound-active set: coordinates on a bound whose gradient points out of the box;
* the direction: minus the inverse-Hessian estimate times the gradient on the other
  coordinates (the active ones stay put), steepest descent if that is not a descent
  direction;
* Armijo backtracking along the projected path ``clip(u + t d, 0, 1)``;
* the BFGS update of the inverse-Hessian estimate when the curvature s.y is positive;
* the stops of L-BFGS-B's defaults: the projected gradient's largest component at most
  :data:`PGTOL`, or a relative decrease of f at most :data:`FTOL`, or :data:`MAX_ITER`
  iterations.

The result is a local minimiser's evidence, as L-BFGS-B's was: the interval certificate
(casadi_pm/certify) is the proof, so nothing here needs to be globally right.
"""

from __future__ import annotations

from typing import Callable, Tuple

import numpy as np

PGTOL = 1e-5  # L-BFGS-B's default pgtol
FTOL = 2.220446049250313e-09  # L-BFGS-B's default ftol (factr 1e7 times machine epsilon)
MAX_ITER = 200
ARMIJO = 1e-4
MIN_STEP = 1e-12


def _projected_gradient(u, g) -> np.ndarray:
    """The gradient with the components that would leave the box zeroed."""
    pg = g.copy()
    pg[(u <= 0.0) & (g > 0.0)] = 0.0
    pg[(u >= 1.0) & (g < 0.0)] = 0.0
    return pg


def minimize_unit_box(fun: Callable[[np.ndarray], Tuple[float, np.ndarray]], u0) -> np.ndarray:
    """A local minimiser of ``fun(u) -> (f, df/du)`` over ``0 <= u <= 1`` from ``u0``."""
    u = np.clip(np.asarray(u0, float), 0.0, 1.0)
    f, g = fun(u)
    n = u.size
    h = np.eye(n)  # inverse-Hessian estimate
    for _ in range(MAX_ITER):
        pg = _projected_gradient(u, g)
        if not np.all(np.isfinite(pg)) or np.max(np.abs(pg), initial=0.0) <= PGTOL:
            break
        free = pg != 0.0
        d = np.zeros(n)
        d[free] = -h[np.ix_(free, free)] @ g[free]
        slope = float(g @ d)
        if not slope < 0.0:  # not a descent direction: steepest descent, fresh estimate
            h = np.eye(n)
            d = -pg
        t = 1.0
        while True:
            trial = np.clip(u + t * d, 0.0, 1.0)
            ft, gt = fun(trial)
            if np.isfinite(ft) and ft <= f + ARMIJO * float(g @ (trial - u)):
                break
            t *= 0.5
            if t < MIN_STEP:
                return u
        s, y = trial - u, gt - g
        sy = float(s @ y)
        if sy > 1e-12 * float(np.linalg.norm(s) * np.linalg.norm(y)):
            rho = 1.0 / sy
            v = np.eye(n) - rho * np.outer(s, y)
            h = v @ h @ v.T + rho * np.outer(s, s)
        decrease = f - ft
        u, f, g = trial, ft, gt
        if decrease <= FTOL * max(abs(f), abs(f + decrease), 1.0):
            break
    return u
