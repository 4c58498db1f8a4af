"""Every solution of the forward kinematics of a general 6-6 Gough-Stewart platform, by a
parameter homotopy in Study (soma) coordinates.

Problem
-------
Leg ``k`` joins base point ``b_k`` (fixed frame) and platform point ``c_k`` (platform
frame) with length ``L_k``::

    |t + R c_k - b_k| = L_k,    k = 1..6,

unknown the pose ``(t, R)``.  A generic 6-6 platform has 40 complex solutions
(Raghavan 1993; Husty 1996); Dietmaier (1998) found a case with 40 real ones.

Formulation (why Study coordinates)
-----------------------------------
A pose is the dual quaternion ``e + eps g`` with ``x = (e, g)`` in ``P^7``: ``e`` the
(unnormalised) rotation quaternion, ``g = t e / 2``.  Then, with ``Delta = e.e``
(bilinear sum of squares, also for complex ``e``), ``R = R~(e) / Delta`` and
``t = 2 vec(g e~) / Delta``, and

    t + R c - b = (2 g + e c - b e) e~ / Delta,

so multiplying a leg equation by ``Delta`` (the norm is multiplicative) gives a quadric
in ``x``:

    N(2 g + M_k e) - L_k^2 N(e) = 0,     M_k = [right mult. by c_k] - [left mult. by b_k],

i.e. ``4 g.g + 4 g.M_k e + e.(M_k^T M_k - L_k^2 I) e = 0``.  The system solved is these
six quadrics, the Study quadric ``e.g = 0`` and one random complex chart ``h.x = 1``:
8 equations in 8 unknowns, coefficients polynomial in the parameters
``p = (b, c, L^2)``.  Its Bezout number is 128; for generic parameters **40 solutions
are finite, isolated and nonsingular** (Husty 1996; Wampler 1996, "soma coordinates")
and the other 88 Bezout paths end on the exceptional component ``{e = 0, g.g = 0}``
(no pose).  Checked numerically: ``scripts/make_start_system.py`` runs the 128-path
total-degree homotopy on the start system and gets exactly 40 nonsingular endpoints
with ``Delta != 0`` (88 paths go to ``e = 0``), the same 40 that monodromy finds; the
tests repeat monodromy loops (no new solution) and solve 20 random real platforms (40
each).  The Study form was chosen over ``(t, R)`` with orthogonality constraints
because it is square, every equation is a quadric, the generic root count is known (40)
with no spurious finite roots to filter, and a real solution is a complex multiple of a
real ``x``.  Working in a random projective chart of ``P^7`` keeps every path bounded:
a solution that leaves to infinity in pose space arrives at ``Delta = 0`` (on ``e = 0``,
or at ``e.e = 0`` with ``e != 0``, as the 24 missing solutions of the octahedral 3-3
do), which is read from the endpoint's projective coordinates after an endgame.

Homotopy
--------
The start system (``casadi_pm/data/stewart_start_system.npz``, made once by
``scripts/make_start_system.py``) is a random complex platform ``p0`` with its 40
solutions, found by monodromy and cross-checked by the total-degree homotopy.  For a
target ``p1`` (real input centred and scaled to unit size) the parameters move on the
straight line ``p(tau) = p0 + tau (p1 - p0)`` with the gamma trick
``tau(s) = s / (s + gamma (1 - s))``, ``s`` real in ``[0, 1]`` and ``gamma`` a random
unit complex number (an arc from 0 to 1 in the complex tau-plane that misses the
finitely many bad parameters with probability one).  All 40 paths are tracked at once
in NumPy (batched 8x8 complex solves), each with its own adaptive step: RK4 predictor
on the Davidenko equation ``dx/ds = -F_x^-1 F_tau tau'(s)`` (the first stage reuses the
tangent from the corrector's last Jacobian), Newton corrector (at most 3 iterations;
the size of the first correction is the local error that sets the next step and
rejects steps that could jump paths).  From ``1 - s = 0.01`` a path is tracked
straight on to ``tau = 1`` with a small budget; a path that does not end at a
well-conditioned solution, or ends at a point another path also reached (a jump), is
restarted there by the Cauchy endgame: loops around ``tau = 1`` on circles shrinking by
5x (8 samples a loop, cycle number up to 4) until two successive loop averages agree to
1e-7.  A singular-looking endpoint can be a cluster of close nonsingular solutions (a
real pose near a singularity next to its twin): Newton at ``tau = 1`` from the loop
samples recovers those.  If the run is not certified, its failed or duplicated paths
are re-tracked on the same gamma with a tighter step control, then fresh gammas are
tried (not for degenerate geometry, more than 10 problem paths).  Over 300 random and
100 hexapod-like real platforms every run was certified with 40 solutions and the
known pose among the real ones; 40 platforms' real solutions were matched by an
independent multistart (none missed).

Classification of the 40 paths: ``finite`` (nonsingular: ``cond J < 1e10`` and
Newton's last correction at the noise level of that condition, and a finite pose,
``|Delta| / |e|^2 > 1e-6``), ``infinity`` (the endpoint has ``Delta = 0`` or ``e = 0``:
no finite pose), ``singular`` (finite pose but singular endpoint: cycle number > 1 or
a positive-dimensional solution set, e.g. two identical legs or a self-motion) and
``failed``.

API
---
``solve_distance_fk(base, platform, lengths, *, seed=None, ...) -> HomotopyResult``:
``base`` (6, 3) base points ``b_k`` in the fixed frame, ``platform`` (6, 3) platform
points ``c_k`` in the platform frame, ``lengths`` (6,) leg lengths ``L_k``.  The result
holds the finite complex solutions (``study`` (n, 8), ``t_complex`` (n, 3),
``R_complex`` (n, 3, 3)), the real ones as poses (``t_real`` (m, 3), ``R_real``
(m, 3, 3)) refined by real Newton on the original leg equations (``residual_real`` (m,),
max ``| |t + R c_k - b_k| - L_k |`` in the input's length unit), their assembly-mode
data (``det_sign``, ``condition``: see :func:`platform_determinant_sign`), the counts
``n_complex``, ``n_real``, ``n_infinity``, ``n_singular``, ``n_failed``, the status of
each path and ``certified``: True only when every one of the 40 paths of one run ended
finite nonsingular or at infinity, the finite endpoints are distinct and their number
plus the number at infinity is 40 (or 40 distinct finite nonsingular solutions were
found, which is the most any parameter value has), and the finite set is closed under
complex conjugation: the counts are then right with probability one.
``platform_determinant_sign(base, platform, t, R) -> (sign, cond)`` gives the sign of
``det(dq/dx)`` and its condition number for assembly-mode classification (also in the
result for every real solution).

Measured on the development machine (2 cores, shared with other jobs): the 40 paths of
a random 6-6 in 0.11-0.14 s (median CPU time over 30-300 platforms; about 3% need a
retry, worst case seen 1.2 s); special geometry with endgames 0.1-0.7 s.

Only NumPy and the standard library are used.
"""

from __future__ import annotations

import contextlib
import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "N_SOLUTIONS",
    "DEFAULT_START_SYSTEM",
    "HomotopyResult",
    "StartSystem",
    "TrackerOptions",
    "solve_distance_fk",
    "platform_determinant_sign",
    "leg_residuals",
    "pose_from_study",
    "study_from_pose",
    "load_start_system",
    "generate_start_system",
    "DEFAULT_SEED",
    "monodromy_loop",
    "total_degree_solve",
    "track_parameter_homotopy",
]

