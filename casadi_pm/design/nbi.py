"""Normal boundary intersection (Das & Dennis 1998, "Normal-Boundary Intersection: A New
Method for Generating the Pareto Surface in Nonlinear Multicriteria Optimization Problems",
SIAM J. Optim. 8(3), 631-657) for a two-objective front of min-max objectives.

The anchors x1*, x2* minimise each objective alone; F* = (f1(x1*), f2(x2*)) is the utopia
point and the pay-off matrix, shifted by F*, is Phi = [[0, D1], [D2, 0]] with
D1 = f1(x2*) - f1*, D2 = f2(x1*) - f2*.  For beta = (b1, 1 - b1) the point F* + Phi beta lies
on the utopia line (the segment between the shifted anchors, b1 = 1 at anchor 1) and
n = -Phi e the quasi-normal towards the utopia point.  NBI's subproblem is

    max t  s.t.  Phi beta + t n = F(x) - F*,   the problem's own constraints.

Here f_i = max_j |e_ij| over every pose, minimised through an epigraph variable s >= |e_1j|
(:mod:`.epigraph`).  The first row, s = f1* + D1 (b2 - t), gives t = b2 - (s - f1*) / D1, so
max t is min s: the NLP keeps its objective.  The second row becomes the bound
max_j |e_2j| <= a + c s with c = D2 / D1 and a = f2* + D2 (b1 - b2) - c f1*, i.e. objective
2's bound travels along the line instead of a fixed eps, and the same pose block carries it
(c enters the rows, a is their bound: :func:`bound_rows`).  The second equality is kept as
``<=`` (as the epigraph keeps the first): where the equality's point is dominated the
inequality finds a point at least as good in both, off the normal line; every point records
how far it is from that line (:func:`normal_residual`), 0 at a point on it.

Unlike the epsilon constraint's even steps in objective 2, the points are evenly spread
along the utopia line, so a front that bends sharply (or a non-convex, concave stretch where
equal eps steps bunch the points in one objective) is sampled evenly in both.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Tuple

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Utopia:
    """The utopia point F* and the shifted pay-off matrix's spans D1, D2 (module docstring)."""

    f_star: Tuple[float, float]
    span: Tuple[float, float]  # D1 = f1(x2*) - f1*, D2 = f2(x1*) - f2*

    @property
    def phi(self) -> np.ndarray:
        return np.array([[0.0, self.span[0]], [self.span[1], 0.0]])

    @property
    def normal(self) -> np.ndarray:
        """The quasi-normal -Phi e (towards the utopia point)."""
        return -self.phi @ np.ones(2)


def utopia(anchor1: Tuple[float, float], anchor2: Tuple[float, float]) -> Utopia:
    """From the anchors' (f1, f2): anchor 1 minimises f1, anchor 2 f2."""
    f1s, f2s = float(anchor1[0]), float(anchor2[1])
    return Utopia((f1s, f2s), (float(anchor2[0]) - f1s, float(anchor1[1]) - f2s))


def degenerate(u: Utopia, rtol: float = 1e-9) -> bool:
    """True when the anchors do not trade (a span of 0 or less, relative to the objective): no
    utopia line to walk."""
    return any(d <= rtol * max(abs(f), 1e-300) for d, f in zip(u.span, u.f_star))


def betas(n_points: int) -> List[float]:
    """b1 of the n - 2 interior points, from anchor 1 (b1 = 1) towards anchor 2 (b1 = 0), evenly."""
    return [float(b) for b in np.linspace(1.0, 0.0, n_points)[1:-1]]


def reference(u: Utopia, beta1: float) -> np.ndarray:
    """F* + Phi beta: the point's foot on the utopia line."""
    return np.asarray(u.f_star) + u.phi @ np.array([beta1, 1.0 - beta1])


def line_bound(u: Utopia, beta1: float) -> Tuple[float, float]:
    """(a, c): the point's bound max |e_2j| <= a + c s on objective 2 (module docstring)."""
    (f1s, f2s), (d1, d2) = u.f_star, u.span
    c = d2 / d1
    return f2s + d2 * (2.0 * beta1 - 1.0) - c * f1s, c


def t_of(u: Utopia, beta1: float, f1: float) -> float:
    """NBI's t of a point whose objective 1 is ``f1`` (the first row, solved for t)."""
    return (1.0 - beta1) - (f1 - u.f_star[0]) / u.span[0]


def normal_residual(u: Utopia, beta1: float, values) -> float:
    """|Phi beta + t n - (F - F*)| / D2 at the point's objectives ``values``: 0 on the quasi-normal
    (the first row holds by t's definition, so this is the second's slack relative to its span)."""
    t = t_of(u, beta1, float(values[0]))
    goal = reference(u, beta1) + t * u.normal
    return float(abs(goal[1] - float(values[1])) / u.span[1])


def bound_rows(entries, s, bound: float, slope: float):
    """(rows, lower bounds, upper bounds) of max |e_j| <= bound + slope s for CasADi ``entries``
    and the epigraph variable ``s``: c s - e_j >= -a and c s + e_j >= -a.  With slope 0 the
    epsilon constraint's rows -eps <= e_j <= eps (one row per entry)."""
    n = entries.numel()
    if slope == 0.0:
        return entries, [-bound] * n, [bound] * n
    return ca.vertcat(slope * s - entries, slope * s + entries), [-bound] * (2 * n), [np.inf] * (2 * n)
