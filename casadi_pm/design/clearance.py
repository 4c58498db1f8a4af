"""Leg-body clearance (``constraints.leg_clearance``), symbolic and numeric.

Each leg is a body: one capsule of radius r from the base joint centre b to the platform
joint centre c, or two, a cylinder of radius r_c from b along the leg for the fixed
length L_c (to e = b + L_c (c - b)/|c - b|) and a rod of radius r_r from e to c: the rod
part inside the cylinder is hidden, so the split moves with the stroke.  Two capsules
keep ``clearance`` between their surfaces when the distance d of their axis segments is
at least R = r_i + r_j + clearance.  Every body of one leg is checked against every body
of the other, for every listed pair (default: all pairs, not only consecutive legs).

Segment-segment distance, smoothed for IPOPT (documented bound).  With the segments
P(s) = p0 + s d1, Q(t) = q0 + t d2, s, t in [0, 1], the exact closest points are
    s1 = clamp(s_line),  t1 = clamp((b s1 + f)/e),  s2 = clamp((b t1 - c)/a)
(a = d1.d1, b = d1.d2, e = d2.d2, c = d1.(p0 - q0), f = d2.(p0 - q0), s_line =
(b f - c e)/(a e - b^2) the closest point of the infinite lines; exact whenever a, e > 0,
the usual closed form).  Each clamp(x, 0, 1) = (|x| - |x - 1| + 1)/2 is smoothed by
|y| -> sqrt(y^2 + eps^2): C-infinity and branch-free (a piecewise-polynomial C2 clamp
measured twice the Hessian instructions), slope in (0, 1), at most eps/2 from the clamp;
eps = (3/8) delta / |segment|, delta the ``smoothing`` length, so each clamp moves its point
by at most 3 delta/16.

Parallel segments.  s_line is 0/0 there and jumps from one end to the other as a leg tilts
through parallelism (the lines cross at +-infinity); dividing by a e - b^2 + 1e-12 a e gave
the right value but derivatives ~1/1e-12 (gradient 5e5, Hessian 3e21 at two exactly
parallel legs: IPOPT stopped in Error_In_Step_Computation, or at its iteration limit on
tests/problems/clearance_parallel_legs.yaml).  s_line is the minimiser of the
squared point-line distance G(s) (curvature (a e - b^2)/e); adding mu/e (s - 1/2)^2 gives
    s_reg = (b f - c e + mu/2)/(a e - b^2 + mu) = w s_line + (1 - w)/2,
    mu = (3 delta/2)^2 e,  w = sin^2(th)/(sin^2(th) + kappa),  kappa = (3 delta/2)^2/a,
th the angle of the legs: a rational function with denominator >= mu > 0, so value and
derivatives are smooth and bounded through th = 0, where s_reg = 1/2 (the middle of P)
and the two further clamps give the point-segment answer (exact: for parallel segments
any s1 in [0, 1] does).  mu/(a e) = kappa dwarfs the rounding of a e - b^2 for any delta
above 1e-7 |d1|.  Its cost: |clamp(s_reg) - clamp(s_line)| <= (1 - w)/2 (s_reg lies
between s_line and 1/2), and the distance reached from a start s,
A(s) = dist(pi_Q(P(s)), P) (pi_Q the closest point of segment Q), is Lipschitz in s with
constant |d1| sin(th) cos(th) (derivation: write the lines X + sigma u and
X + h n + tau (cos th u + sin th v); where pi_Q is unclamped its image moves along Q at
cos th per unit sigma, and the gradient of dist(., P) is normal to u, or, when the
back-projection sigma cos^2 th falls before P's near end sigma_0, has u-part
(sigma cos^2 th - sigma_0) against a v-part sigma cos th sin th, both giving
|dA/dsigma| <= sin th cos th), so the start error costs at most
|d1| sin(th) (1 - w)/2 <= |d1| sqrt(kappa)/4 = 3 delta/8.  Through parallelism s_reg sweeps
[0, 1] within |th| ~ kappa |d1|/h_v (h_v the offset of the legs in the tilt plane), where
the row's curvature is large but finite (~2e5 for the legs of tests/oracles/
test_clearance.py, against 1e19-1e21 before).

Error bound: d_s = |P(s2) - Q(t1)| is at most 3 delta/16 (last clamp) above the distance
from Q(t1) to P, Q(t1) is at most 3 delta/16 (middle clamp) from pi_Q(P(s1)), and A(s1)
exceeds A(clamp(s_reg)) by at most 3 delta/16 (first clamp, |d1| eps/2) and that A(exact
start) = d by at most 3 delta/8: all 1-Lipschitz steps, d <= d_s <= d + 15 delta/16 (d_s
is a distance of points of the two segments, the smooth clamps staying in (0, 1)).  The
error is largest near a segment end or at legs ~sqrt(kappa) from parallel, and decays like
eps^2 away from the ends.
The NLP row is made conservative by that bound:
    1 - exp(1 - D / (R + delta)) >= 0,   D = sqrt(d_smooth^2 + (delta/16)^2),
with |D - d| <= delta (the delta/16 keeps the sqrt smooth where two axes cross), so
every accepted design keeps the true surface gap >= clearance, and the gap of an active
row lies in [clearance, clearance + 2 delta] (the report's "active" flag).  The row is
dimensionless, equals D/(R + delta) - 1 to first order where it matters (near 0), and
saturates at 1 for legs far apart, so those exert no barrier force: measured on
problems/hexapod_workspace.yaml with joint cones, the unsaturated D/(R + delta) - 1
(15 rows per pose, 1500 rows, values up to ~25) let IPOPT's barrier -mu sum log(g) pull
the design towards spread legs and stall at the iteration limit (objective 3.26 at 45/35
deg cones); saturated, it converges in 41 iterations to the optimum of the cones alone
(1.16283).  The squared distance d^2/(R + delta)^2 - 1 failed the same way without cones.

:func:`segment_distance` is the independent NumPy check used by the report: the minimum
of the convex distance over the (s, t) square as the smaller of the interior critical
point (when it lies in the square) and the four edges (point-segment distances), no
clamping formula shared with the symbolic side.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

FORMULATION = (
    "1 - exp(1 - D/(R + delta)) >= 0, D = sqrt(d_s^2 + (delta/16)^2), R = r_i + r_j + clearance, delta = smoothing; "
    "d_s = segment distance with clamps smoothed by |y| -> sqrt(y^2 + eps^2) and the line solution "
    "regularised towards the segment middle (smooth through parallel legs), |D - d| <= delta"
)


def margin(lc) -> float:
    """The bound on the smoothed row's distance error, added to the required distance."""
    return lc.smoothing


