"""Second-order pieces of the box enclosures (certify/box_eval.py): the curvature of the pose
maps over a box, Taylor remainders, and the Perron scaling of the regularity test.

Over a box ``X`` with midpoint ``m`` and radii ``r``, Taylor's theorem (for each entry ``f``
of A or of the cone rows g, with its own point ``xi`` of the segment from m to x) gives

    f(x) = f(m) + sum_k f_k(m) t_k + 1/2 sum_kl f_kl(xi) t_k t_l,   t = x - m,

so ``|f(x) - f(m) - f'(m) t| <= 1/2 sum_kl |f_kl|(X) r_k r_l``: the first-order part is taken
at the midpoint (a point enclosure, tight) and only the remainder over the box. The natural
extension of ``dA/dx_k`` over a box is wide (measured on the H-811-class box, a quarter of
its width per coordinate: the bound of rho(|M|) of the regularity test 1.01 with it, 0.24
with dA/dx at the midpoint, 0.20 sampled): with the remainder it is 0.49, and a box of that
size is proved regular instead of being split 64 times more.

The regularity test needs ``rho(|M|) < 1`` for a non-negative bound ``P >= |M|``; any
positive vector ``v`` with ``P v <= mu v`` proves ``rho(P) <= mu`` (Collatz-Wielandt). A few
power iterations from the unit weights (1 for lengths, 1/L for angles) give ``v`` close to
P's Perron vector, measured 1.8x below the weighted infinity norm on such boxes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import interval_linalg as il
from .interval_graph import IntervalGraph

PERRON_STEPS = 4
# the pairs k <= l of pose coordinates (rows ku, lu) and, per (k, l), the index of its pair:
# a product with the symmetric H_kl is done for the 21 pairs and spread to all 36
_KU, _LU = np.triu_indices(6)
_PAIR = np.empty((6, 6), int)
_PAIR[_KU, _LU] = _PAIR[_LU, _KU] = np.arange(_KU.size)
PAIRS = (_KU, _LU, _PAIR)


class Curvature:
    """``d2A/dx_k dx_l`` and ``d2g/dx_k dx_l`` over boxes, built once per design.

    ``A = dq/dx``, so ``d2A_ij/dx_k dx_l = d3q_i/dx_j dx_k dx_l`` is symmetric in (j, k, l):
    56 distinct third derivatives per leg instead of 216, and each of them only involves its
    own leg; ``d2g_c/dx_k dx_l`` likewise 21 instead of 36 per cone row. The graph holds only
    those, with common subexpressions merged (``casadi.cse``, which changes no operation):
    measured on the H-811-class hexapod 7835 instructions instead of 27535, 0.065 s per 256
    boxes instead of 0.73-1.03 s. The full tensors are gathered from it by index."""

    def __init__(self, q, g, p, x, design, n_cones: int):
        n_x = x.numel()
        a = ca.jacobian(q, x)
        da = ca.jacobian(ca.vec(a), x)  # rows j * m + i (vec of A, column-major), columns k
        m = q.numel()
        pairs = [(j, k) for j in range(n_x) for k in range(j, n_x)]
        hess = ca.vertcat(*[da[j * m + i, k] for i in range(m) for j, k in pairs])
        third = ca.jacobian(hess, x)
        triples = {t: n for n, t in enumerate((j, k, l) for j, k in pairs for l in range(k, n_x))}
        rows_a = [third[i * len(pairs) + pairs.index((j, k)), l] for i in range(m) for j, k, l in triples]
        dg = ca.jacobian(g, x)
        hg = ca.jacobian(ca.vec(dg), x)  # rows k * n_cones + c, columns l
        rows_g = [hg[k * n_cones + c, l] for c in range(n_cones) for k, l in pairs]
        # two graphs: most boxes need the objective only, thus d3q only (certify/box_eval.py)
        f = ca.Function("certify_curvature", [p, x], [ca.cse(ca.vertcat(*rows_a))], ["p", "x"], ["d3q"])
        self.graph = IntervalGraph(f, design)
        self.cone_graph = None
        if n_cones:
            f = ca.Function("certify_cone_curvature", [p, x], [ca.cse(ca.vertcat(*rows_g))], ["p", "x"], ["d2g"])
            self.cone_graph = IntervalGraph(f, design)
        self.n_cones = n_cones
        # gathers: h[k, l, i, j] = d3q_i / (sorted j, k, l); hg[c, k, l] = d2g_c / (sorted k, l)
        self._index_a = np.empty((n_x, n_x, m, n_x), int)
        for k, l, i, j in np.ndindex(n_x, n_x, m, n_x):
            self._index_a[k, l, i, j] = i * len(triples) + triples[tuple(sorted((j, k, l)))]
        self._index_g = np.empty((n_cones, n_x, n_x), int)
        for c, k, l in np.ndindex(n_cones, n_x, n_x):
            self._index_g[c, k, l] = c * len(pairs) + pairs.index((min(k, l), max(k, l)))

    def enclose(self, lo, hi, rad, cones: bool = True):
        """``(h_m, h_r)`` (n, k, l, 6, 6) enclosing d2A/dx_k dx_l and ``hg`` (n, cones, k, l)
        bounding |d2g/dx_k dx_l| over the boxes; zero for boxes of no width (unused there),
        and ``hg`` zero (not computed) without ``cones``."""
        n, c = lo.shape[0], self.n_cones
        h_m, h_r = np.zeros((n, 6, 6, 6, 6)), np.zeros((n, 6, 6, 6, 6))
        hg = np.zeros((n, c, 6, 6))
        wide = np.flatnonzero(rad.max(axis=1) > 0)
        if wide.size:
            ((v_lo, v_hi),) = self.graph.enclose(lo[wide], hi[wide])
            v_m, v_r = il.from_bounds(v_lo, v_hi)
            h_m[wide], h_r[wide] = v_m[:, self._index_a], v_r[:, self._index_a]
            if c and cones and self.cone_graph is not None:
                ((g_lo, g_hi),) = self.cone_graph.enclose(lo[wide], hi[wide])
                hg[wide] = il.mag(*il.from_bounds(g_lo, g_hi))[:, self._index_g]
        return (h_m, h_r), hg


def remainder(h_mag, rad):
    """``1/2 sum_kl h_mag[..., k, l, :, :] r_k r_l`` (the Taylor remainder's bound; NaN of
    0 * inf as inf)."""
    rr = rad[:, :, None] * rad[:, None, :]  # (n, k, l)
    extra = h_mag.ndim - 3
    with np.errstate(invalid="ignore"):
        terms = h_mag * rr.reshape(rr.shape + (1,) * extra)
        s = 0.5 * il.round_up(terms.sum(axis=(1, 2)), 36)
    return np.where(np.isnan(s), np.inf, s)


def remainder_rows(h_mag, rad):
    """``1/2 sum_kl h_mag[:, row, k, l] r_k r_l`` for (n, rows, k, l) bounds."""
    with np.errstate(invalid="ignore"):
        terms = h_mag * (rad[:, None, :, None] * rad[:, None, None, :])
        s = 0.5 * il.round_up(terms.sum(axis=(2, 3)), 36)
    return np.where(np.isnan(s), np.inf, s)


def centred_slope(mid_lo, mid_hi, h_mag, rad):
    """``f_k(m) ± sum_l |f_kl| r_l`` with the l axis after the k axis of ``h_mag``."""
    with np.errstate(invalid="ignore"):
        spread = il.round_up((h_mag * rad).sum(axis=-1), 6)
    spread = np.where(np.isnan(spread), np.inf, spread)
    return il.round_out(mid_lo - spread, mid_hi + spread)


def perron(p_abs, d):
    """``(v, mu)``: positive ``v`` (n, 6) and ``mu`` (n,) with ``p_abs v <= mu v`` rigorously
    (``mu`` rounded up), so ``rho(p_abs) <= mu``; ``mu`` inf where ``p_abs`` is not finite."""
    n = p_abs.shape[0]
    finite = np.isfinite(p_abs).all(axis=(1, 2))
    p = np.where(finite[:, None, None], p_abs, 0.0)
    v = np.broadcast_to(d, (n, d.size)).copy()
    for _ in range(PERRON_STEPS):
        w = (p @ v[:, :, None])[:, :, 0] + 1e-9 * v.max(axis=1, keepdims=True) * d / d.max()
        v = w / w.max(axis=1, keepdims=True)
    mu = il.round_up(il.round_up((p @ v[:, :, None])[:, :, 0], 6) / v, 1).max(axis=1)
    return v, np.where(finite, mu, np.inf)


def entry_hessian(wj, j_box, da, ha):
    """Bounds ``|d2e/dx_k dx_l|`` (n, k, l, entries) over the boxes of the entries ``e = W J``:
    ``d2J/dx_k dx_l = J D_k J D_l J + J D_l J D_k J - J H_kl J`` (``D_k = dA/dx_k``,
    ``H_kl = d2A/dx_k dx_l``), each factor enclosed over the box (``wj = W J``, ``j_box = J``
    as midpoint-radius pairs, ``da`` (n, k, 6, 6), ``ha`` (n, k, l, 6, 6))."""
    n = wj[0].shape[0]
    j5 = (j_box[0][:, None, None], j_box[1][:, None, None])
    wjd = il.matmul(wj[0][:, None], wj[1][:, None], *da)  # W J D_k, (n, k, rows, 6)
    jd = il.matmul(j_box[0][:, None], j_box[1][:, None], *da)  # J D_l
    t_m, t_r = il.matmul(wjd[0][:, :, None], wjd[1][:, :, None], jd[0][:, None], jd[1][:, None])
    t_m, t_r = il.matmul(t_m, t_r, *j5)  # W J D_k J D_l J, (n, k, l, rows, 6)
    ku, lu, pair = PAIRS  # H_kl = H_lk: for k <= l, then spread
    s_m, s_r = il.matmul(wj[0][:, None], wj[1][:, None], ha[0][:, ku, lu], ha[1][:, ku, lu])
    s_m, s_r = il.matmul(s_m, s_r, j_box[0][:, None], j_box[1][:, None])  # W J H_kl J, (n, 21, rows, 6)
    s_m, s_r = s_m[:, pair], s_r[:, pair]
    h_m = t_m + t_m.transpose(0, 2, 1, 3, 4) - s_m
    h_r = il.round_up(t_r + t_r.transpose(0, 2, 1, 3, 4) + s_r + 3 * il.U * (np.abs(t_m) * 2 + np.abs(s_m)), 6)
    mag = il.round_up(np.abs(h_m) + h_r, 1)
    mag = np.where(np.isnan(mag), np.inf, mag)
    return mag.reshape(n, 6, 6, -1)