N_SOLUTIONS = 40  # generic number of complex solutions of the 6-6 forward kinematics
DEFAULT_SEED = 20260512  # seed of the shipped start system (scripts/make_start_system.py)
DEFAULT_START_SYSTEM = Path(__file__).resolve().parents[2] / "data" / "stewart_start_system.npz"

# ----------------------------------------------------------------------------------------
# quaternion algebra (q = (q0, q1, q2, q3), q0 the scalar part)


def _qleft(p):
    """Matrix of q -> p q, batched over leading axes of ``p`` (..., 4)."""
    p0, p1, p2, p3 = np.moveaxis(p, -1, 0)
    return np.stack(
        [
            np.stack([p0, -p1, -p2, -p3], -1),
            np.stack([p1, p0, -p3, p2], -1),
            np.stack([p2, p3, p0, -p1], -1),
            np.stack([p3, -p2, p1, p0], -1),
        ],
        -2,
    )


def _qright(q):
    """Matrix of p -> p q, batched over leading axes of ``q`` (..., 4)."""
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([q0, -q1, -q2, -q3], -1),
            np.stack([q1, q0, q3, -q2], -1),
            np.stack([q2, -q3, q0, q1], -1),
            np.stack([q3, q2, -q1, q0], -1),
        ],
        -2,
    )


def _pure(v):
    """Pure quaternion (0, v) of vectors (..., 3)."""
    v = np.asarray(v)
    return np.concatenate([np.zeros(v.shape[:-1] + (1,), v.dtype), v], -1)


def _leg_M(b, c):
    """M_k = [p -> p c_k] - [p -> b_k p], (..., 6, 4, 4)."""
    return _qright(_pure(c)) - _qleft(_pure(b))


def _rot_tilde(e):
    """e v e~ as a matrix (= Delta R), batched (..., 4) -> (..., 3, 3)."""
    e0, e1, e2, e3 = np.moveaxis(e, -1, 0)
    return np.stack(
        [
            np.stack([e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)], -1),
            np.stack([2 * (e1 * e2 + e0 * e3), e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3, 2 * (e2 * e3 - e0 * e1)], -1),
            np.stack([2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3], -1),
        ],
        -2,
    )


def pose_from_study(x):
    """(t, R) from Study coordinates ``x = (e, g)`` (..., 8), complex or real; projective
    (any nonzero multiple of ``x`` gives the same pose).  Returns ``t`` (..., 3), ``R``
    (..., 3, 3); entries are inf/nan where ``Delta = e.e = 0`` (no finite pose)."""
    x = np.asarray(x)
    e, g = x[..., :4], x[..., 4:]
    delta = np.sum(e * e, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = _rot_tilde(e) / delta[..., None, None]
        # vec(g e~) = g0 (-e_v) + e0 g_v - g_v x e_v   (e~ = (e0, -e_v))
        ge = -g[..., :1] * e[..., 1:] + e[..., :1] * g[..., 1:] - np.cross(g[..., 1:], e[..., 1:])
        t = 2 * ge / delta[..., None]
    return t, r


def _quat_from_rotation(r):
    """Unit quaternion of real rotation matrices (..., 3, 3) (Shepperd's method)."""
    r = np.asarray(r, float)
    shp = r.shape[:-2]
    r = r.reshape(-1, 3, 3)
    out = np.empty((len(r), 4))
    for i, m in enumerate(r):
        tr = np.trace(m)
        k = np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]])
        if k == 0:
            s = 2 * np.sqrt(max(1 + tr, 0.0))
            q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
        elif k == 1:
            s = 2 * np.sqrt(max(1 + m[0, 0] - m[1, 1] - m[2, 2], 0.0))
            q = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
        elif k == 2:
            s = 2 * np.sqrt(max(1 - m[0, 0] + m[1, 1] - m[2, 2], 0.0))
            q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
        else:
            s = 2 * np.sqrt(max(1 - m[0, 0] - m[1, 1] + m[2, 2], 0.0))
            q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
        out[i] = q
    return out.reshape(shp + (4,))


def study_from_pose(t, r):
    """Study coordinates ``(e, g)`` (..., 8) of real poses, ``e`` a unit quaternion and
    ``g = t e / 2`` (quaternion product with the pure quaternion ``t``)."""
    e = _quat_from_rotation(r)
    t = np.asarray(t, float)
    g = 0.5 * np.einsum("...ij,...j->...i", _qleft(_pure(t)), e)
    return np.concatenate([e, g], -1)


# ----------------------------------------------------------------------------------------
# leg equations, Jacobian, assembly-mode helper


def leg_residuals(base, platform, lengths, t, r):
    """``|t + R c_k - b_k| - L_k`` (..., 6) for poses ``t`` (..., 3), ``R`` (..., 3, 3)."""
    d = np.asarray(t)[..., None, :] + np.einsum("...ij,kj->...ki", r, np.asarray(platform)) - np.asarray(base)
    return np.sqrt(np.sum(d * d, -1)) - np.asarray(lengths)


def _twist_jacobian(base, platform, t, r):
    """dq/dx, rows ``[u_k, (R c_k) x u_k]`` (..., 6, 6), ``u_k`` the unit leg vectors."""
    rc = np.einsum("...ij,kj->...ki", r, np.asarray(platform, float))
    d = np.asarray(t, float)[..., None, :] + rc - np.asarray(base, float)
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.concatenate([u, np.cross(rc, u)], -1)


def platform_determinant_sign(base, platform, t, r):
    """Assembly-mode data of one real pose: ``(sign, cond)`` with ``sign`` the sign of
    ``det(dq/dx)`` (+1, -1, or 0 when singular to working precision) and ``cond`` its
    2-norm condition number; ``dq/dx`` has rows ``[u_k^T, ((R c_k) x u_k)^T]``
    (``u_k`` the unit vector of leg k from base to platform, ``x`` the twist (velocity
    of the platform origin, angular velocity) in the fixed frame).  The sign does not
    depend on the choice of platform reference point; ``cond`` depends on the length
    unit (angular columns scale with it)."""
    j = _twist_jacobian(base, platform, t, r)
    s = np.linalg.svd(j, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    det = np.linalg.det(j)
    sign = 0 if (not np.isfinite(cond) or cond > 1e14) else int(np.sign(det))
    return sign, cond


# ----------------------------------------------------------------------------------------
# the Study system along a parameter line


def _crandn(rng, *shape):
    return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)