def bodies(lc, b, c):
    """The capsules of one leg: [(name, p0, p1, radius)]; b, c its joint centres (CasADi
    column 3-vectors, or NumPy arrays (..., 3))."""
    if not lc.split:
        return [("leg", b, c, lc.radius)]
    u = c - b
    if isinstance(u, (ca.SX, ca.MX, ca.DM)):
        length = ca.sqrt(ca.dot(u, u))
    else:
        length = np.linalg.norm(u, axis=-1, keepdims=True)
    e = b + lc.cylinder_length * u / length
    return [("cylinder", b, e, lc.cylinder_radius), ("rod", e, c, lc.rod_radius)]


def _smooth_clamp(x, eps2):
    """clamp(x, 0, 1) = (|x| - |x - 1| + 1)/2 with |y| smoothed to sqrt(y^2 + eps^2): C-infinity,
    no branch (cheap second derivatives), slope in (0, 1), within eps/2 of the clamp."""
    return (ca.sqrt(x * x + eps2) - ca.sqrt((x - 1) * (x - 1) + eps2) + 1) / 2


def smooth_distance2(p0, p1, q0, q1, delta):
    """Squared distance of the segments p0-p1 and q0-q1 (CasADi), clamps smoothed over ``delta``."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    tiny = (1e-9 * delta) ** 2  # a degenerate segment gives a finite value, not NaN
    a, e, b = ca.dot(d1, d1) + tiny, ca.dot(d2, d2) + tiny, ca.dot(d1, d2)
    c, f = ca.dot(d1, r), ca.dot(d2, r)
    # eps = (3/8) delta / |segment|: each clamp moves its point by at most 3/16 delta
    es, et = (3 * delta / 8) ** 2 / a, (3 * delta / 8) ** 2 / e
    # the line solution pulled towards the middle of P by mu: smooth through parallel legs, at
    # most 3/8 delta on the distance (module docstring); mu/(a e) = (3 delta/2)^2/a dwarfs the
    # rounding of a e - b^2 (1e-16 a e) for any delta above 1e-7 |segment|
    mu = (3 * delta / 2) ** 2 * e
    s = _smooth_clamp((b * f - c * e + mu / 2) / (a * e - b * b + mu), es)
    t = _smooth_clamp((b * s + f) / e, et)
    s = _smooth_clamp((b * t - c) / a, es)
    w = r + s * d1 - t * d2
    return ca.dot(w, w)


def clearance_rows(lc, base, plat) -> tuple:
    """(rows g >= 0, labels): every body pair of every listed leg pair; ``base``, ``plat`` (m, 3)."""
    m = margin(lc)
    rows, labels = [], []
    for k, l in lc.pairs:
        bk, bl = (bodies(lc, base[i, :].T, plat[i, :].T) for i in (k, l))
        for name_k, p0, p1, rk in bk:
            for name_l, q0, q1, rl in bl:
                need = rk + rl + lc.clearance + m
                d2 = smooth_distance2(p0, p1, q0, q1, lc.smoothing) + (lc.smoothing / 16) ** 2
                rows.append(1 - ca.exp(1 - ca.sqrt(d2) / need))
                labels.append((k, l, name_k, name_l))
    return rows, labels


def _point_segment(p, q0, q1):
    """Distance of points p to segments q0-q1, arrays (..., 3): the projection, clamped."""
    d = q1 - q0
    dd = np.einsum("...i,...i", d, d)
    t = np.clip(np.einsum("...i,...i", p - q0, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (q0 + t[..., None] * d), axis=-1)


def segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """Independent check (NumPy, vectorised): the distance of segments p0-p1 and q0-q1, (..., 3)."""
    p0, p1, q0, q1 = np.broadcast_arrays(*(np.asarray(x, float) for x in (p0, p1, q0, q1)))
    edges = np.minimum.reduce(
        [_point_segment(p0, q0, q1), _point_segment(p1, q0, q1), _point_segment(q0, p0, p1), _point_segment(q1, p0, p1)]
    )
    # interior critical point: grad of |p0 + s d1 - q0 - t d2|^2 = 0, a 2x2 system
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, b, e = (np.einsum("...i,...i", x, y) for x, y in ((d1, d1), (d1, d2), (d2, d2)))
    c, f = np.einsum("...i,...i", d1, r), np.einsum("...i,...i", d2, r)
    det = a * e - b * b
    ok = det > 1e-14 * a * e  # parallel segments: the minimum is on an edge
    safe = np.where(ok, det, 1.0)
    s, t = (b * f - c * e) / safe, (a * f - b * c) / safe
    inside = ok & (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)
    interior = np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)
    return np.where(inside, np.minimum(interior, edges), edges)


def pair_gaps(lc, base, plat) -> tuple:
    """Surface gaps (distance minus radii) of every body pair of every listed leg pair, and
    their labels; ``base``, ``plat`` (K, m, 3) -> (K, n_rows), in :func:`clearance_rows`' order.
    The segments of every row are stacked and measured in one :func:`segment_distance` call
    (one call per row cost 0.1 s of the box search's 0.2 s local maximisations, measured)."""
    base, plat = np.asarray(base, float), np.asarray(plat, float)
    segments, radii, labels = [], [], []
    for k, l in lc.pairs:
        bk, bl = (bodies(lc, base[:, i, :], plat[:, i, :]) for i in (k, l))
        for name_k, p0, p1, rk in bk:
            for name_l, q0, q1, rl in bl:
                segments.append(np.broadcast_arrays(p0, p1, q0, q1))
                radii.append(rk + rl)
                labels.append((k, l, name_k, name_l))
    if not segments:
        return np.zeros((base.shape[0], 0)), labels
    p0, p1, q0, q1 = (np.stack([seg[j] for seg in segments], axis=-2) for j in range(4))  # (K, n_rows, 3)
    return segment_distance(p0, p1, q0, q1) - np.asarray(radii, float), labels
