"""Leg clearance and the interference rule over a box of poses: rigorous lower bounds of the
distances of the leg segments, for the certificate's branch and bound (certify/certificate.py).

The bodies are design/clearance.py's capsules (one of ``radius`` from the base joint centre
b to the platform joint centre c, or a cylinder b-e and a rod e-c, ``e = b + L_c (c - b)/|c -
b|``): a body pair keeps ``clearance`` between its surfaces when the distance of the axis
segments is at least ``R = r_i + r_j + clearance``; the exchange (design/exchange.py) calls
it violated when the gap is below ``clearance (1 - VIOLATION_RTOL)``, and this module proves
``dist >= R - VIOLATION_RTOL clearance`` over the box (no laxer than that judgement).

The proof: a separating direction.  For any vector n and segments S = [P0, P1], T = [Q0, Q1],
    dist(S, T) >= min_{i,j} n.(P_i - Q_j) / |n|
(n.y over a segment is smallest at an endpoint, and n.(y - z) <= |n| |y - z|), and the bound
is exact for n along the closest points' difference (the distance of two convex sets is the
best separation of their projections).  So n is taken, per box and body pair, from the
closest points of the segments at the box's midpoint m in floating point (any n is sound; its
accuracy only sets the tightness), and the four scalar functions ``n.(P_i(x) - Q_j(x))`` are
bounded below over the box by interval arithmetic: the natural extension of the endpoints
(certify/interval_graph.py, outward rounding; the base joints are constants, the platform
joints ``t + R(phi, psi, theta) p_i`` and e closed-form in x) intersected with the centred form
``n.(P_i - Q_j)(m) - sum_k |n.d(P_i - Q_j)/dx_k|(X) r_k``, the sums rounded up a priori as in
certify/interval_linalg.py.  This contains the Lipschitz argument the brief of issue 22
suggested and is tighter: ``n.(P_i(x) - Q_j(x)) >= n.(P_i - Q_j)(m) - |v_i - w_j|`` with v, w
the endpoints' displacements from m.  (Note that the distance is not 1-Lipschitz in the
largest single endpoint displacement: moving both segments towards each other by delta
lowers it by 2 delta; the bound over the box is ``d(m) - max_{i,j} |v_i - w_j|``, since
P(s) - Q(t) moves by a convex combination of the ``v_i - w_j``.)  A box is bisected along the
coordinate with the largest centred term of its tightest body pair.

A second lower bound, taken where larger: the distance of the two legs' axis lines, which
every body pair of the two legs lies on (a capsule's segment, the cylinder and the rod, are
parts of its leg's axis b-c), so ``dist(S, T) >= |r.(d1 x d2)| / |d1 x d2|`` always (r = b_k -
b_l, d = c - b; design/interference.py's common_normal), enclosed over the box as
``h(m) - sum_k |dh/dx_k|(X) r_k`` for h its square (intersected with the natural extension;
near-parallel axes give an unbounded enclosure and no bound).  For legs whose closest points
are inside both (crossing, twisting legs) this is the distance itself to first order, where
the fixed direction n loses the legs' ends turning about the closest points: measured on
tests/unit/test_certificate_clearance.py's twisted legs, clearance at 0.8 of the sampled
smallest gap was undecided after 20,000 boxes with the direction alone, proved in 1,491
boxes (0.8 s) with both.

Disproof: at the midpoint, the float closest parameters s, t give points of the two segments,
``|P0 + s (P1 - P0) - Q0 - t (Q1 - Q0)|`` enclosed from the point enclosures of the endpoints;
its upper bound below ``R - VIOLATION_RTOL clearance`` is a pose where the gap is certainly
below the clearance.

The interference rule (design/interference.py: the common-normal distance of two leg axes >=
d_min, counted only when the normal's feet lie between both legs' joint centres).  Where the
rule applies, the feet are points of both segments, so the axes' distance equals the
segments' distance; a segment distance >= d_min (1 - VIOLATION_RTOL) over the box therefore
proves the rule there (sufficient, not necessary: segments may come closer where the feet
lie outside), and so does the axis lines' distance bound above (it is the rule's distance).
Where both fail, a box is also proved when, over it, the enclosure of one of the feet's
fractions s or u (the common_normal formulas in interval arithmetic) lies outside [0, 1]
(the rule never applies there).  Disproof: a midpoint whose feet are certainly strictly
inside both legs and whose squared axis distance is certainly below d_min^2 (1 -
VIOLATION_RTOL)^2.  (Near-parallel axes: the fractions' denominator encloses 0, so those
tests fail and such boxes are left to the segment bound.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import casadi as ca
import numpy as np

from ..design.clearance import bodies, segment_distance
from ..design.exchange import VIOLATION_RTOL
from ..design.interference import common_normal, paper_rule_batch
from ..spec.schema import default_pairs
from . import interval_linalg as il
from .interval_graph import IntervalGraph

KINDS = ("leg_clearance", "interference")


@dataclass
class _Rows:
    """The body pairs of one kind: endpoint indices into the point list, what they need."""

    kind: str
    ends: np.ndarray  # (R, 4): P0, P1, Q0, Q1
    need: np.ndarray  # (R,) the distance to prove, tolerance subtracted, rounded up
    fail_below: np.ndarray  # (R,) a distance certainly below this at a pose disproves
    labels: list  # (leg k, leg l, body k, body l, radius k, radius l), legs 0-based
    legs: list = field(default_factory=list)  # (k, l) per row, for the interference rule
    axis: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # per row: its pair of legs' axis line


@dataclass
class ClearanceVerdicts:
    """Per kind (``leg_clearance``, ``interference``), arrays over the boxes of a batch."""

    hold: dict  # kind -> (n,) proved on the whole box
    fail: dict  # kind -> (n,) certainly violated at the midpoint
    smear: dict  # kind -> (n, 6): what each coordinate adds to the tightest row's bound


class ClearanceEvaluator:
    """The interval maps of the leg segments of one design, built once."""

    def __init__(self, pose_map, design):
        problem = pose_map.problem
        cons = problem.constraints
        self.problem = problem
        p, x = pose_map.p, pose_map.x
        base, plat = pose_map.joints(p, x)
        n_act = pose_map.n_act
        points: list = []
        index: dict = {}

        def point(key, expr) -> int:
            if key not in index:
                index[key] = len(points)
                points.append(expr)
            return index[key]

        self.rows: list = []
        lc = cons.leg_clearance
        if lc is not None:
            leg_bodies = []
            for k in range(n_act):
                ends = bodies(lc, base[:, k], plat[:, k])
                named = []
                for name, p0, p1, radius in ends:
                    i0 = point((k, "b") if name in ("leg", "cylinder") else (k, "e"), p0)
                    i1 = point((k, "c") if name in ("leg", "rod") else (k, "e"), p1)
                    named.append((name, i0, i1, float(radius)))
                leg_bodies.append(named)
            tol = VIOLATION_RTOL * lc.clearance
            ends_list, need, labels = [], [], []
            for k, l in lc.pairs:
                for name_k, a0, a1, rk in leg_bodies[k]:
                    for name_l, b0, b1, rl in leg_bodies[l]:
                        ends_list.append((a0, a1, b0, b1))
                        need.append(rk + rl + lc.clearance - tol)
                        labels.append((k, l, name_k, name_l, rk, rl))
            self.rows.append(_rows("leg_clearance", ends_list, need, labels))
        inter = cons.interference
        if inter is not None and inter.d_min:
            pairs = list(inter.pairs or default_pairs(n_act))
            ends_list = [
                (
                    point((k, "b"), base[:, k]),
                    point((k, "c"), plat[:, k]),
                )
                + (point((l, "b"), base[:, l]), point((l, "c"), plat[:, l]))
                for k, l in pairs
            ]
            need = [inter.d_min * (1 - VIOLATION_RTOL)] * len(pairs)
            rows = _rows("interference", ends_list, need, [(k, l, "axis", "axis", 0.0, 0.0) for k, l in pairs])
            rows.legs = pairs
            self.rows.append(rows)
            normal = []
            for k, l in pairs:
                dist2, s, u = common_normal(base[:, k], plat[:, k], base[:, l], plat[:, l])
                normal += [dist2, s, u]
            self.d_min2 = (inter.d_min * (1 - VIOLATION_RTOL)) ** 2
            fn = ca.Function("clearance_common_normal", [p, x], [ca.vertcat(*normal)], ["p", "x"], ["n"])
            self.normal: Optional[IntervalGraph] = IntervalGraph(fn, np.asarray(design, float))
        else:
            self.normal = None
        self.kinds = [r.kind for r in self.rows]
        # the squared distance of the two legs' axis lines, a lower bound of every body pair's
        # squared segment distance (the bodies of a leg lie on its axis), per pair of legs
        axis_pairs = sorted({label[:2] for r in self.rows for label in r.labels})
        self.axis_pair = {pair: i for i, pair in enumerate(axis_pairs)}
        for r in self.rows:
            r.axis = np.array([self.axis_pair[label[:2]] for label in r.labels], int)
        lines = ca.vertcat(*[common_normal(base[:, k], plat[:, k], base[:, l], plat[:, l])[0] for k, l in axis_pairs])
        self.lines = IntervalGraph(
            ca.Function("clearance_axis_distance2", [p, x], [lines, ca.jacobian(lines, x)], ["p", "x"], ["h", "dh"]),
            np.asarray(design, float),
        )
        self.n_points = len(points)
        stacked = ca.vertcat(*points) if points else ca.SX(0, 1)
        values = ca.Function("clearance_points", [p, x], [stacked], ["p", "x"], ["P"])
        slopes = ca.Function("clearance_point_slopes", [p, x], [ca.jacobian(stacked, x)], ["p", "x"], ["dP"])
        design = np.asarray(design, float)
        self.values = IntervalGraph(values, design)
        self.slopes = IntervalGraph(slopes, design)
        self.points = ca.Function("clearance_points_float", [p, x], [stacked], ["p", "x"], ["P"])
        self.design = design

    @classmethod
    def build(cls, pose_map, design) -> Optional[ClearanceEvaluator]:
        """None when the problem has neither leg clearance nor an interference rule."""
        c = pose_map.problem.constraints
        if c.leg_clearance is None and not (c.interference is not None and c.interference.d_min):
            return None
        return cls(pose_map, design)

    def distance_bounds(self, lo, hi) -> dict:
        """Per kind, ``(lower, upper, smear)``: a lower bound of each body pair's axis-segment
        distance over the boxes ``[lo, hi]`` (n, 6), an upper bound of it at their midpoints
        (each (n, rows)), and the centred terms of the tightest endpoint pair (n, rows, 6)."""
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        n = lo.shape[0]
        mid = np.clip(0.5 * lo + 0.5 * hi, lo, hi)
        rad = il.round_up(np.maximum(mid - lo, hi - mid), 1)
        ((p_lo, p_hi),) = self.values.enclose(np.vstack([lo, mid]), np.vstack([hi, mid]))
        ((d_lo, d_hi),) = self.slopes.enclose(lo, hi)
        p_lo, p_hi = p_lo.reshape(2 * n, -1, 3), p_hi.reshape(2 * n, -1, 3)
        d_lo, d_hi = d_lo.reshape(n, -1, 3, 6), d_hi.reshape(n, -1, 3, 6)
        box, at_mid = (p_lo[:n], p_hi[:n]), (p_lo[n:], p_hi[n:])
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # near-parallel axes: the whole line
            (h_lo, h_hi), (dh_lo, dh_hi) = self.lines.enclose(np.vstack([lo, mid]), np.vstack([hi, mid]))
        # the centred form h(m) - sum_k |dh/dx_k|(X) r_k: the axes' distance to first order
        # without the ends' lever arm; its bisection smear in the same terms
        dh_mag = np.maximum(np.abs(dh_lo[:n]), np.abs(dh_hi[:n]))
        h_terms = il.round_up(dh_mag, 1) * rad[:, None, :]
        with np.errstate(invalid="ignore"):
            centred = _down(h_lo[n:] - il.round_up(np.sum(h_terms, axis=-1), 6))
            h_low = np.fmax(h_lo[:n], centred)
        h_low = np.where(np.isnan(h_low), 0.0, h_low)
        line_lb = np.where(h_low > 0, _down(np.sqrt(np.maximum(h_low, 0.0))), 0.0)
        h_terms = np.where(np.isfinite(h_terms), h_terms, 0.0)
        out = {}
        for rows in self.rows:
            lower, upper, smear = _bound_rows(rows.ends, box, at_mid, (d_lo, d_hi), rad)
            by_line = line_lb[:, rows.axis] > lower
            lower = np.where(by_line, line_lb[:, rows.axis], lower)
            smear = np.where(by_line[..., None], h_terms[:, rows.axis], smear)
            out[rows.kind] = (lower, upper, smear)
        return out

    def evaluate(self, lo, hi) -> ClearanceVerdicts:
        """Verdicts over the boxes ``[lo, hi]`` (n, 6)."""
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        n = lo.shape[0]
        mid = np.clip(0.5 * lo + 0.5 * hi, lo, hi)
        bounds = self.distance_bounds(lo, hi)
        verdicts = ClearanceVerdicts({}, {}, {})
        for rows in self.rows:
            dist_lb, dist_ub, smear = bounds[rows.kind]
            ok = dist_lb >= rows.need
            if rows.kind == "interference" and not ok.all():
                ok |= self._rule_off(lo, hi, ~ok.all(axis=1))
            worst = np.argmin(np.where(ok, np.inf, dist_lb - rows.need), axis=1)
            verdicts.hold[rows.kind] = ok.all(axis=1)
            verdicts.smear[rows.kind] = smear[np.arange(n), worst]
            if rows.kind == "interference":
                verdicts.fail[rows.kind] = self._rule_violated(mid, dist_ub < rows.fail_below)
            else:
                verdicts.fail[rows.kind] = np.any(dist_ub < rows.fail_below, axis=1)
        return verdicts

    def _normal_parts(self, lo, hi):
        """Enclosures of (squared axis distance, s, u) per interference pair: (n, pairs, 3) each."""
        assert self.normal is not None
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # near-parallel axes: the whole line
            ((n_lo, n_hi),) = self.normal.enclose(lo, hi)
        return n_lo.reshape(lo.shape[0], -1, 3), n_hi.reshape(lo.shape[0], -1, 3)

    def _rule_off(self, lo, hi, which) -> np.ndarray:
        """(n, pairs): over the box, the rule never applies (boxes ``which`` only)."""
        n_pairs = len(self.rows[-1].legs)
        out = np.zeros((lo.shape[0], n_pairs), bool)
        if not which.any():
            return out
        v_lo, v_hi = self._normal_parts(lo[which], hi[which])
        outside = (v_hi[..., 1:] < 0) | (v_lo[..., 1:] > 1)
        out[which] = outside.any(axis=-1)
        return out

    def _rule_violated(self, mid, close) -> np.ndarray:
        """(n,): a pair whose rule certainly applies and is certainly violated at the midpoint."""
        out = np.zeros(mid.shape[0], bool)
        which = close.any(axis=1)
        if not which.any():
            return out
        v_lo, v_hi = self._normal_parts(mid[which], mid[which])
        inside = np.all((v_lo[..., 1:] > 0) & (v_hi[..., 1:] < 1), axis=-1)
        out[which] = np.any(inside & (v_hi[..., 0] < self.d_min2), axis=1)
        return out

    def counterexample(self, kind: str, pose) -> dict:
        """The body pair with the smallest gap at ``pose`` (plain NumPy segment distances)."""
        rows = self.rows[self.kinds.index(kind)]
        pts = np.asarray(self.points(self.design, pose), float).reshape(-1, 3)
        e = rows.ends
        dist = segment_distance(pts[e[:, 0]], pts[e[:, 1]], pts[e[:, 2]], pts[e[:, 3]])
        if kind == "interference":  # the paper's rule, as the box search checks it
            d, applies = paper_rule_batch(pts[e[:, 0]], pts[e[:, 1]], pts[e[:, 2]], pts[e[:, 3]])
            dist = np.where(applies, d, np.inf)
        r = int(np.argmin(dist))
        k, l, name_k, name_l, rk, rl = rows.labels[r]
        pose = list(map(float, pose))
        if kind == "interference":
            d_min = self.problem.constraints.interference.d_min
            return {
                "pose": pose,
                "legs": [k + 1, l + 1],
                "distance": float(dist[r]),
                "d_min": d_min,
                "detail": f"legs {k + 1} and {l + 1}: axis distance {dist[r]:.6g} < d_min {d_min:.6g}",
            }
        clearance = self.problem.constraints.leg_clearance.clearance
        gap = float(dist[r] - rk - rl)
        bodies_named = "" if name_k == "leg" else f" ({name_k} of {k + 1}, {name_l} of {l + 1})"
        return {
            "pose": pose,
            "legs": [k + 1, l + 1],
            "bodies": [name_k, name_l],
            "gap": gap,
            "clearance": clearance,
            "detail": f"legs {k + 1} and {l + 1}{bodies_named}: gap {gap:.6g} < clearance {clearance:.6g}",
        }


def _rows(kind, ends, need, labels) -> _Rows:
    need_a = np.asarray(need, float)
    return _Rows(
        kind=kind,
        ends=np.asarray(ends, int).reshape(-1, 4),
        # above / below the exact R - tol (a few rounded sums of positive numbers)
        need=need_a * (1 + 32 * il.U) + il.TINY,
        fail_below=need_a * (1 - 32 * il.U) - il.TINY,
        labels=labels,
    )


def _bound_rows(ends, box, at_mid, slopes, rad):
    """Per box and row: a lower bound of the segments' distance over the box, the centred
    terms of its tightest endpoint pair (n, R, 6); returned as (lower, upper, terms)."""
    (b_lo, b_hi), (m_lo, m_hi), (d_lo, d_hi) = box, at_mid, slopes
    m = 0.5 * m_lo + 0.5 * m_hi  # float midpoint endpoints (n, points, 3)
    p0, p1, q0, q1 = (m[:, ends[:, i]] for i in range(4))
    s, t = closest_parameters(p0, p1, q0, q1)
    w = p0 + s[..., None] * (p1 - p0) - q0 - t[..., None] * (q1 - q0)
    length = np.linalg.norm(w, axis=-1, keepdims=True)
    direction = np.where(length > 0, w / np.where(length > 0, length, 1.0), np.array([0.0, 0.0, 1.0]))
    norm_up = _up(np.sqrt(il.round_up(np.sum(direction * direction, axis=-1), 3)))
    lower = np.full(direction.shape[:2], np.inf)
    smear = np.zeros(direction.shape[:2] + (6,))
    abs_dir = np.abs(direction)
    for i in (0, 1):
        for j in (2, 3):
            a, b = ends[:, i], ends[:, j]
            natural = _dot_lower(direction, *_diff((b_lo[:, a], b_hi[:, a]), (b_lo[:, b], b_hi[:, b])))
            dm_lo, dm_hi = _diff((d_lo[:, a], d_hi[:, a]), (d_lo[:, b], d_hi[:, b]))  # (n, R, 3, 6)
            mag = np.maximum(np.abs(dm_lo), np.abs(dm_hi))
            terms = il.round_up(np.einsum("nrc,nrck->nrk", abs_dir, mag), 3) * rad[:, None, :]
            spread = il.round_up(np.sum(terms, axis=-1), 6)
            centred = _dot_lower(direction, *_diff((m_lo[:, a], m_hi[:, a]), (m_lo[:, b], m_hi[:, b])))
            centred = _down(centred - spread)
            with np.errstate(invalid="ignore"):
                value = np.fmax(natural, centred)  # NaN (inf - inf): the other one
            value = np.where(np.isnan(value), -np.inf, value)
            tighter = value < lower
            smear = np.where(tighter[..., None], np.where(np.isfinite(terms), terms, 0.0), smear)
            lower = np.minimum(lower, value)
    dist_lb = np.where(lower > 0, _down(lower / norm_up), lower)
    # upper bound at the midpoint: the points at s, t of the enclosed segments
    e_lo, e_hi = (v[:, ends] for v in (m_lo, m_hi))  # (n, R, 4, 3)
    s_, t_ = s[..., None], t[..., None]
    pa = _add(
        _pair(e_lo[:, :, 0], e_hi[:, :, 0]),
        _scale(s_, _diff(_pair(e_lo[:, :, 1], e_hi[:, :, 1]), _pair(e_lo[:, :, 0], e_hi[:, :, 0]))),
    )
    qa = _add(
        _pair(e_lo[:, :, 2], e_hi[:, :, 2]),
        _scale(t_, _diff(_pair(e_lo[:, :, 3], e_hi[:, :, 3]), _pair(e_lo[:, :, 2], e_hi[:, :, 2]))),
    )
    w_lo, w_hi = _diff(pa, qa)
    w_mag = np.maximum(np.abs(w_lo), np.abs(w_hi))
    dist_ub = _up(np.sqrt(il.round_up(np.sum(w_mag * w_mag, axis=-1), 3)))
    return dist_lb, dist_ub, smear


def closest_parameters(p0, p1, q0, q1):
    """Float parameters (s, t) in [0, 1] of closest points of the segments p0-p1 and q0-q1
    (..., 3): the smallest of the interior critical point and the four edge solutions."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, b = (np.einsum("...i,...i", u, v) for u, v in ((d1, d1), (d2, d2), (d1, d2)))
    c, f = np.einsum("...i,...i", d1, r), np.einsum("...i,...i", d2, r)
    sa, se = np.where(a > 0, a, 1.0), np.where(e > 0, e, 1.0)
    det = a * e - b * b
    ok = det > 1e-14 * a * e
    safe = np.where(ok, det, 1.0)
    cands = [
        (np.where(ok, (b * f - c * e) / safe, 0.5), np.where(ok, (a * f - b * c) / safe, 0.5)),
        (np.zeros_like(a), f / se),  # s = 0: p0 projected on Q
        (np.ones_like(a), (f + b) / se),  # s = 1: p1 on Q
        (-c / sa, np.zeros_like(a)),  # t = 0: q0 on P
        ((b - c) / sa, np.ones_like(a)),  # t = 1: q1 on P
    ]
    best_s, best_t, best = np.zeros_like(a), np.zeros_like(a), np.full(a.shape, np.inf)
    for s, t in cands:
        s, t = np.clip(s, 0.0, 1.0), np.clip(t, 0.0, 1.0)
        dist = np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)
        better = dist < best
        best_s, best_t, best = np.where(better, s, best_s), np.where(better, t, best_t), np.minimum(best, dist)
    return best_s, best_t


def _down(v):
    return il.round_out(v, v)[0]


def _up(v):
    return il.round_out(v, v)[1]


def _pair(lo, hi):
    return lo, hi


def _diff(a, b):
    return il.round_out(a[0] - b[1], a[1] - b[0])


def _add(a, b):
    return il.round_out(a[0] + b[0], a[1] + b[1])


def _scale(s, a):
    """``s [a]`` for float s >= 0."""
    return il.round_out(s * a[0], s * a[1])


def _dot_lower(n, lo, hi):
    """A lower bound of ``n . y`` over the boxes ``y in [lo, hi]`` (last axis 3)."""
    terms = np.minimum(n * lo, n * hi)
    total = np.sum(terms, axis=-1)
    err = il.round_up(np.sum(np.abs(terms), axis=-1), 3) * (il.gamma(3) + 2 * il.U) + il.TINY
    with np.errstate(invalid="ignore"):
        return np.where(np.isnan(total), -np.inf, _down(total - err))