class _StudySystem:
    """Leg quadrics, Study quadric and chart for ``p(tau) = pa + tau (pb - pa)``.

    ``evaluate(X, tau)`` for a batch ``X`` (P, 8) and ``tau`` (P,) returns ``F`` (P, 8),
    ``J = dF/dx`` (P, 8, 8) and ``dF/dtau`` (P, 8).  Each quadric is ``x^T Q(tau) x``
    with ``Q(tau) = Q0 + tau Q1 + tau^2 Q2`` (symmetric), so ``J = 2 Q x``."""

    def __init__(self, pa, pb, chart):
        ba, ca, la = (np.asarray(v, complex) for v in pa)
        bb, cb, lb = (np.asarray(v, complex) for v in pb)
        m0 = _leg_M(ba, ca)  # (6, 4, 4)
        m1 = _leg_M(bb - ba, cb - ca)
        eye = np.eye(4)
        q = np.zeros((3, 7, 8, 8), complex)
        mt0, mt1 = np.swapaxes(m0, -1, -2), np.swapaxes(m1, -1, -2)
        q[0, :6, :4, :4] = mt0 @ m0 - la[:, None, None] * eye
        q[0, :6, :4, 4:] = 2 * mt0
        q[0, :6, 4:, :4] = 2 * m0
        q[0, :6, 4:, 4:] = 4 * eye
        q[1, :6, :4, :4] = mt0 @ m1 + mt1 @ m0 - (lb - la)[:, None, None] * eye
        q[1, :6, :4, 4:] = 2 * mt1
        q[1, :6, 4:, :4] = 2 * m1
        q[2, :6, :4, :4] = mt1 @ m1
        q[0, 6, :4, 4:] = 0.5 * eye  # Study quadric e.g
        q[0, 6, 4:, :4] = 0.5 * eye
        self.q = q
        self.w = q.reshape(3 * 7 * 8, 8).T.copy()  # X @ w -> all Q_m x at once
        self.chart = np.asarray(chart, complex)
        self.linear_tau = not np.any(q[2])

    def evaluate(self, x, tau, need_f=True):
        p = len(x)
        y = (x @ self.w).reshape(p, 3, 7, 8)
        tt = tau[:, None, None]
        y1 = y[:, 1]
        y2t = tt * y[:, 2]
        jac = np.empty((p, 8, 8), complex)
        qx = jac[:, :7]
        np.add(y[:, 0], tt * (y1 + y2t), out=qx)
        xc = x[:, None, :]
        f = None
        if need_f:
            f = np.empty((p, 8), complex)
            f[:, :7] = (qx * xc).sum(-1)
            f[:, 7] = x @ self.chart - 1
        ft = np.zeros((p, 8), complex)
        ft[:, :7] = ((y1 + 2 * y2t) * xc).sum(-1)
        qx *= 2
        jac[:, 7] = self.chart
        return f, jac, ft

    def residual(self, x, tau):
        """Residuals scaled by |x|^2 (the quadrics) and |x| (the chart)."""
        f, _, _ = self.evaluate(x, tau)
        nx = np.linalg.norm(x, axis=-1)
        return np.abs(f[:, :7]).max(-1) / nx**2


class _TotalDegreeSystem:
    """``H(x, t) = gamma (1 - t) G(x) + t F(x)`` with ``G = (x_i^2 - 1 (i < 7), x_7 - 1)``
    and ``F`` the Study system at fixed parameters (the Bezout homotopy, 128 paths)."""

    def __init__(self, params, chart, gamma):
        self.f = _StudySystem(params, params, chart)
        self.gamma = gamma

    def evaluate(self, x, t, need_f=True):
        f, jf, _ = self.f.evaluate(x, np.zeros(len(x), complex))
        g = np.empty_like(f)
        g[:, :7] = x[:, :7] ** 2 - 1
        g[:, 7] = x[:, 7] - 1
        jg = np.zeros_like(jf)
        idx = np.arange(7)
        jg[:, idx, idx] = 2 * x[:, :7]
        jg[:, 7, 7] = 1
        tt = t[:, None]
        h = self.gamma * (1 - tt) * g + tt * f
        jh = self.gamma * (1 - tt[..., None]) * jg + tt[..., None] * jf
        return h, jh, f - self.gamma * g


# ----------------------------------------------------------------------------------------
# the vectorised tracker


@dataclass
class TrackerOptions:
    """Step control of the predictor-corrector (defaults suit the Study system)."""

    h_init: float = 0.02  # first step (path parameter s, in [0, 1] for a homotopy)
    h_max: float = 0.2  # largest step
    h_growth: float = 2.0  # largest step growth factor
    h_min: float = 1e-13  # smallest step: below it the path has failed
    eta: float = 1e-4  # target relative size of the first Newton correction
    max_first_correction: float = 3e-3  # reject the step above this (guards path jumping)
    newton_tol: float = 1e-7  # relative size of the last Newton correction
    newton_iterations: int = 3
    max_iterations: int = 4000  # batched predictor-corrector iterations per segment
    endgame_radius: float = 0.01  # 1 - s where the endgame zone starts
    end_iterations: int = 30  # budget for tracking straight on from there to s = 1
    endgame_samples: int = 8  # points per loop of the Cauchy endgame
    endgame_max_cycle: int = 4  # largest cycle number looked for
    endgame_levels: int = 5  # radii tried (two successive estimates must agree)
    endgame_ratio: float = 0.2  # radius reduction between levels
    endgame_tol: float = 1e-7  # relative agreement of two successive estimates
    endgame_iterations: int = 60  # budget per loop segment and radial move of the endgame
    retry_max_paths: int = 10  # re-track only runs with at most this many problem paths


STRICT = TrackerOptions(eta=1e-7, max_first_correction=1e-5, h_max=0.05)


def _solve(a, b):
    """Batched complex solve ``a x = b``; rows with singular or non-finite ``a`` get nan."""
    try:
        return np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full_like(b, np.nan)
        for i in range(len(a)):
            with contextlib.suppress(np.linalg.LinAlgError, ValueError):
                out[i] = np.linalg.solve(a[i], b[i])
        return out


def _rnorm(v, x):
    return np.linalg.norm(v, axis=-1) / (1 + np.linalg.norm(x, axis=-1))


def _newton(system, x, tau, iterations, tol, tangent=False):
    """Newton on ``F(., tau) = 0``: ``(x, converged, first correction, last correction)``
    plus, with ``tangent``, ``dx/dtau`` from the last Jacobian (one solve, two sides)."""
    x = x.copy()
    first = None
    last = np.full(len(x), np.inf)
    conv = np.zeros(len(x), bool)
    tan = None
    for it in range(iterations):
        f, j, ft = system.evaluate(x, tau)
        if tangent:
            sol = _solve2(j, -f, -ft)
            dx, tan = sol[..., 0], sol[..., 1]
        else:
            dx = _solve(j, -f)
        x += dx
        last = _rnorm(dx, x)
        if first is None:
            first = last.copy()
        conv = last < tol
        if conv.all():
            break
    conv &= np.all(np.isfinite(x), -1)
    if tangent:
        return x, conv, first, last, tan
    return x, conv, first, last


def _solve2(a, b1, b2):
    """Batched solve with two right-hand sides, (P, 8, 2)."""
    rhs = np.stack([b1, b2], -1)
    try:
        return np.linalg.solve(a, rhs)
    except np.linalg.LinAlgError:
        out = np.full_like(rhs, np.nan)
        for i in range(len(a)):
            with contextlib.suppress(np.linalg.LinAlgError, ValueError):
                out[i] = np.linalg.solve(a[i], rhs[i])
        return out


def _track(system, path, x, s0, s1, opts, h0=None):
    with np.errstate(all="ignore"):
        return _track_impl(system, path, x, s0, s1, opts, h0)


