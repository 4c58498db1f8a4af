"""Rigorous interval linear algebra on stacks of small matrices (one per box), in NumPy.

Interval matrices are held in midpoint-radius form ``<m, r>`` = {M : |M - m| <= r}
(entrywise), the form in which a product is a few floating-point matrix products (Rump,
"Fast and parallel interval arithmetic", BIT 39, 1999):

    <Am, Ar> <Bm, Br>  ⊆  <Am Bm, |Am| Br + Ar (|Bm| + Br)>.

Rounding: NumPy cannot switch the rounding mode, so each computed midpoint's error is bounded
a priori: a dot product of length n evaluated in any order (BLAS blocking, FMA) errs by at most
gamma_n sum |a_k b_k|, gamma_n = n u / (1 - n u), u = 2^-53 (Higham, Accuracy and Stability of
Numerical Algorithms, 3.1). That term goes into the radius, and every radius (a sum of
non-negative floating-point terms, itself rounded) is multiplied by ``1 + 4 (n + 4) u`` and
raised by a tiny absolute amount for underflow.

The inverse over a box: with ``C ≈ mid(A)^-1`` (floating point) and ``E = I - C A`` enclosed,
``||E||_inf <= beta < 1`` proves every A in the box regular, and then A^-1 = C + (I - E)^-1 E C
lies in ``C ± rho`` with column bounds ``rho_j = || |E| |C| e_j ||_inf / (1 - beta)``; one
Krawczyk-type step ``A^-1 ∈ C + [E] [A^-1]`` (intersected) tightens it.
"""

from __future__ import annotations

import numpy as np

U = 2.0**-53
TINY = 1e-300


def gamma(n: int) -> float:
    return n * U / (1 - n * U)


def round_up(r, n):
    """``r`` (a computed sum of n non-negative rounded terms) raised above its exact value."""
    return r * (1 + 4 * (n + 4) * U) + TINY


def from_bounds(lo, hi):
    """``<m, r>`` enclosing ``[lo, hi]`` (infinite bounds give an infinite radius)."""
    with np.errstate(invalid="ignore", over="ignore"):
        m = 0.5 * lo + 0.5 * hi
        m = np.where(np.isfinite(m), m, 0.0)
        r = np.maximum(m - lo, hi - m)
    return m, round_up(r, 1)


def bounds(m, r):
    """``[lo, hi]`` enclosing ``<m, r>``."""
    lo = m - r
    hi = m + r
    return round_out(lo, hi)


def round_out(lo, hi):
    """``[lo, hi]`` (each the result of one rounded operation) widened by an ulp each way."""
    step_lo = np.abs(lo) * 2.0**-52 + 2.0**-1074
    step_hi = np.abs(hi) * 2.0**-52 + 2.0**-1074
    return lo - step_lo, hi + step_hi


def mag(m, r):
    """An upper bound of |x| over ``<m, r>``."""
    return round_up(np.abs(m) + r, 1)


def matmul(am, ar, bm, br):
    """``<Am, Ar> @ <Bm, Br>`` over the last two axes (broadcast over the others)."""
    n = am.shape[-1]
    cm = _mm(am, bm)
    abs_bm = np.abs(bm)
    # |Am| Br + gamma_n |Am| |Bm| as one product |Am| (Br + gamma_n |Bm|): three products
    # instead of four; the two extra roundings of each (Br + gamma_n |Bm|) are covered by
    # round_up with n + 2 terms
    with np.errstate(invalid="ignore"):  # 0 * inf radii: NaN, never proved (see il.inverse)
        t = gamma(n) * abs_bm
        t += br
        r = _mm(np.abs(am), t)
        abs_bm += br
        r += _mm(ar, abs_bm)
    return cm, _round_up_finite(r, n + 2)


def _round_up_finite(r, n):
    """``round_up(r, n)`` in place, NaN (of 0 * inf) as +inf."""
    r *= 1 + 4 * (n + 4) * U
    r += TINY
    r[np.isnan(r)] = np.inf
    return r


def _mm(a, b):
    """``a @ b`` for stacks (box, ..., rows, cols) with one product per box where the middle
    axes allow: where the right factor is one matrix per box (its middle axes 1), the left's
    stacked rows times it (measured 1.35-1.6x faster for (256, 6, 6, 6, 6) by (256, 1, 1, 6, 6)
    than one tiny product per matrix); where each middle axis is 1 in one factor (an outer
    product of two stacks, e.g. (256, 6, 1, 3, 6) by (256, 1, 6, 6, 6)), the left's stacked
    rows times the right's stacked columns (measured 1.0 -> 0.34 ms for that pair). Any
    summation order is covered by the a-priori error bound gamma_n."""
    if a.ndim < 4 or a.ndim != b.ndim or a.shape[0] != b.shape[0] or a.shape[-1] != b.shape[-2]:
        return a @ b
    n, mid_a, mid_b = a.shape[0], a.shape[1:-2], b.shape[1:-2]
    if all(s == 1 for s in mid_b):  # (n, ..., r, c) @ (n, 1.., c, d)
        out = a.reshape(n, -1, a.shape[-1]) @ b.reshape(n, b.shape[-2], b.shape[-1])
        return out.reshape(*a.shape[:-1], b.shape[-1])
    if any(s != 1 for s in mid_a) and all(x == 1 or y == 1 for x, y in zip(mid_a, mid_b)):
        return _outer_mm(a, b)
    return a @ b


