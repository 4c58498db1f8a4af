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
    """The utopia point F* and the shifted pay-off matrix Phi, Phi_ij = f_i(x_j*) - f_i* (for
    two objectives [[0, D1], [D2, 0]], module docstring); any number of objectives."""

    f_star: Tuple[float, ...]
    phi: Tuple[Tuple[float, ...], ...]

    @property
    def matrix(self) -> np.ndarray:
        return np.array(self.phi, float)

    @property
    def span(self) -> Tuple[float, ...]:
        """Two objectives: (D1, D2)."""
        m = self.matrix
        return (float(m[0, 1]), float(m[1, 0]))

    @property
    def normal(self) -> np.ndarray:
        """The quasi-normal -Phi e (towards the utopia point)."""
        return -self.matrix @ np.ones(len(self.f_star))


def utopia(*anchors) -> Utopia:
    """From the anchors' objective values: anchor j (a sequence of every objective's value)
    minimises objective j."""
    f = np.array(anchors, float).T  # f[i, j] = f_i(x_j*)
    f_star = np.diag(f).copy()
    phi = f - f_star[:, None]
    return Utopia(tuple(float(v) for v in f_star), tuple(tuple(float(v) for v in row) for row in phi))


def two(d1: float, d2: float, f_star=(0.0, 0.0)) -> Utopia:
    """The two-objective Utopia of spans D1, D2 (tests and hand checks)."""
    return Utopia(tuple(f_star), ((0.0, float(d1)), (float(d2), 0.0)))


def degenerate(u: Utopia, rtol: float = 1e-9) -> bool:
    """True when the anchors do not trade: a component of the quasi-normal not below 0 (relative
    to the objective), so there is no utopia plane to walk and no t along it."""
    return any(-n <= rtol * max(abs(f), 1e-300) for n, f in zip(u.normal, u.f_star))


def betas(n_points: int) -> List[float]:
    """b1 of the n - 2 interior points, from anchor 1 (b1 = 1) towards anchor 2 (b1 = 0), evenly."""
    return [float(b) for b in np.linspace(1.0, 0.0, n_points)[1:-1]]


def simplex(n_points: int) -> Tuple[int, List[Tuple[float, float, float]]]:
    """Three objectives: (m, the betas of the simplex lattice of m divisions), m the largest with
    (m + 1)(m + 2) / 2 <= ``n_points`` (at least 1).  Ordered as a snake through the lattice
    (each point next to the one before): rows of b3 = 0, 1/m, ..., 1, alternately from b1 = 1 - b3
    down and up, so index 0 is anchor 1 (1, 0, 0), index m anchor 2 (0, 1, 0), the last anchor 3."""
    m = 1
    while (m + 2) * (m + 3) // 2 <= n_points:
        m += 1
    out = []
    for k3 in range(m + 1):
        row = [(i / m, (m - k3 - i) / m, k3 / m) for i in range(m - k3, -1, -1)]
        out += row if k3 % 2 == 0 else row[::-1]
    return m, out


def anchor_indices(beta_list) -> List[int]:
    """Where each objective's anchor (a unit beta) is in ``beta_list``."""
    k = len(beta_list[0])
    return [next(i for i, b in enumerate(beta_list) if b[j] == 1.0) for j in range(k)]


def _vector(beta1) -> np.ndarray:
    """A beta given as b1 alone (two objectives) or as the whole vector."""
    if np.ndim(beta1) == 0:
        return np.array([float(beta1), 1.0 - float(beta1)])
    return np.asarray(beta1, float)


def reference(u: Utopia, beta1) -> np.ndarray:
    """F* + Phi beta: the point's foot on the utopia plane (``beta1``: b1 or the whole beta)."""
    return np.asarray(u.f_star) + u.matrix @ _vector(beta1)


def line_bounds(u: Utopia, beta) -> List[Tuple[float, float]]:
    """(a_k, c_k) of objectives 2.. : max |e_kj| <= a_k + c_k s, from the rows of
    Phi beta + t n = F - F* with t = (s - r_1) / n_1 (r = F* + Phi beta): c_k = n_k / n_1,
    a_k = r_k - c_k r_1."""
    r, n = reference(u, beta), u.normal
    return [(float(r[k] - n[k] / n[0] * r[0]), float(n[k] / n[0])) for k in range(1, len(r))]


def line_bound(u: Utopia, beta1: float) -> Tuple[float, float]:
    """Two objectives: (a, c), the point's bound max |e_2j| <= a + c s on objective 2."""
    return line_bounds(u, beta1)[0]


def t_of(u: Utopia, beta1, s: float) -> float:
    """NBI's t of a point whose epigraph variable is ``s`` (the first row, solved for t); at an
    optimum s = f1 unless the other rows hold s up (then f1 < s: the point is better in f1 than
    the quasi-normal's, see :func:`normal_residual`)."""
    return float((s - reference(u, beta1)[0]) / u.normal[0])


def normal_residual(u: Utopia, beta1, values, s=None) -> float:
    """max over the objectives of |(F* + Phi beta + t n)_k - f_k| / |n_k| at the point's
    objectives ``values``, t from the epigraph value ``s`` (None: f1): 0 on the quasi-normal,
    > 0 where a row is slack (every row is kept as <=: the point is then at least as good in
    every objective as the quasi-normal's point F* + Phi beta + t n)."""
    v = np.asarray(values, float)
    t = t_of(u, beta1, float(v[0] if s is None else s))
    goal = reference(u, beta1) + t * u.normal
    return float(np.max(np.abs(goal - v) / np.abs(u.normal)))


def bound_rows(entries, s, bound: float, slope: float):
    """(rows, lower bounds, upper bounds) of max |e_j| <= bound + slope s for CasADi ``entries``
    and the epigraph variable ``s``: c s - e_j >= -a and c s + e_j >= -a.  With slope 0 the
    epsilon constraint's rows -eps <= e_j <= eps (one row per entry)."""
    n = entries.numel()
    if slope == 0.0:
        return entries, [-bound] * n, [bound] * n
    return ca.vertcat(slope * s - entries, slope * s + entries), [-bound] * (2 * n), [np.inf] * (2 * n)