def _track_impl(system, path, x, s0, s1, opts, h0):
    """Track every row of ``x`` from ``s0`` to ``s1`` (arrays, one value per path) along
    ``tau = path(s)`` (``path`` returns ``(tau, dtau/ds)`` for an array of ``s``).

    RK4 predictor (its first stage reuses the tangent from the corrector's last
    Jacobian), Newton corrector; per-path step ``h`` from the size of the first Newton
    correction (the predictor's local error, ~h^5), starting from ``h0`` (absolute, one
    per path) if given.  Returns ``(x, s_reached, ok, steps, h)``."""
    x = np.array(x, complex)
    p = len(x)
    s = np.broadcast_to(np.asarray(s0, float), (p,)).copy()
    s1 = np.broadcast_to(np.asarray(s1, float), (p,)).copy()
    length = np.abs(s1 - s)
    h = np.minimum(min(opts.h_init, opts.h_max), length)
    if h0 is not None:
        h = np.where(np.isfinite(h0) & (h0 > 0), np.minimum(h0, opts.h_max), h)
    done = length == 0
    failed = np.zeros(p, bool)
    steps = np.zeros(p, int)
    direction = np.sign(s1 - s)

    def velocity(xx, ss):
        tau, dtau = path(ss)
        _, j, ft = system.evaluate(xx, tau, need_f=False)
        return _solve(j, -ft * dtau[:, None])

    tan = np.zeros_like(x)  # dx/dtau at the current points
    act = ~done
    if act.any():
        tau0, _ = path(s[act])
        _, j0, ft0 = system.evaluate(x[act], tau0)
        tan[act] = _solve(j0, -ft0)
    for _ in range(opts.max_iterations):
        act = ~(done | failed)
        if not act.any():
            break
        idx = np.nonzero(act)[0]
        xi, si = x[idx], s[idx]
        rem = np.abs(s1[idx] - si)
        hi = np.minimum(h[idx], rem)
        hs = hi * direction[idx]
        _, dtau0 = path(si)
        k1 = tan[idx] * dtau0[:, None]
        k2 = velocity(xi + 0.5 * hs[:, None] * k1, si + 0.5 * hs)
        k3 = velocity(xi + 0.5 * hs[:, None] * k2, si + 0.5 * hs)
        k4 = velocity(xi + hs[:, None] * k3, si + hs)
        xp = xi + hs[:, None] / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        snew = np.where(hi >= rem, s1[idx], si + hs)
        tau, _ = path(snew)
        xc, conv, first, _, tn = _newton(system, xp, tau, opts.newton_iterations, opts.newton_tol, True)
        good = conv & (first < opts.max_first_correction) & np.all(np.isfinite(tn), -1)
        gi = idx[good]
        x[gi] = xc[good]
        s[gi] = snew[good]
        tan[gi] = tn[good]
        steps[idx] += 1
        done[gi[s[gi] == s1[gi]]] = True
        with np.errstate(divide="ignore", invalid="ignore"):
            grow = np.clip(0.8 * (opts.eta / np.maximum(first, 1e-300)) ** 0.2, 0.5, opts.h_growth)
        grow = np.where(np.isfinite(grow), grow, 0.5)
        fac = np.where(good, grow, np.minimum(grow, 0.5))
        h[idx] = np.minimum(hi * fac, opts.h_max)
        # a step limited by the end of the segment must not shrink the next step
        h[idx] = np.where(good & (hi >= rem), np.maximum(h[idx], hi), h[idx])
        failed[idx[h[idx] < opts.h_min]] = True
    failed |= ~done
    return x, s, ~failed, steps, h


# ----------------------------------------------------------------------------------------
# parameter homotopy with endgame


def _gamma_path(gamma):
    def path(s):
        d = s + gamma * (1 - s)
        return s / d, gamma / d**2

    return path


def _random_gamma(rng):
    ang = rng.uniform(0.3, 1.4) * rng.choice([-1.0, 1.0])
    return complex(np.exp(1j * ang))


def _cauchy_endgame(system, x, rho, opts):
    """Cauchy endgame around ``tau = 1`` from points ``x`` at ``tau = 1 + rho``.

    Returns ``(estimate, converged, cycle, samples)``: the endpoint (the mean over the
    loops that close the path, per radius), whether two successive radii agree, the
    cycle number, and the points sampled on the last loops of each path (nan-padded,
    (P, max_cycle * samples, 8))."""
    p = len(x)
    n = opts.endgame_samples
    opts = TrackerOptions(
        **{
            **opts.__dict__,
            "max_iterations": opts.endgame_iterations,
            "h_max": 2 * np.pi / n,
            "h_init": 0.5 * np.pi / n,
        }
    )
    hstep = np.full(p, opts.h_init)  # step sizes carried from segment to segment
    est = np.full((p, 8), np.nan, complex)
    conv = np.zeros(p, bool)
    cycle = np.zeros(p, int)
    alive = np.ones(p, bool)
    cur = x.copy()
    samples = np.full((p, opts.endgame_max_cycle * n, 8), np.nan, complex)
    r = complex(rho)
    for level in range(opts.endgame_levels):
        todo = np.nonzero(alive & ~conv)[0]
        if len(todo) == 0:
            break
        x0 = cur[todo].copy()
        xs = x0.copy()
        sums = np.zeros_like(x0)
        samples[todo] = np.nan
        count = np.zeros(len(todo), int)
        closed = np.zeros(len(todo), bool)
        ok = np.ones(len(todo), bool)
        cyc = np.zeros(len(todo), int)

        def circle(theta, r=r):
            z = r * np.exp(1j * theta)
            return 1 + z, 1j * z

        for loop in range(opts.endgame_max_cycle):
            for j in range(n):
                live = ok & ~closed
                if not live.any():
                    break
                li = np.nonzero(live)[0]
                sums[li] += xs[li]
                count[li] += 1
                samples[todo[li], loop * n + j] = xs[li]
                th0 = 2 * np.pi * (loop * n + j) / n
                xn, _, okk, _, hn = _track(system, circle, xs[li], th0, th0 + 2 * np.pi / n, opts, h0=hstep[todo[li]])
                hstep[todo[li]] = hn
                xs[li] = xn
                ok[li] &= okk
            live = ok & ~closed
            back = live & (_rnorm(xs - x0, x0) < 1e-6)
            closed |= back
            cyc[back] = loop + 1
        fin = closed & ok
        e_new = np.where(fin[:, None], sums / np.maximum(count, 1)[:, None], np.nan)
        prev = est[todo]
        agree = fin & (_rnorm(e_new - prev, e_new) < opts.endgame_tol)
        est[todo] = np.where(fin[:, None], e_new, prev)
        cycle[todo] = np.where(fin, cyc, cycle[todo])
        conv[todo] |= agree
        # the rest shrink the radius, from the point where this level's loops began (a
        # loop that did not close, e.g. around a branch point inside the circle, has
        # wandered onto another sheet)
        more = ~agree & np.all(np.isfinite(x0), -1)
        alive[todo[~more]] = False
        nxt = todo[more]
        if level + 1 < opts.endgame_levels and len(nxt):
            lam = opts.endgame_ratio

            def radial(s, r=r, lam=lam):
                return 1 + r * (1 - s * (1 - lam)) + 0j * s, -(1 - lam) * r + 0j * s

            xn, _, okk, _, _ = _track(system, radial, x0[more], 0.0, 1.0, opts)
            cur[nxt] = xn
            alive[nxt] = okk
            r = r * lam
    # without two agreeing radii, keep the last estimate but do not call it converged
    return est, conv, cycle, samples


