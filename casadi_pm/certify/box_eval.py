"""What one batch of pose boxes proves about a design: the work of each branch-and-bound step.

For every box ``X = [lo, hi]`` of poses (and its midpoint ``m``) this encloses, by interval
arithmetic (certify/interval_graph.py, certify/interval_linalg.py):

- the actuator values ``q(X)``, the matrix ``A(X) = dq/dx`` and the joint-cone rows ``g(X)``,
  each as the intersection of the natural extension and the centred (mean-value) form
  ``f(m) + [f'](X) (X - m)``;
- the inverse ``J = A^-1`` over the box as a perturbation of ``J(m)`` (``A(x) = A(m) (I + M)``
  with ``M = J(m) sum_k D_k (x_k - m_k)``, ``D_k`` enclosing dA/dx_k over the box), which
  proves ``A`` regular on all of it when ``||M|| < 1`` (in the norm weighted by J's row
  magnitudes);
- the objective entries ``e = W J`` (``W`` the objective's linear map: selected rows of J
  scaled by the characteristic length, or ``-w^T`` for driving forces) as ``e(m)`` plus a
  first-order term ``sum_k |W J(m) D_k J(m)| r_k`` and a second-order remainder, so the box's
  upper bound of ``max |e|`` tends to the true maximum with the square of the box width.

At the midpoint, point enclosures (degenerate boxes) give rigorous verdicts: a stroke or cone
row certainly violated there, the value ``min |e|`` certainly reached there (a lower bound of
the maximum), and the sign of ``det A`` where ``A(m)`` is proved regular (``det(C A) > 0`` when
``||I - C A|| < 1``, so ``sign det A = sign det C``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from ..design.exchange import VIOLATION_RTOL
from ..spec.schema import OUTPUT_ROWS
from . import interval_linalg as il
from . import taylor
from .interval_graph import IntervalGraph
from .monotone import refine
from .taylor import Curvature


def objective_map(problem) -> np.ndarray:
    """``W`` with ``entries = (W J).ravel()`` (rows of W J, then actuators), as in design/objectives.py."""
    objective = problem.objective
    if objective.kind == "force":
        w = np.concatenate([np.asarray(problem.load.force, float), np.asarray(problem.load.moment, float)])
        return -w[None, :]
    if objective.kind != "precision":
        raise ValueError(f"objective.kind: {objective.kind} has no closed-form entries over a box (precision, force)")
    rows = [OUTPUT_ROWS.index(r) for r in objective.rows]
    w = np.zeros((len(rows), 6))
    for i, r in enumerate(rows):
        w[i, r] = 1.0 if r < 3 else objective.characteristic_length
    return w


@dataclass
class Bounded:
    """A family of functions ``f_l`` over each box of a batch (n boxes, F functions): the
    objective's ``|e_l|``, the cone rows' ``-g_l``, the strokes' excesses ``lo_l - q_l`` and
    ``q_l - hi_l`` (a constraint row holds on the box where its ``upper <= 0``).

    ``upper`` (n, F) bounds ``f_l`` above on the box (never NaN: +inf when unknown),
    ``slope_lo``/``slope_hi`` (n, F, 6) enclose ``df_l/dx_k`` over the box (±inf: unknown),
    ``smear`` (n, F, 6) is how much each coordinate widens ``upper``, ``scale`` (F,) weighs
    the rows when choosing the tightest one (1 / stroke width)."""

    upper: np.ndarray
    slope_lo: np.ndarray
    slope_hi: np.ndarray
    smear: np.ndarray
    scale: np.ndarray

    def worst(self) -> np.ndarray:
        return np.argmax(self.upper * self.scale, axis=1)

    def take(self, index) -> Bounded:
        return Bounded(self.upper[index], self.slope_lo[index], self.slope_hi[index], self.smear[index], self.scale)


@dataclass
class BoxEnclosure:
    """What one evaluation encloses over each box of a batch, before the verdicts are drawn."""

    lo: np.ndarray
    hi: np.ndarray
    mid: np.ndarray
    regular: np.ndarray  # A proved regular on the whole box
    regular_smear: np.ndarray  # (n, 6): how much each coordinate adds to ||M||
    objective: Bounded
    strokes: Optional[Bounded]
    cones: Optional[Bounded]
    reached: np.ndarray
    reached_pose: np.ndarray
    mid_sign: np.ndarray
    strokes_fail: np.ndarray
    strokes_fail_pose: np.ndarray
    cones_fail: np.ndarray
    cones_fail_pose: np.ndarray

    def take(self, index) -> BoxEnclosure:
        parts: dict = {
            k: (None if v is None else v.take(index) if isinstance(v, Bounded) else v[index])
            for k, v in vars(self).items()
        }
        return BoxEnclosure(**parts)


@dataclass
class BoxVerdicts:
    """Per box of a batch (arrays of length n, or (n, 6) for poses)."""

    mid: np.ndarray  # midpoint poses
    regular: np.ndarray  # A proved regular on the whole box
    bound: np.ndarray  # upper bound of max |e| over the box (inf where not regular)
    smear: np.ndarray  # (n, 6): how much each pose coordinate widens the worst entry's bound
    # (where A is not proved regular: how much it adds to ||M||, the regularity test)
    reached: np.ndarray  # a value of max |e| certainly reached in the box (-inf: unknown)
    reached_pose: np.ndarray  # (n, 6): where
    mid_sign: np.ndarray  # sign of det A at the midpoint (0: not proved)
    strokes_hold: np.ndarray  # every q within its stroke on the whole box
    strokes_fail: np.ndarray  # some q certainly outside its stroke at strokes_fail_pose
    strokes_fail_pose: np.ndarray  # (n, 6): the midpoint, or the corner that pushes the tightest leg
    stroke_smear: np.ndarray
    cones_hold: np.ndarray
    cones_fail: np.ndarray  # some cone row certainly < 0 at cones_fail_pose
    cones_fail_pose: np.ndarray
    cone_smear: np.ndarray
    reduced: np.ndarray  # how many faces of the box were enclosed by the monotonicity test


def verdicts(enc: BoxEnclosure, reduced) -> BoxVerdicts:
    """The verdicts of the (refined) enclosures: the worst entry's bound, the constraint rows
    that hold, and the smear of the tightest function of each property."""
    n = enc.mid.shape[0]
    rows = np.arange(n)
    ob = enc.objective
    worst = ob.worst()
    smear = np.where(enc.regular[:, None], ob.smear[rows, worst], enc.regular_smear)
    out = BoxVerdicts(
        mid=enc.mid,
        regular=enc.regular,
        bound=ob.upper[rows, worst],
        smear=smear,
        reached=enc.reached,
        reached_pose=enc.reached_pose,
        mid_sign=enc.mid_sign,
        strokes_hold=np.ones(n, bool),
        strokes_fail=enc.strokes_fail,
        strokes_fail_pose=enc.strokes_fail_pose,
        stroke_smear=np.zeros((n, 6)),
        cones_hold=np.ones(n, bool),
        cones_fail=enc.cones_fail,
        cones_fail_pose=enc.cones_fail_pose,
        cone_smear=np.zeros((n, 6)),
        reduced=np.asarray(reduced, int),
    )
    if enc.strokes is not None:
        out.strokes_hold = np.all(enc.strokes.upper <= 0, axis=1)
        out.stroke_smear = enc.strokes.smear[rows, enc.strokes.worst()]
    if enc.cones is not None:
        out.cones_hold = np.all(enc.cones.upper <= 0, axis=1)
        out.cone_smear = enc.cones.smear[rows, enc.cones.worst()]
    return out


class BoxEvaluator:
    """The interval maps of one design (``p``) of a hexapod problem, built once."""

    def __init__(self, pose_map, design, length: float = 1.0):
        """``length``: the problem's characteristic length (e.g. the mean leg length). The
        inverse is enclosed in the norm weighted by ``d = (1, 1, 1, 1/L, 1/L, 1/L)``, the
        magnitudes of J's rows (interval_linalg.inverse), so that its tests do not depend on
        the length unit: in metres the angle rows of J are 1000 times those in millimetres,
        and the plain infinity norm proved regularity in metres and not in millimetres
        (measured on h811: 2773 boxes in m, undecided after 20000 in mm), and in metres made
        the position rows' radii those of the angle rows (20000 boxes, bound 3.2 for 1.25)."""
        problem = pose_map.problem
        if pose_map.n_act != 6:
            raise ValueError(f"mechanism.legs: certifying a box needs 6 actuators (A square), got {pose_map.n_act}")
        if not (np.isfinite(length) and length > 0):
            raise ValueError(f"certify: the characteristic length must be positive, got {length}")
        self.problem = problem
        self.weights = np.array([1.0, 1.0, 1.0, 1 / length, 1 / length, 1 / length])
        self.w = objective_map(problem)
        p, x = pose_map.p, pose_map.x
        q = pose_map.actuators(p, x)
        a = pose_map.inverse_jacobian(p, x)
        g = pose_map.cones(p, x)
        self.n_cones = g.numel()
        # common subexpressions merged (casadi.cse: no operation changes, so neither does an
        # enclosure): measured on the H-811-class hexapod 588 instructions instead of 736, 2442
        # instead of 3577 for the slopes. The cone rows have graphs of their own: most boxes
        # of a certificate need the objective only (measured on the H-811-class box: 26,516
        # of 28,647 boxes), which then costs neither g nor its derivatives (527 and 2046
        # instructions for q, A and dA alone)
        values = ca.Function("certify_values", [p, x], ca.cse([q, a]), ["p", "x"], ["q", "A"])
        slopes = ca.Function("certify_slopes", [p, x], [ca.cse(ca.jacobian(ca.vec(a), x))], ["p", "x"], ["dA"])
        design = np.asarray(design, float)
        self.values = IntervalGraph(values, design)
        self.slopes = IntervalGraph(slopes, design)
        self.cone_values = self.cone_slopes = None
        if self.n_cones:
            cone_values = ca.Function("certify_cone_values", [p, x], [ca.cse(g)], ["p", "x"], ["g"])
            cone_slopes = ca.Function("certify_cone_slopes", [p, x], [ca.cse(ca.jacobian(g, x))], ["p", "x"], ["dg"])
            self.cone_values = IntervalGraph(cone_values, design)
            self.cone_slopes = IntervalGraph(cone_slopes, design)
        self.curvature = Curvature(q, g, p, x, design, self.n_cones)
        stroke = problem.constraints.stroke
        self.stroke = None if not stroke else np.asarray(stroke, float)
        # An optimum sits ON its active constraints, to IPOPT's tolerance (the trial's optics
        # hexapod: q5 = 130 - 6e-11 mm at a corner): strokes and cones are proved to the same
        # relative tolerance the exchange judges violations by (VIOLATION_RTOL of a stroke's
        # width; of a cone's angle, as a change of its cosine row), not to the last ulp.
        self.stroke_tol = None if self.stroke is None else VIOLATION_RTOL * (self.stroke[:, 1] - self.stroke[:, 0])
        limits = np.array([c.max_angle for c in problem.constraints.joint_cones], float)
        self.cone_tol = VIOLATION_RTOL * limits * np.sin(limits)

    def evaluate(self, lo, hi, threshold: float = -np.inf, need: Optional[dict] = None) -> BoxVerdicts:
        """The verdicts over the boxes ``[lo, hi]``, refined by the monotonicity test
        (certify/monotone.py) for the objective where its bound exceeds ``threshold`` and
        for the properties ``need`` (``{"objective"|"strokes"|"cones": (n,) bool}``, all by
        default) marks as still open. A constraint family no box of the batch needs is not
        enclosed (its rows then count as holding, which they do on these boxes: it was proved
        on a box containing each of them)."""
        strokes, cones = (need is None or bool(np.any(need.get(k, True))) for k in ("strokes", "cones"))

        def enclose(lo_, hi_):
            return self.enclose(lo_, hi_, strokes=strokes, cones=cones)

        enc, reduced = refine(enclose, enclose(lo, hi), threshold, need)
        return verdicts(enc, reduced)

    def enclose(self, lo, hi, strokes: bool = True, cones: bool = True) -> BoxEnclosure:
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        n = lo.shape[0]
        mid = np.clip(0.5 * lo + 0.5 * hi, lo, hi)
        rad = il.round_up(np.maximum(mid - lo, hi - mid), 1)  # |x - m| <= rad on the box
        cones = bool(cones and self.n_cones)
        both_lo, both_hi = np.vstack([lo, mid]), np.vstack([hi, mid])
        strokes = bool(strokes and self.stroke is not None)
        # q and A over the boxes serve the strokes only: without them, at the midpoints only
        # (rows n.. of each output, as with them)
        (q_lo, q_hi), (a_lo, a_hi) = (
            self.values.enclose(both_lo, both_hi)
            if strokes
            else [tuple(np.concatenate([u, u]) for u in v) for v in self.values.enclose(mid, mid)]
        )
        # dA/dx at the midpoints only: over the box it is its value there ± the curvature's
        # part (mean-value theorem). The natural extension over the box, intersected with it
        # before, decided nearly nothing: measured on the H-811-class box 28,647 boxes with it,
        # 28,651 without, for 2046 instructions over every box saved
        ((dm_lo, dm_hi),) = self.slopes.enclose(mid, mid)
        dm_lo = dm_lo.reshape(n, 6, 6, 6).transpose(0, 3, 2, 1)  # (box, x_k, row, col) from vec(A) column-major
        dm_hi = dm_hi.reshape(n, 6, 6, 6).transpose(0, 3, 2, 1)
        (ha_m, ha_r), hg_mag = self.curvature.enclose(lo, hi, rad, cones=cones)
        ha_mag = il.mag(ha_m, ha_r).transpose(0, 1, 3, 4, 2)  # (box, x_k, row, col, x_l)
        da_m, da_r = il.from_bounds(*taylor.centred_slope(dm_lo, dm_hi, ha_mag, rad[:, None, None, None, :]))
        da_mag = il.mag(da_m, da_r)
        da_mid = il.from_bounds(dm_lo, dm_hi)

        pm_m, pm_r = il.from_bounds(a_lo[n:], a_hi[n:])
        regular_mid, _, c_mid, jm_m, jm_r = il.inverse(pm_m, pm_r, self.weights)
        # sign det A(m) = sign det C when ||I - C A(m)|| < 1; taken only where the
        # floating-point determinants of C and of mid A(m) agree (their product is about 1)
        sign_c, sign_a = np.linalg.slogdet(c_mid)[0], np.linalg.slogdet(pm_m)[0]
        sign = np.where(regular_mid & (sign_c == sign_a), sign_c, 0.0)
        regular, objective, regular_smear, reached, reached_pose = self._entries(
            lo, hi, mid, rad, regular_mid, (jm_m, jm_r), (da_m, da_r), da_mid, (ha_m, ha_r)
        )
        enc = BoxEnclosure(
            lo=lo,
            hi=hi,
            mid=mid,
            regular=regular,
            regular_smear=regular_smear,
            objective=objective,
            strokes=None,
            cones=None,
            reached=reached,
            reached_pose=reached_pose,
            mid_sign=sign,
            strokes_fail=np.zeros(n, bool),
            strokes_fail_pose=mid,
            cones_fail=np.zeros(n, bool),
            cones_fail_pose=mid,
        )
        rows = np.arange(n)
        if strokes and self.stroke is not None:
            # A over the box: natural ∩ centred
            a_c = _centred(a_lo[n:], a_hi[n:], da_mag.transpose(0, 2, 3, 1), rad[:, None, None, :])
            a_box = _intersect((a_lo[:n], a_hi[:n]), a_c)
            a_mag = il.mag(*il.from_bounds(*a_box))
            s_lo, s_hi = self.stroke[:, 0] - self.stroke_tol, self.stroke[:, 1] + self.stroke_tol
            q_box = _intersect((q_lo[:n], q_hi[:n]), _centred(q_lo[n:], q_hi[n:], a_mag, rad[:, None, :]))
            # second order: q(m) ± |A(m)| r ± 1/2 sum_kl |d2q/dx_k dx_l| r_k r_l, d2q_i/dx_k dx_l = dA_il/dx_k
            q2 = taylor.remainder_rows(da_mag.transpose(0, 2, 1, 3), rad)
            q_t = _centred(q_lo[n:] - q2, q_hi[n:] + q2, il.mag(pm_m, pm_r), rad[:, None, :])
            q_box = _intersect(q_box, il.round_out(*q_t))
            # f = s_lo - q (>0: below the stroke) and q - s_hi, their slopes -A and A
            smear = np.where(np.isfinite(a_mag * rad[:, None, :]), a_mag * rad[:, None, :], 0.0)
            enc.strokes = Bounded(
                upper=_no_nan(np.hstack([s_lo - q_box[0], q_box[1] - s_hi])),
                slope_lo=np.concatenate([-a_box[1], a_box[0]], axis=1),
                slope_hi=np.concatenate([-a_box[0], a_box[1]], axis=1),
                smear=np.concatenate([smear, smear], axis=1),
                scale=np.tile(1 / (s_hi - s_lo), 2),
            )
            slack_lo, slack_hi = q_box[0] - s_lo, s_hi - q_box[1]
            slack = np.minimum(slack_lo, slack_hi) / (s_hi - s_lo)
            # the corner that moves the tightest leg towards its nearer end (by the signs of A(m))
            leg = np.argmin(np.where(np.isnan(slack), -np.inf, slack), axis=1)
            up = (slack_hi < slack_lo)[rows, leg]
            rising = pm_m[rows, leg] > 0
            corner = np.where(rising == up[:, None], hi, lo)
            (qc_lo, qc_hi), _ = self.values.enclose(corner, corner)
            fail_mid = np.any((q_lo[n:] > s_hi) | (q_hi[n:] < s_lo), axis=1)
            fail_corner = np.any((qc_lo > s_hi) | (qc_hi < s_lo), axis=1)
            enc.strokes_fail = fail_mid | fail_corner
            enc.strokes_fail_pose = np.where(fail_mid[:, None], mid, corner)
        if cones:
            cone_values, cone_slopes = self.cone_values, self.cone_slopes
            assert cone_values is not None and cone_slopes is not None  # built where n_cones > 0
            ((g_lo, g_hi),) = cone_values.enclose(both_lo, both_hi)
            ((dg_lo, dg_hi),) = cone_slopes.enclose(both_lo, both_hi)
            # dg/dx over the box: natural ∩ (at the midpoint ± the curvature's part)
            dg_c = taylor.centred_slope(dg_lo[n:], dg_hi[n:], hg_mag, rad[:, None, None, :])
            dgm_m, dgm_r = il.from_bounds(dg_lo[n:], dg_hi[n:])
            dg_lo, dg_hi = _intersect((dg_lo[:n], dg_hi[:n]), dg_c)
            dg_m, dg_r = il.from_bounds(dg_lo, dg_hi)
            dg_mag = il.mag(dg_m, dg_r)
            g_box = _intersect((g_lo[:n], g_hi[:n]), _centred(g_lo[n:], g_hi[n:], dg_mag, rad[:, None, :]))
            # second order: g(m) ± |dg(m)| r ± 1/2 sum_kl |d2g/dx_k dx_l| r_k r_l
            g2 = taylor.remainder_rows(hg_mag, rad)
            g_t = _centred(g_lo[n:] - g2, g_hi[n:] + g2, il.mag(dgm_m, dgm_r), rad[:, None, :])
            g_box = _intersect(g_box, il.round_out(*g_t))
            # rows >= -tol: shifted by it (rounded outward)
            g_box = il.round_out(g_box[0] + self.cone_tol, g_box[1] + self.cone_tol)
            g_lo, g_hi = il.round_out(g_lo + self.cone_tol, g_hi + self.cone_tol)
            smear = dg_mag * rad[:, None, :]
            enc.cones = Bounded(
                upper=_no_nan(-g_box[0]),
                slope_lo=-dg_hi,
                slope_hi=-dg_lo,
                smear=np.where(np.isfinite(smear), smear, 0.0),
                scale=np.ones(self.n_cones),
            )
            # the corner that lowers the tightest cone row (by the signs of its slope's midpoint)
            row = enc.cones.worst()
            corner = np.where(dg_m[rows, row] > 0, lo, hi)
            ((gc_lo, gc_hi),) = cone_values.enclose(corner, corner)
            gc_hi = il.round_out(gc_lo + self.cone_tol, gc_hi + self.cone_tol)[1]
            fail_mid = np.any(g_hi[n:] < 0, axis=1)
            fail_corner = np.any(gc_hi < 0, axis=1)
            enc.cones_fail = fail_mid | fail_corner
            enc.cones_fail_pose = np.where(fail_mid[:, None], mid, corner)
        return enc

    def _entries(self, lo, hi, mid, rad, regular_mid, j_mid, da, da_mid, ha):
        """Regularity of A on the boxes, the objective's entries as a :class:`Bounded`
        family (upper bounds of ``|e|``, their slopes), the regularity smear, and values
        certainly reached (with their poses).

        With ``A(x) = A(m) + sum_k D_k t_k`` (``t = x - m``, ``D_k`` in the enclosure of
        dA/dx_k over the box, mean-value theorem) and ``M = J(m) (A(x) - A(m))``,
        ``A(x) = A(m) (I + M)``: ``||M|| <= mu < 1`` proves A regular on the box, and
        ``Delta = J(x) - J(m) = -M J(m) - M Delta``, so ``|Delta| <= sum_k |F_k| r_k + |M| |Delta|``
        with ``F_k = J(m) D_k J(m)``: the first-order term keeps the correlation of the entries
        of A through each coordinate (an interval inverse over the box does not: measured 21x
        the sampled width of J on a 6-D box, this 1.5x) and only the small second-order term
        is bounded crudely. Then ``e(x) - e(m) = W Delta`` the same way. The slopes
        ``de/dx_k = -W J D_k J`` are enclosed with J over the box, ``J(m) ± (r_J + |Delta|)``.

        Second order (certify/taylor.py): ``A(x) - A(m) = sum_k D_k(m) t_k + E`` with
        ``|J(m) E| <= R = 1/2 sum_kl |J(m) d2A/dx_k dx_l| r_k r_l``, so ``|M|`` is also bounded
        by ``sum_k |J(m) D_k(m)| r_k + R`` and ``|M J(m)|`` by ``sum_k |F_k(m)| r_k + R |J(m)|``
        (``F_k(m)`` with D at the midpoint): each bound is the smaller of the two forms.
        ``||M|| < 1`` is tested in the norm scaled by a Perron vector of the bound of ``|M|``.
        """
        n, w, d = lo.shape[0], self.w, self.weights
        jb = (j_mid[0][:, None], j_mid[1][:, None])
        m_m, m_r = il.matmul(jb[0], jb[1], *da)  # M_k = J(m) D_k, (n, k, 6, 6)
        m_parts = il.mag(m_m, m_r) * rad[:, :, None, None]  # |M_k| r_k
        m_abs = il.round_up(m_parts.sum(axis=1), 6)  # |M| <= this
        # what each coordinate adds to ||M||: the coordinate to bisect for regularity
        regular_smear = ((m_parts @ d) / d).max(axis=-1)
        regular_smear = np.where(np.isfinite(regular_smear), regular_smear, 0.0)
        l_m, l_r = il.matmul(jb[0], jb[1], *da_mid)  # J(m) D_k(m)
        lin = il.round_up((il.mag(l_m, l_r) * rad[:, :, None, None]).sum(axis=1), 6)
        # J(m) H_kl and J(m) H_kl J(m) for k <= l only (H_kl = H_lk, gathered from the same
        # third derivatives: certify/taylor.py), then spread to every (k, l)
        ku, lu, pair = taylor.PAIRS
        jh_u = il.matmul(jb[0], jb[1], ha[0][:, ku, lu], ha[1][:, ku, lu])  # (n, 21, 6, 6)
        jh_m, jh_r = jh_u[0][:, pair], jh_u[1][:, pair]  # J(m) H_kl, (n, k, l, 6, 6)
        rem = taylor.remainder(il.mag(jh_m, jh_r), rad)  # |J(m) E| <= rem
        m_abs = np.minimum(m_abs, il.round_up(lin + rem, 2))
        v, mu = taylor.perron(m_abs, d)  # rho(|M|) <= mu
        regular = regular_mid & np.isfinite(mu) & (mu < 1)
        f_m, f_r = il.matmul(m_m, m_r, *jb)  # F_k = M_k J(m)
        f_abs = il.round_up((il.mag(f_m, f_r) * rad[:, :, None, None]).sum(axis=1), 6)
        fl_m, fl_r = il.matmul(l_m, l_r, *jb)  # F_k(m), D at the midpoint
        # |J(m) E J(m)| <= this: rem |J(m)|, or (measured 10 % less on the H-811-class box's
        # open boxes) the remainder of J(m) H_kl J(m), whose product keeps its cancellations
        rem_j = il.round_up(rem @ il.mag(*j_mid), 6)
        jhj = il.mag(*il.matmul(jh_u[0], jh_u[1], jb[0], jb[1]))[:, pair]  # |J(m) H_kl J(m)|, (n, k, l, 6, 6)
        rem_j = np.minimum(rem_j, taylor.remainder(jhj, rad))
        f_abs = np.minimum(f_abs, il.round_up((il.mag(fl_m, fl_r) * rad[:, :, None, None]).sum(axis=1) + rem_j, 7))
        denom = np.where(regular, 1 - mu, 1.0) * (1 - 4 * il.U)
        # |Delta| by the scaled norm (Neumann series: |Delta| <= sum_p |M|^p f), then once more
        # entrywise through Delta = -F t - M Delta
        col = (il.round_up(f_abs, 1) / v[:, :, None]).max(axis=-2) / denom[:, None]
        delta = il.round_up(v[:, :, None] * il.round_up(col, 2)[:, None, :], 1)
        delta = np.minimum(delta, il.round_up(f_abs + m_abs @ delta, 7))
        # entries: e(x) = W J(m) - sum_k (W F_k) t_k - W M Delta
        wf_m, wf_r = il.point_matmul(w, f_m, f_r)
        contrib_box = il.mag(wf_m, wf_r).reshape(n, 6, -1) * rad[:, :, None]  # (box, x_k, entry)
        wf_m, wf_r = il.point_matmul(w, fl_m, fl_r)
        contrib = il.mag(wf_m, wf_r).reshape(n, 6, -1) * rad[:, :, None]  # with D at the midpoint
        m_delta = il.round_up(m_abs @ delta, 6)
        second_box = il.round_up(np.abs(w) @ m_delta, 6).reshape(n, -1)
        second = il.round_up(np.abs(w) @ il.round_up(m_delta + rem_j, 2), 6).reshape(n, -1)
        e_m, e_r = (v.reshape(n, -1) for v in il.point_matmul(w, *j_mid))
        spread = np.minimum(
            il.round_up(e_r + contrib_box.sum(axis=1) + second_box, 8),
            il.round_up(e_r + contrib.sum(axis=1) + second, 8),
        )  # |e(x) - e_m| <= spread
        ub_first = il.round_up(np.abs(e_m) + spread, 2)
        j_box = il.round_up(j_mid[1] + delta, 2)  # |J(x) - J(m)_computed| <= this on the box
        wj_m, wj_r = il.point_matmul(w, j_mid[0], j_box)
        nat = il.round_up(np.abs(w) @ il.round_up(np.abs(j_mid[0]) + j_box, 1), 6).reshape(n, -1)
        # the entries' own Taylor form: e(m) + grad e(m) t ± 1/2 sum_kl |d2e/dx_k dx_l|(X) r_k r_l
        hess = taylor.entry_hessian((wj_m, wj_r), (j_mid[0], j_box), da, ha)  # (n, k, l, entries)
        rem_e = taylor.remainder(hess[..., None, None], rad)[..., 0, 0]
        ub_taylor = il.round_up(np.abs(e_m) + e_r + contrib.sum(axis=1) + rem_e, 4)
        ub = np.minimum(np.minimum(ub_first, nat), ub_taylor)
        grad = (-wf_m.reshape(n, 6, -1).transpose(0, 2, 1), wf_r.reshape(n, 6, -1).transpose(0, 2, 1))
        ub = np.where(regular[:, None] & ~np.isnan(ub), ub, np.inf)
        spread = np.minimum(spread, il.round_up(e_r + contrib.sum(axis=1) + rem_e, 3))
        objective = self._entry_slopes(regular, e_m, spread, (wj_m, wj_r), (j_mid[0], j_box), da, grad, hess, rad)
        objective.upper = ub
        # smear: the first-order part of each coordinate and its share of the second-order
        # remainder (sum_l |J H_kl J| r_k r_l), which dominates the bound of a large box
        with np.errstate(invalid="ignore"):
            share = (jhj * (rad[:, :, None] * rad[:, None, :])[..., None, None]).sum(axis=2)  # (n, k, 6, 6)
        share = (np.abs(w) @ share).reshape(n, 6, -1)
        smear = contrib + share
        objective.smear = np.where(np.isfinite(smear), smear, 0.0).transpose(0, 2, 1)
        rows = np.arange(n)
        worst = np.argmax(ub, axis=1)
        # values reached: at the midpoint, and at the corner where the worst entry's linear
        # part is largest in magnitude
        slope = -(wf_m.reshape(n, 6, -1)[rows, :, worst]) * np.sign(e_m[rows, worst])[:, None]
        corner = np.where(slope > 0, hi, np.where(slope < 0, lo, mid))
        (ec_m, ec_r), regular_c = self.point_entries(corner)
        at_mid = np.where(regular_mid, np.max(_below(np.abs(e_m) - e_r), axis=1), -np.inf)
        at_corner = np.where(regular_c, np.max(_below(np.abs(ec_m) - ec_r), axis=1), -np.inf)
        reached = np.maximum(at_mid, at_corner)
        reached_pose = np.where((at_corner > at_mid)[:, None], corner, mid)
        return regular, objective, regular_smear, reached, reached_pose

    def _entry_slopes(self, regular, e_m, spread, wj, j_box, da, grad, hess, rad) -> Bounded:
        """The slopes of ``|e_l|`` over the boxes: ``de/dx_k = -(W J D_k J)`` with J over
        the box, signed by e where its sign is proved on the whole box (``|e_m| > spread``,
        or the natural ``W J`` excluding 0); unknown (±inf) elsewhere and where A is not regular."""
        n = e_m.shape[0]
        s_m, s_r = il.matmul(wj[0][:, None], wj[1][:, None], *da)  # (W J) D_k, (n, k, rows, 6)
        s_m, s_r = il.matmul(s_m, s_r, j_box[0][:, None], j_box[1][:, None])
        s_m = s_m.reshape(n, 6, -1).transpose(0, 2, 1)  # (box, entry, x_k)
        s_r = s_r.reshape(n, 6, -1).transpose(0, 2, 1)
        # ∩ the centred form -grad e(m) ± sum_l |d2e/dx_k dx_l| r_l (the sign of -W J D J)
        c_lo, c_hi = taylor.centred_slope(
            -grad[0] - grad[1], -grad[0] + grad[1], hess.transpose(0, 3, 1, 2), rad[:, None, None, :]
        )
        n_lo, n_hi = il.bounds(s_m, s_r)
        s_m, s_r = il.from_bounds(np.maximum(n_lo, c_lo), np.minimum(n_hi, c_hi))
        nat_m, nat_r = (v.reshape(n, -1) for v in wj)
        definite = (np.abs(e_m) > spread) | (np.abs(nat_m) > nat_r)
        sign = np.where(definite & regular[:, None], -np.sign(e_m), 0.0)  # d|e|/dx = -sign(e) (W J D J)
        lo, hi = il.bounds(sign[:, :, None] * s_m, s_r)
        known = (sign != 0)[:, :, None] & ~np.isnan(lo) & ~np.isnan(hi)
        lo, hi = np.where(known, lo, -np.inf), np.where(known, hi, np.inf)
        return Bounded(np.empty((n, 0)), lo, hi, np.empty((n, 0)), np.ones(e_m.shape[1]))

    def point_entries(self, x):
        """Enclosures ``(e_m, e_r)`` (n, entries) of the entries at poses ``x`` (n, 6), and
        where A is proved regular there."""
        (_, (a_lo, a_hi)) = self.values.enclose(x, x)
        a_m, a_r = il.from_bounds(a_lo, a_hi)
        regular, _, _, jm, jr = il.inverse(a_m, a_r, self.weights)
        e_m, e_r = il.point_matmul(self.w, jm, jr)
        n = x.shape[0]
        return (e_m.reshape(n, -1), e_r.reshape(n, -1)), regular


def _no_nan(v):
    return np.where(np.isnan(v), np.inf, v)


def _below(v):
    """``v`` (one rounded subtraction) moved below its exact value."""
    return il.round_out(v, v)[0]


def _centred(f_lo, f_hi, d_mag, rad):
    """``[f(m)] ± sum_k |f'_k| rad_k`` (the last axis of ``d_mag`` and ``rad`` is the pose coordinate)."""
    spread = il.round_up((d_mag * rad).sum(axis=-1), 6)
    return il.round_out(f_lo - spread, f_hi + spread)


def _intersect(a, b):
    return np.maximum(a[0], b[0]), np.minimum(a[1], b[1])


def _row_smear(d_mag, rad, slack):
    """Smear of the row with the least slack: which coordinate to bisect to decide it."""
    rows = np.argmin(np.where(np.isnan(slack), -np.inf, slack), axis=1)
    sm = d_mag[np.arange(d_mag.shape[0]), rows] * rad
    return np.where(np.isfinite(sm), sm, 0.0)