def _outer_mm(a, b):
    """``a @ b`` where every middle axis is 1 in ``a`` or in ``b``: (n, Pa r, c) @ (n, c, Pb d)
    per box, then the axes back in broadcast order."""
    n, (r, c), d = a.shape[0], a.shape[-2:], b.shape[-1]
    mid_a, mid_b = a.shape[1:-2], b.shape[1:-2]
    axes_a = [i for i, s in enumerate(mid_a) if s != 1]
    axes_b = [i for i, s in enumerate(mid_b) if s != 1]
    sizes_b = [mid_b[i] for i in axes_b]
    right = np.moveaxis(b.reshape(n, *sizes_b, c, d), -2, 1).reshape(n, c, -1)  # (n, c, Pb d)
    out = (a.reshape(n, -1, c) @ right).reshape(n, *[mid_a[i] for i in axes_a], r, *sizes_b, d)
    # out's axes: 0, a's middle axes, r, b's middle axes, d: permuted to the broadcast order
    where = {ax: 1 + j for j, ax in enumerate(axes_a)}
    where.update({ax: 2 + len(axes_a) + j for j, ax in enumerate(axes_b)})
    perm = [0, *[where[i] for i in range(len(mid_a)) if i in where], 1 + len(axes_a), out.ndim - 1]
    shape = (n, *[max(x, y) for x, y in zip(mid_a, mid_b)], r, d)
    return out.transpose(perm).reshape(shape)


def point_matmul(a, bm, br):
    """A point matrix ``a`` times ``<Bm, Br>``."""
    n = a.shape[-1]
    with np.errstate(invalid="ignore"):  # |a| Br + gamma_n |a| |Bm| as one product (see matmul)
        r = np.abs(a) @ (br + gamma(n) * np.abs(bm))
    return a @ bm, round_up(np.where(np.isnan(r), np.inf, r), n + 2)


def add(am, ar, bm, br):
    c = am + bm
    return c, round_up(ar + br + U * np.abs(c), 2)


def intersect(am, ar, bm, br):
    """``<Am, Ar> ∩ <Bm, Br>`` (enclosed); both must contain the quantity."""
    alo, ahi = bounds(am, ar)
    blo, bhi = bounds(bm, br)
    return from_bounds(np.maximum(alo, blo), np.minimum(ahi, bhi))


def inverse(am, ar, weights=None, refine: int = 1):
    """Enclose ``{A^-1 : A in <Am, Ar>}`` for a stack ``(..., n, n)``.

    Returns ``(regular, beta, C, jm, jr)``: ``regular[b]`` proves every matrix of box b
    nonsingular (``beta[b]``, a bound of ``||I - C A||`` in the norm weighted by ``weights``,
    is < 1), ``C`` the floating-point inverses of the midpoints and ``<jm, jr>`` the enclosure
    of the inverses (infinite where not regular).

    ``weights`` (d, positive, one per row of A^-1): the vector norm ``max_i |y_i| / d_i`` and its
    induced matrix norm ``||D^-1 M D||_inf``; with d the magnitudes of A^-1's rows (1 for
    position rows, 1/L for angle rows) every test is independent of the units.
    """
    n = am.shape[-1]
    d = np.ones(n) if weights is None else np.asarray(weights, float)
    c = _safe_inv(am)
    eye = np.eye(n)
    ca_m, ca_r = point_matmul(c, am, ar)  # C A
    em = eye - ca_m
    er = round_up(ca_r + U * np.abs(em), n)
    e_mag = np.abs(em) + er
    beta = round_up(round_up(e_mag @ d, n) / d, 1).max(axis=-1)  # ||D^-1 |E| D||_inf
    regular = np.isfinite(beta) & (beta < 1)
    denom = np.where(regular, 1 - beta, 1.0)
    denom = denom * (1 - 4 * U)  # below the exact 1 - beta
    col = (round_up(e_mag @ np.abs(c), n) / d[:, None]).max(axis=-2)  # || |E| |C| e_j ||_d per column j
    rho = round_up(col / denom[..., None], 2)
    radius = round_up(d[:, None] * rho[..., None, :], 1)  # |A^-1 - C|_ij <= d_i rho_j
    jr = np.broadcast_to(radius, am.shape).copy()
    jm = c.copy()
    for _ in range(refine):
        pm, pr = matmul(em, er, jm, jr)
        km, kr = add(c, np.zeros_like(c), pm, pr)
        jm, jr = intersect(jm, jr, km, kr)
    jm = np.where(regular[..., None, None], jm, 0.0)
    jr = np.where(regular[..., None, None], jr, np.inf)
    return regular, beta, c, jm, jr


def _safe_inv(a):
    """Floating-point inverses; a singular (or non-finite) matrix gets zeros (never proved regular)."""
    good = np.isfinite(a).all(axis=(-2, -1))
    safe = np.where(good[..., None, None], a, np.eye(a.shape[-1]))
    try:
        inv = np.linalg.inv(safe)
    except np.linalg.LinAlgError:
        inv = np.zeros_like(safe)
        flat_in, flat_out = safe.reshape(-1, *safe.shape[-2:]), inv.reshape(-1, *safe.shape[-2:])
        for k, mat in enumerate(flat_in):
            try:
                flat_out[k] = np.linalg.inv(mat)
            except np.linalg.LinAlgError:
                flat_out[k] = 0.0
    finite = np.asarray(np.isfinite(inv).all(axis=(-2, -1)))
    return np.where((good & finite)[..., None, None], inv, 0.0)