def _classify(system_target, x, opts, tol_cond=1e10, iterations=6):
    """Refine endpoints by Newton at ``tau = 1`` and measure them.

    A point counts as a nonsingular solution when ``cond J < tol_cond`` and Newton's
    last correction is at the noise level that this condition allows
    (``max(1e-11, 1e3 eps cond)``, relative).  Returns ``(x, nonsingular, cond,
    delta_ratio, e_ratio)``, ``delta_ratio = |e.e| / |e|^2`` and ``e_ratio = |e| / |x|``
    (both 0 at poses at infinity)."""
    ones = np.ones(len(x), complex)
    xr, _, _, last = _newton(system_target, x, ones, iterations, 1e-14)
    fine = np.all(np.isfinite(xr), -1)
    xr = np.where(fine[:, None], xr, x)
    _, j, _ = system_target.evaluate(xr, ones)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        good = np.all(np.isfinite(j), axis=(-1, -2))
        cond = np.full(len(x), np.inf)
        if good.any():
            sv = np.linalg.svd(j[good], compute_uv=False)
            cond[good] = sv[:, 0] / np.maximum(sv[:, -1], 1e-300)
        e = xr[:, :4]
        ne = np.linalg.norm(e, axis=-1)
        dratio = np.abs(np.sum(e * e, -1)) / np.maximum(ne**2, 1e-300)
        eratio = ne / np.maximum(np.linalg.norm(xr, axis=-1), 1e-300)
    floor = np.maximum(1e-11, 1e3 * np.finfo(float).eps * cond)
    ok = fine & (cond < tol_cond) & (last < floor)
    return xr, ok, cond, dratio, eratio


FINITE, INFINITY, SINGULAR, FAILED = "finite", "infinity", "singular", "failed"


def track_parameter_homotopy(start_solutions, p_start, p_target, chart, gamma, opts=None):
    """Track ``start_solutions`` (P, 8) of the Study system at ``p_start`` to
    ``p_target`` (parameter tuples ``(b (6,3), c (6,3), L^2 (6,))``, complex allowed) on
    the gamma-trick arc.  Returns ``(x, status, info)``: refined endpoints (P, 8), the
    status of each path (``finite``/``infinity``/``singular``/``failed``) and a dict with
    ``cond``, ``delta_ratio``, ``e_ratio``, ``cycle``, ``steps``."""
    opts = opts or TrackerOptions()
    sys_path = _StudySystem(p_start, p_target, chart)
    sys_target = _StudySystem(p_target, p_target, chart)
    path = _gamma_path(gamma)
    x0 = np.asarray(start_solutions, complex)
    p = len(x0)
    s_eg = 1 - opts.endgame_radius
    x_eg, _, ok1, st1, h1 = _track(sys_path, path, x0, 0.0, s_eg, opts)
    end_opts = TrackerOptions(**{**opts.__dict__, "max_iterations": opts.end_iterations})
    x_end, _, ok2, st2, _ = _track(sys_path, path, x_eg, s_eg, 1.0, end_opts, h0=h1)
    ok2 &= ok1
    xr, fin, cond, dratio, eratio = _classify(sys_target, x_end, opts)
    status = np.full(p, FAILED, dtype=object)
    nonsing = ok2 & fin
    cycle = np.where(nonsing, 1, 0)
    status[nonsing & (dratio > 1e-6) & (eratio > 1e-6)] = FINITE
    status[nonsing & ~((dratio > 1e-6) & (eratio > 1e-6))] = INFINITY  # nonsingular, Delta = 0
    # two paths cannot end at one nonsingular solution: a shared endpoint means a jump
    # near the end (typically a path bound for infinity caught by a finite solution);
    # such paths get the endgame too
    fin_idx = np.nonzero(status == FINITE)[0]
    if len(fin_idx) > 1:
        _, rep = _unique_rows(_pose_keys(xr[fin_idx]))
        mult = np.bincount(rep, minlength=len(fin_idx))
        shared = fin_idx[mult[rep] > 1]
        status[shared] = FAILED
        nonsing[shared] = False
    rest = np.nonzero(ok1 & ~nonsing)[0]
    steps = st1 + st2
    extra = np.zeros((0, 8), complex)
    if len(rest):
        tau_eg, _ = path(np.array([s_eg]))
        rho = complex(tau_eg[0] - 1)
        est, conv, cyc, samples = _cauchy_endgame(sys_path, x_eg[rest], rho, opts)
        xr_r, fin_r, cond_r, dr_r, er_r = _classify(sys_target, np.where(np.isfinite(est), est, x_eg[rest]), opts)
        # Newton may pull a singular estimate further; keep the refined point only when
        # it is a nonsingular solution
        use = np.where(fin_r[:, None], xr_r, est)
        xr[rest] = use
        cond[rest], dratio[rest], eratio[rest] = cond_r, dr_r, er_r
        cycle[rest] = cyc
        finite_pose = (dr_r > 1e-6) & (er_r > 1e-6)
        at_inf = ~finite_pose & np.isfinite(est).all(-1)
        st = np.full(len(rest), FAILED, dtype=object)
        st[fin_r & finite_pose & (cyc == 1)] = FINITE
        st[(conv | fin_r) & at_inf] = INFINITY
        st[conv & finite_pose & ~(fin_r & (cyc == 1))] = SINGULAR
        # an endgame that did not settle but points at e = 0 / Delta = 0 is still infinity
        st[(st == FAILED) & np.isfinite(est).all(-1) & ((dr_r < 1e-4) | (er_r < 1e-4))] = INFINITY
        status[rest] = st
        # a singular-looking endpoint may be a cluster of close nonsingular solutions
        # (a near-double root): Newton at tau = 1 from the loop samples can reach them
        unsure = np.nonzero((st == SINGULAR) | (st == FAILED))[0]
        pts = samples[unsure].reshape(-1, 8)
        pts = pts[np.all(np.isfinite(pts), -1)]
        if len(pts):
            # Newton converges only linearly near a near-double root: more iterations
            xs_, ok_, _, dr_, er_ = _classify(sys_target, pts, opts, iterations=40)
            extra = xs_[ok_ & (dr_ > 1e-6) & (er_ > 1e-6)]
    info = {
        "cond": cond,
        "delta_ratio": dratio,
        "e_ratio": eratio,
        "cycle": cycle,
        "steps": steps,
        "extra_finite": extra,
    }
    return xr, status, info


# ----------------------------------------------------------------------------------------
# start system


@dataclass
class StartSystem:
    """A complex 6-6 platform ``(base, platform, sqlengths)`` with all its solutions
    ``solutions`` (40, 8) in the chart ``chart . x = 1``."""

    base: np.ndarray
    platform: np.ndarray
    sqlengths: np.ndarray
    chart: np.ndarray
    solutions: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def params(self):
        return (self.base, self.platform, self.sqlengths)

    def residuals(self):
        """Max |F| per solution (quadrics scaled by |x|^2)."""
        sysm = _StudySystem(self.params, self.params, self.chart)
        x = np.asarray(self.solutions, complex)
        f, _, _ = sysm.evaluate(x, np.zeros(len(x), complex))
        nx = np.linalg.norm(x, axis=-1)
        return np.maximum(np.abs(f[:, :7]).max(-1) / nx**2, np.abs(f[:, 7]))

    def save(self, path):
        np.savez_compressed(
            path,
            base=self.base,
            platform=self.platform,
            sqlengths=self.sqlengths,
            chart=self.chart,
            solutions=self.solutions,
            info=np.array(json.dumps(self.info, default=str)),
        )

    @classmethod
    def load(cls, path):
        with np.load(path, allow_pickle=False) as z:
            info = json.loads(str(z["info"])) if "info" in z.files else {}
            start = cls(
                np.array(z["base"]),
                np.array(z["platform"]),
                np.array(z["sqlengths"]),
                np.array(z["chart"]),
                np.array(z["solutions"]),
                info,
            )
        if start.solutions.shape != (N_SOLUTIONS, 8) or start.base.shape != (6, 3):
            raise ValueError(f"{path}: not a start system ({start.solutions.shape} solutions)")
        start.info["source"] = str(path)
        return start


_START_CACHE = {}


def load_start_system(path=None):
    """The shipped start system (cached), or the one at ``path``."""
    path = Path(path) if path is not None else DEFAULT_START_SYSTEM
    key = str(path)
    if key not in _START_CACHE:
        if not path.exists():
            warnings.warn(
                f"start system {path} missing: generating one (run scripts/make_start_system.py)", stacklevel=2
            )
            _START_CACHE[key] = generate_start_system(seed=DEFAULT_SEED)
        else:
            _START_CACHE[key] = StartSystem.load(path)
    return _START_CACHE[key]


def _pose_keys(x):
    """Projectively invariant comparison keys: (t, R) flattened (..., 12)."""
    t, r = pose_from_study(x)
    return np.concatenate([t, r.reshape(r.shape[:-2] + (9,))], -1)


def _unique_rows(keys, tol=1e-6):
    """Indices of the first occurrence of each distinct row of ``keys`` (relative
    distance ``tol``) and, for every row, the index of the distinct row it matches."""
    k = np.asarray(keys)
    if len(k) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    d = np.linalg.norm(k[:, None, :] - k[None, :, :], axis=-1)
    scale = 1 + np.maximum(np.linalg.norm(k, axis=-1)[:, None], np.linalg.norm(k, axis=-1)[None, :])
    same = d <= tol * scale
    rep = np.argmax(same, axis=1)  # first row each row matches (itself at the latest)
    return np.unique(rep), rep


def _merge(known, new, tol=1e-6):
    """Rows of ``known`` followed by the rows of ``new`` not already present (compared by
    pose), as a list; rows without a finite pose are dropped."""
    rows = [np.asarray(r) for r in known] + [np.asarray(r) for r in new]
    if not rows:
        return []
    x = np.array(rows)
    k = _pose_keys(x)
    fine = np.all(np.isfinite(k), -1)
    x, k = x[fine], k[fine]
    first, _ = _unique_rows(k, tol)
    return list(x[np.sort(first)])


def monodromy_loop(solutions, params, chart, rng, opts=None):
    """One monodromy loop ``params -> random complex p1 -> params`` applied to
    ``solutions``; returns the refined endpoints that ended finite (k, 8)."""
    p1 = (_crandn(rng, 6, 3), _crandn(rng, 6, 3), _crandn(rng, 6))
    x1, st1, _ = track_parameter_homotopy(solutions, params, p1, chart, _random_gamma(rng), opts)
    x1 = x1[st1 == FINITE]
    if len(x1) == 0:
        return x1
    x2, st2, _ = track_parameter_homotopy(x1, p1, params, chart, _random_gamma(rng), opts)
    return x2[st2 == FINITE]


def generate_start_system(seed=0, max_loops=60, quiet_loops=3, verbose=False):
    """A random complex platform and its 40 solutions by monodromy.

    A random point ``x*`` on the Study quadric and random complex ``b, c`` fix ``L^2`` so
    that ``x*`` solves the legs; loops through random complex platforms then find the
    other solutions.  Stops after ``quiet_loops`` loops with 40 known solutions and
    nothing new (raises if 40 are not reached within ``max_loops``)."""
    rng = np.random.default_rng(seed)
    b = _crandn(rng, 6, 3)
    c = _crandn(rng, 6, 3)
    chart = _crandn(rng, 8) / np.sqrt(2)
    e = _crandn(rng, 4)
    g = _crandn(rng, 4)
    g = g - (e @ g) / (e @ e) * e
    x = np.concatenate([e, g])
    x = x / (chart @ x)
    m = _leg_M(b, c)
    v = 2 * g[None, :] + np.einsum("kij,j->ki", m, e)
    ell = np.sum(v * v, -1) / (e @ e)
    params = (b, c, ell)
    sols = [x]
    quiet = 0
    loops = 0
    for loops in range(1, max_loops + 1):
        found = monodromy_loop(np.array(sols), params, chart, rng)
        before = len(sols)
        sols = _merge(sols, found)
        if verbose:
            print(f"monodromy loop {loops}: {len(found)} endpoints, {len(sols)} known")
        quiet = quiet + 1 if (len(sols) == before and len(sols) >= N_SOLUTIONS) else 0
        if len(sols) > N_SOLUTIONS:
            raise RuntimeError(f"monodromy found {len(sols)} > {N_SOLUTIONS} solutions")
        if quiet >= quiet_loops:
            break
    if len(sols) != N_SOLUTIONS:
        raise RuntimeError(f"monodromy found {len(sols)} solutions in {loops} loops")
    sysm = _StudySystem(params, params, chart)
    xs, conv, _, _ = _newton(sysm, np.array(sols), np.zeros(len(sols), complex), 6, 1e-15)
    return StartSystem(b, c, ell, chart, xs, {"seed": seed, "loops": loops})


def total_degree_solve(params, chart, seed=0, opts=None):
    """All nonsingular solutions with ``Delta != 0`` of the Study system at ``params`` by
    the Bezout homotopy ``gamma (1 - t) G + t F`` (128 paths, start system
    ``x_i^2 = 1 (i < 7), x_7 = 1``): an independent check of the root count (40 for
    generic parameters; the other 88 paths end on the exceptional component
    ``e = 0``).  Paths are tracked to ``t = 1 - 1e-4`` and finished by Newton at
    ``t = 1`` (enough for nonsingular endpoints; the singular ones are only counted).
    Returns ``(solutions (k, 8), info)``."""
    rng = np.random.default_rng(seed)
    opts = opts or TrackerOptions(max_iterations=3000)
    gamma = complex(np.exp(2j * np.pi * rng.uniform()))
    sysm = _TotalDegreeSystem(params, chart, gamma)
    signs = np.array(np.meshgrid(*[[1.0, -1.0]] * 7, indexing="ij")).reshape(7, -1).T
    x0 = np.concatenate([signs, np.ones((len(signs), 1))], 1).astype(complex)

    def path(s):
        return s + 0j, np.ones_like(s) + 0j

    x, s, ok, steps, _ = _track(sysm, path, x0, 0.0, 1 - 1e-4, opts)
    target = _StudySystem(params, params, chart)
    xr, fin, cond, dratio, eratio = _classify(target, x, opts)
    good = ok & fin & (eratio > 1e-6) & (dratio > 1e-6)
    sols = _merge([], xr[good])
    with np.errstate(invalid="ignore", divide="ignore"):
        e_last = np.linalg.norm(x[:, :4], axis=-1) / np.linalg.norm(x, axis=-1)
    info = {
        "paths": len(x0),
        "tracked": int(ok.sum()),
        "nonsingular_finite": int(good.sum()),
        "distinct": len(sols),
        "towards_e0": int(np.sum(~good & (e_last < 0.05))),
        "gamma": gamma,
    }
    return np.array(sols), info


# ----------------------------------------------------------------------------------------
# the solver


@dataclass
class HomotopyResult:
    """All solutions of one forward-kinematics problem (see the module docstring).

    Arrays of finite complex solutions: ``study`` (n, 8) Study coordinates scaled so
    that ``e.e = 1`` (in the input's units: ``g = t e / 2``), ``t_complex`` (n, 3),
    ``R_complex`` (n, 3, 3) (complex orthogonal, det 1).  Real solutions (a subset):
    ``t_real`` (m, 3), ``R_real`` (m, 3, 3) refined by real Newton, ``residual_real``
    (m,) max leg-length error, ``det_sign`` (m,) and ``condition`` (m,) of dq/dx, and
    ``real_index`` (m,) their rows in the complex arrays.  Counts ``n_complex`` (finite
    nonsingular, real ones included), ``n_real``, ``n_infinity``, ``n_singular``,
    ``n_failed`` (these four add up to 40 with ``n_complex``); ``status`` (40,) the class
    of each path in the best complete run (``finite``, ``infinity``, ``singular``,
    ``failed``; re-tracked paths as re-tracked); ``certified`` and ``message`` (why not
    certified, or how many solutions are at infinity); ``singular_t``/``singular_R`` the
    (complex) poses of singular endpoints; ``attempts`` runs made, ``seconds`` wall time,
    ``gamma`` of the best run."""

    study: np.ndarray
    t_complex: np.ndarray
    R_complex: np.ndarray
    t_real: np.ndarray
    R_real: np.ndarray
    residual_real: np.ndarray
    det_sign: np.ndarray
    condition: np.ndarray
    real_index: np.ndarray
    n_complex: int
    n_real: int
    n_infinity: int
    n_singular: int
    n_failed: int
    status: np.ndarray
    certified: bool
    message: str
    singular_t: np.ndarray = None
    singular_R: np.ndarray = None
    attempts: int = 1
    seconds: float = 0.0
    gamma: complex = 0j

    @property
    def poses(self):
        """The real solutions as a list of ``(t, R)``."""
        return [(t, r) for t, r in zip(self.t_real, self.R_real)]

    def summary(self):
        return (
            f"{self.n_complex} finite complex ({self.n_real} real), {self.n_infinity} at infinity, "
            f"{self.n_singular} singular, {self.n_failed} failed; certified={self.certified}"
            + (f" ({self.message})" if self.message else "")
        )


def _rodrigues(w):
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    k = np.zeros(w.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    k = k - np.swapaxes(k, -1, -2)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(th > 1e-8, np.sin(th) / np.where(th > 0, th, 1), 1 - th**2 / 6)
        b = np.where(th > 1e-8, (1 - np.cos(th)) / np.where(th > 0, th**2, 1), 0.5 - th**2 / 24)
    return np.eye(3) + a * k + b * (k @ k)


def _real_newton(base, platform, lengths, t, r, iterations=12):
    """Batched real Newton on ``|t + R c_k - b_k| = L_k`` from poses (m, 3), (m, 3, 3)."""
    t = np.array(t, float)
    r = np.array(r, float)
    # re-orthonormalise the starting rotations
    u, _, vt = np.linalg.svd(r)
    r = u @ vt
    for _ in range(iterations):
        res = leg_residuals(base, platform, lengths, t, r)
        if np.all(np.abs(res) < 1e-14 * (1 + np.abs(lengths))):
            break
        j = _twist_jacobian(base, platform, t, r)
        try:
            dx = np.linalg.solve(j, -res[..., None])[..., 0]
        except np.linalg.LinAlgError:
            dx = np.stack([np.linalg.lstsq(jj, -rr, rcond=None)[0] for jj, rr in zip(j, res)])
        dx = np.where(np.isfinite(dx), dx, 0.0)
        t = t + dx[:, :3]
        r = _rodrigues(dx[:, 3:]) @ r
    res = leg_residuals(base, platform, lengths, t, r)
    return t, r, np.abs(res).max(-1)


def _check_inputs(base, platform, lengths):
    base = np.asarray(base, float)
    platform = np.asarray(platform, float)
    lengths = np.asarray(lengths, float)
    if base.shape != (6, 3) or platform.shape != (6, 3) or lengths.shape != (6,):
        raise ValueError(
            f"expected base (6, 3), platform (6, 3), lengths (6,); got {base.shape}, {platform.shape}, {lengths.shape}"
        )
    if not (np.all(np.isfinite(base)) and np.all(np.isfinite(platform)) and np.all(np.isfinite(lengths))):
        raise ValueError("base, platform and lengths must be finite")
    if np.any(lengths < 0):
        raise ValueError("leg lengths must be non-negative")
    return base, platform, lengths


def solve_distance_fk(
    base,
    platform,
    lengths,
    *,
    seed=None,
    gamma=None,
    start=None,
    retries=2,
    real_tol=1e-7,
    options=None,
    time_budget=5.0,
):
    """All assembly modes of a 6-6 platform: see :class:`HomotopyResult`.

    ``base`` (6, 3) base points ``b_k``, ``platform`` (6, 3) platform points ``c_k`` (in
    the platform frame), ``lengths`` (6,) leg lengths ``L_k``: solves
    ``|t + R c_k - b_k| = L_k``.  ``seed`` seeds the random gamma (``gamma`` fixes the
    first one); ``start`` a :class:`StartSystem` or a path (default the shipped one);
    ``retries``: a run that is not certified first re-tracks its failed or duplicated
    paths on the same gamma with a tighter step control; if still not certified, up to
    ``retries`` further runs with fresh gammas follow (not when more than
    ``options.retry_max_paths`` paths had problems: degenerate geometry); ``real_tol``
    the largest relative imaginary part of a pose called real (before the real
    refinement); ``options`` a
    :class:`TrackerOptions`; ``time_budget`` seconds after which no further retry is
    started (only degenerate input gets there: the first run takes ~0.15 s).

    Certification: either some complete run has every path finite-nonsingular (distinct
    endpoints) or at infinity, or 40 distinct nonsingular finite solutions were found
    over all runs (no parameter value has more isolated nonsingular solutions than the
    generic 40, so the list is then complete).  For real input the finite set must also
    be closed under conjugation."""
    t_start = time.perf_counter()
    base, platform, lengths = _check_inputs(base, platform, lengths)
    start = start if isinstance(start, StartSystem) else load_start_system(start)
    rng = np.random.default_rng(seed)
    # non-dimensionalise: centroids to the origin, unit RMS size
    bbar, cbar = base.mean(0), platform.mean(0)
    scale = max(
        np.sqrt(np.mean(np.sum((base - bbar) ** 2, -1))),
        np.sqrt(np.mean(np.sum((platform - cbar) ** 2, -1))),
        np.sqrt(np.mean(lengths**2)),
    )
    if not scale > 0:
        raise ValueError("degenerate input: all points coincide and all lengths are zero")
    bs, cs, ls = (base - bbar) / scale, (platform - cbar) / scale, lengths / scale
    target = (bs.astype(complex), cs.astype(complex), (ls**2).astype(complex))

    runs = []  # complete runs: dicts with x, status, counts
    pool = []  # every finite nonsingular endpoint seen
    attempts = 0
    out_of_time = False
    opts = options or TrackerOptions()
    strict = TrackerOptions(
        **{
            **opts.__dict__,
            "eta": min(opts.eta, STRICT.eta),
            "max_first_correction": min(opts.max_first_correction, STRICT.max_first_correction),
            "h_max": min(opts.h_max, STRICT.h_max),
        }
    )
    for round_ in range(retries + 1):
        g = complex(gamma) if (gamma is not None and round_ == 0) else _random_gamma(rng)
        x, status, info = track_parameter_homotopy(start.solutions, start.params, target, start.chart, g, opts)
        attempts += 1
        extra = [info["extra_finite"]]
        run = _run_summary(x, status, g)
        # failed or duplicated paths: the same homotopy again with a tighter step
        # control (a singular endpoint does not depend on the step, so is kept)
        redo = run["problem"] & (status != SINGULAR)
        few = run["problem"].sum() <= opts.retry_max_paths  # many: degenerate geometry
        in_time = time.perf_counter() - t_start < time_budget
        if redo.any() and not run["certified"] and few and in_time:
            x2, st2, info2 = track_parameter_homotopy(
                start.solutions[redo], start.params, target, start.chart, g, strict
            )
            attempts += 1
            extra.append(info2["extra_finite"])
            x, status = x.copy(), status.copy()
            x[redo], status[redo] = x2, st2
            run = _run_summary(x, status, g)
        runs.append(run)
        # endpoints of the run plus nonsingular solutions that Newton reached from the
        # endgame samples of singular-looking paths (all verified at the target)
        pool = _merge(pool, np.concatenate([x[status == FINITE], *extra]))
        if run["certified"] or len(pool) == N_SOLUTIONS:
            break
        if run["problem"].sum() > opts.retry_max_paths:
            break  # degenerate geometry: another gamma ends the same way
        if time.perf_counter() - t_start > time_budget:
            out_of_time = True
            break
    xs = np.array(pool).reshape(-1, 8)
    n_complex = len(xs)
    best = max(runs, key=lambda r: (r["certified"], r["distinct"] + r["counts"][INFINITY], -r["counts"][FAILED]))
    if n_complex == N_SOLUTIONS:
        n_inf = n_sing = 0
        certified, message = _conjugation_check(xs)
    elif best["certified"] and n_complex == best["distinct"]:
        n_inf, n_sing = best["counts"][INFINITY], 0
        certified, message = _conjugation_check(xs)
        if certified:
            message = f"{n_inf} solution(s) at infinity"
    else:
        n_inf, n_sing = best["counts"][INFINITY], best["counts"][SINGULAR]
        certified = False
        if best["certified"]:
            message = f"runs disagree ({n_complex} vs {best['distinct']} finite solutions)"
        else:
            message = best["message"]
    if out_of_time and not certified:
        message += f"; stopped retrying after {time_budget:g} s"
    n_inf = max(0, min(n_inf, N_SOLUTIONS - n_complex))
    n_sing = max(0, min(n_sing, N_SOLUTIONS - n_complex - n_inf))
    n_failed = N_SOLUTIONS - n_complex - n_inf - n_sing

    # complex poses in the input's frame and units
    tcs, rcs = pose_from_study(xs)
    tc = scale * tcs + bbar - np.einsum("nij,j->ni", rcs, cbar)
    with np.errstate(invalid="ignore", divide="ignore"):
        e = xs[:, :4] / np.sqrt(np.sum(xs[:, :4] ** 2, -1))[:, None]
    e = e * np.where(e[:, :1].real < 0, -1, 1)
    gq = 0.5 * np.einsum("nij,nj->ni", _qleft(_pure(tc)), e)
    study = np.concatenate([e, gq], -1)

    # real solutions: (nearly) real and their own conjugate, then real Newton
    size = 1 + np.abs(tcs).max(-1, initial=0)
    imag = np.maximum(np.abs(tcs.imag).max(-1, initial=0), np.abs(rcs.imag).max((-1, -2), initial=0)) / size
    realmask = (imag < real_tol) & _self_conjugate(tcs, rcs)
    ridx = np.nonzero(realmask)[0]
    tr, rr, resid = np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros(0)
    if len(ridx):
        tr, rr, resid = _real_newton(base, platform, lengths, tc[ridx].real, rcs[ridx].real)
        moved = np.linalg.norm(tr - tc[ridx].real, axis=-1) / scale + np.abs(rr - rcs[ridx].real).max((-1, -2))
        keep = moved < 1e-5
        if not keep.all():
            certified = False
            message = (message + "; " if message else "") + "real refinement moved a solution"
        ridx, tr, rr, resid = ridx[keep], tr[keep], rr[keep], resid[keep]
    signs, conds = [], []
    for ti, ri in zip(tr, rr):
        s_, c_ = platform_determinant_sign(base, platform, ti, ri)
        signs.append(s_)
        conds.append(c_)

    sing_t = np.zeros((0, 3), complex)
    sing_r = np.zeros((0, 3, 3), complex)
    if n_sing:
        ts, rs = pose_from_study(best["x"][best["status"] == SINGULAR])
        sing_t = scale * ts + bbar - np.einsum("nij,j->ni", rs, cbar)
        sing_r = rs

    return HomotopyResult(
        study=study,
        t_complex=tc,
        R_complex=rcs,
        t_real=tr,
        R_real=rr,
        residual_real=resid,
        det_sign=np.array(signs, int),
        condition=np.array(conds, float),
        real_index=ridx,
        n_complex=n_complex,
        n_real=len(ridx),
        n_infinity=n_inf,
        n_singular=n_sing,
        n_failed=n_failed,
        status=best["status"].astype(str),
        certified=bool(certified),
        message=message,
        singular_t=sing_t,
        singular_R=sing_r,
        attempts=attempts,
        seconds=time.perf_counter() - t_start,
        gamma=best["gamma"],
    )


def _run_summary(x, status, gamma):
    """Counts of one complete run, its distinct finite endpoints and its problem paths
    (failed, singular, or sharing an endpoint with another path)."""
    counts = {k: int(np.sum(status == k)) for k in (FINITE, INFINITY, SINGULAR, FAILED)}
    fin = np.nonzero(status == FINITE)[0]
    problem = (status == FAILED) | (status == SINGULAR)
    distinct = 0
    if len(fin):
        first, rep = _unique_rows(_pose_keys(x[fin]))
        distinct = len(first)
        mult = np.bincount(rep, minlength=len(fin))
        problem[fin[mult[rep] > 1]] = True
    run = {"x": x, "status": status, "counts": counts, "distinct": distinct, "problem": problem, "gamma": gamma}
    run["certified"], run["message"] = _certify_run(run)
    return run


def _certify_run(run):
    c = run["counts"]
    if c[FAILED]:
        return False, f"{c[FAILED]} path(s) failed"
    if c[SINGULAR]:
        return False, f"{c[SINGULAR]} path(s) ended at singular solutions"
    if run["distinct"] != c[FINITE]:
        return False, f"{c[FINITE] - run['distinct']} duplicated endpoint(s) (path jumping)"
    if c[FINITE] + c[INFINITY] != N_SOLUTIONS:
        return False, "counts do not add up"
    return True, ""


def _self_conjugate(t, r):
    """For each solution: is its complex conjugate nearest to itself (a real solution)
    rather than to another solution?"""
    k = np.concatenate([t, r.reshape(-1, 9)], -1)
    if len(k) == 0:
        return np.zeros(0, bool)
    d = np.linalg.norm(np.conj(k)[:, None, :] - k[None, :, :], axis=-1)
    return np.argmin(d, axis=1) == np.arange(len(k))


def _conjugation_check(x):
    """Real input: the finite solutions must be closed under complex conjugation."""
    k = _pose_keys(x)
    if len(k):
        d = np.linalg.norm(np.conj(k)[:, None, :] - k[None, :, :], axis=-1).min(1)
        if np.any(d > 1e-6 * (1 + np.linalg.norm(k, axis=-1))):
            return False, "finite solutions not closed under conjugation"
    return True, ""
