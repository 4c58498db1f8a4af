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

import casadi as ca
import numpy as np

from ..design.exchange import VIOLATION_RTOL
from ..spec.schema import OUTPUT_ROWS
from . import interval_linalg as il
from .interval_graph import IntervalGraph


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
        values = ca.Function("certify_values", [p, x], [q, a, g], ["p", "x"], ["q", "A", "g"])
        slopes = ca.Function(
            "certify_slopes", [p, x], [ca.jacobian(ca.vec(a), x), ca.jacobian(g, x)], ["p", "x"], ["dA", "dg"]
        )
        design = np.asarray(design, float)
        self.values = IntervalGraph(values, design)
        self.slopes = IntervalGraph(slopes, design)
        stroke = problem.constraints.stroke
        self.stroke = None if not stroke else np.asarray(stroke, float)
        # An optimum sits ON its active constraints, to IPOPT's tolerance (the trial's optics
        # hexapod: q5 = 130 - 6e-11 mm at a corner): strokes and cones are proved to the same
        # relative tolerance the exchange judges violations by (VIOLATION_RTOL of a stroke's
        # width; of a cone's angle, as a change of its cosine row), not to the last ulp.
        self.stroke_tol = None if self.stroke is None else VIOLATION_RTOL * (self.stroke[:, 1] - self.stroke[:, 0])
        limits = np.array([c.max_angle for c in problem.constraints.joint_cones], float)
        self.cone_tol = VIOLATION_RTOL * limits * np.sin(limits)

    def evaluate(self, lo, hi) -> BoxVerdicts:
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        n = lo.shape[0]
        mid = np.clip(0.5 * lo + 0.5 * hi, lo, hi)
        rad = il.round_up(np.maximum(mid - lo, hi - mid), 1)  # |x - m| <= rad on the box
        (q_lo, q_hi), (a_lo, a_hi), (g_lo, g_hi) = self.values.enclose(np.vstack([lo, mid]), np.vstack([hi, mid]))
        (da_lo, da_hi), (dg_lo, dg_hi) = self.slopes.enclose(lo, hi)
        da_lo = da_lo.reshape(n, 6, 6, 6).transpose(0, 3, 2, 1)  # (box, x_k, row, col) from vec(A) column-major
        da_hi = da_hi.reshape(n, 6, 6, 6).transpose(0, 3, 2, 1)
        da_m, da_r = il.from_bounds(da_lo, da_hi)
        da_mag = il.mag(da_m, da_r)

        # A over the box: natural ∩ centred
        a_c = _centred(a_lo[n:], a_hi[n:], da_mag.transpose(0, 2, 3, 1), rad[:, None, None, :])
        a_box = _intersect((a_lo[:n], a_hi[:n]), a_c)
        a_m, a_r = il.from_bounds(*a_box)
        pm_m, pm_r = il.from_bounds(a_lo[n:], a_hi[n:])
        regular_mid, _, c_mid, jm_m, jm_r = il.inverse(pm_m, pm_r, self.weights)
        # sign det A(m) = sign det C when ||I - C A(m)|| < 1; taken only where the
        # floating-point determinants of C and of mid A(m) agree (their product is about 1)
        sign_c, sign_a = np.linalg.slogdet(c_mid)[0], np.linalg.slogdet(pm_m)[0]
        sign = np.where(regular_mid & (sign_c == sign_a), sign_c, 0.0)
        regular, bound, smear, reached, reached_pose = self._entries(
            lo, hi, mid, rad, regular_mid, (jm_m, jm_r), (da_m, da_r)
        )

        verdicts = BoxVerdicts(
            mid=mid,
            regular=regular,
            bound=bound,
            smear=smear,
            reached=reached,
            reached_pose=reached_pose,
            mid_sign=sign,
            strokes_hold=np.ones(n, bool),
            strokes_fail=np.zeros(n, bool),
            strokes_fail_pose=mid,
            stroke_smear=np.zeros((n, 6)),
            cones_hold=np.ones(n, bool),
            cones_fail=np.zeros(n, bool),
            cones_fail_pose=mid,
            cone_smear=np.zeros((n, 6)),
        )
        a_mag = il.mag(a_m, a_r)
        rows = np.arange(n)
        if self.stroke is not None:
            s_lo, s_hi = self.stroke[:, 0] - self.stroke_tol, self.stroke[:, 1] + self.stroke_tol
            q_box = _intersect((q_lo[:n], q_hi[:n]), _centred(q_lo[n:], q_hi[n:], a_mag, rad[:, None, :]))
            verdicts.strokes_hold = np.all((q_box[0] >= s_lo) & (q_box[1] <= s_hi), axis=1)
            slack_lo, slack_hi = q_box[0] - s_lo, s_hi - q_box[1]
            slack = np.minimum(slack_lo, slack_hi) / (s_hi - s_lo)
            verdicts.stroke_smear = _row_smear(a_mag, rad, slack)
            # the corner that moves the tightest leg towards its nearer end (by the signs of A(m))
            leg = np.argmin(np.where(np.isnan(slack), -np.inf, slack), axis=1)
            up = (slack_hi < slack_lo)[rows, leg]
            rising = pm_m[rows, leg] > 0
            corner = np.where(rising == up[:, None], hi, lo)
            (qc_lo, qc_hi), _, _ = self.values.enclose(corner, corner)
            fail_mid = np.any((q_lo[n:] > s_hi) | (q_hi[n:] < s_lo), axis=1)
            fail_corner = np.any((qc_lo > s_hi) | (qc_hi < s_lo), axis=1)
            verdicts.strokes_fail = fail_mid | fail_corner
            verdicts.strokes_fail_pose = np.where(fail_mid[:, None], mid, corner)
        if self.n_cones:
            dg_m, dg_r = il.from_bounds(dg_lo, dg_hi)
            dg_mag = il.mag(dg_m, dg_r)
            g_box = _intersect((g_lo[:n], g_hi[:n]), _centred(g_lo[n:], g_hi[n:], dg_mag, rad[:, None, :]))
            # rows >= -tol: shifted by it (rounded outward)
            g_box = il.round_out(g_box[0] + self.cone_tol, g_box[1] + self.cone_tol)
            g_lo, g_hi = il.round_out(g_lo + self.cone_tol, g_hi + self.cone_tol)
            verdicts.cones_hold = np.all(g_box[0] >= 0, axis=1)
            verdicts.cone_smear = _row_smear(dg_mag, rad, g_box[0])
            # the corner that lowers the tightest cone row (by the signs of its slope's midpoint)
            row = np.argmin(np.where(np.isnan(g_box[0]), -np.inf, g_box[0]), axis=1)
            corner = np.where(dg_m[rows, row] > 0, lo, hi)
            _, _, (gc_lo, gc_hi) = self.values.enclose(corner, corner)
            gc_hi = il.round_out(gc_lo + self.cone_tol, gc_hi + self.cone_tol)[1]
            fail_mid = np.any(g_hi[n:] < 0, axis=1)
            fail_corner = np.any(gc_hi < 0, axis=1)
            verdicts.cones_fail = fail_mid | fail_corner
            verdicts.cones_fail_pose = np.where(fail_mid[:, None], mid, corner)
        return verdicts

    def _entries(self, lo, hi, mid, rad, regular_mid, j_mid, da):
        """Regularity of A on the boxes, upper bounds of max |e| over them, the smear of the
        worst entry, and values certainly reached (with their poses).

        With ``A(x) = A(m) + sum_k D_k t_k`` (``t = x - m``, ``D_k`` in the enclosure of
        dA/dx_k over the box, mean-value theorem) and ``M = J(m) (A(x) - A(m))``,
        ``A(x) = A(m) (I + M)``: ``||M|| <= mu < 1`` proves A regular on the box, and
        ``Delta = J(x) - J(m) = -M J(m) - M Delta``, so ``|Delta| <= sum_k |F_k| r_k + |M| |Delta|``
        with ``F_k = J(m) D_k J(m)``: the first-order term keeps the correlation of the entries
        of A through each coordinate (an interval inverse over the box does not: measured 21x
        the sampled width of J on a 6-D box, this 1.5x) and only the small second-order term
        is bounded crudely. Then ``e(x) - e(m) = W Delta`` the same way.
        """
        n, w, d = lo.shape[0], self.w, self.weights
        jb = (j_mid[0][:, None], j_mid[1][:, None])
        m_m, m_r = il.matmul(jb[0], jb[1], *da)  # M_k = J(m) D_k, (n, k, 6, 6)
        m_parts = il.mag(m_m, m_r) * rad[:, :, None, None]  # |M_k| r_k
        m_abs = il.round_up(m_parts.sum(axis=1), 6)  # |M| <= this
        # what each coordinate adds to ||M||: the coordinate to bisect for regularity
        regular_smear = ((m_parts @ d) / d).max(axis=-1)
        regular_smear = np.where(np.isfinite(regular_smear), regular_smear, 0.0)
        mu = il.round_up(il.round_up(m_abs @ d, 6) / d, 1).max(axis=-1)  # ||D^-1 |M| D||_inf
        regular = regular_mid & np.isfinite(mu) & (mu < 1)
        f_m, f_r = il.matmul(m_m, m_r, *jb)  # F_k = M_k J(m)
        f_abs = il.round_up((il.mag(f_m, f_r) * rad[:, :, None, None]).sum(axis=1), 6)
        denom = np.where(regular, 1 - mu, 1.0) * (1 - 4 * il.U)
        # |Delta| by the norm (Neumann series), then once more entrywise through Delta = -F t - M Delta
        col = (il.round_up(f_abs, 1) / d[:, None]).max(axis=-2) / denom[:, None]
        delta = il.round_up(d[:, None] * il.round_up(col, 2)[:, None, :], 1)
        delta = np.minimum(delta, il.round_up(f_abs + m_abs @ delta, 7))
        # entries: e(x) = W J(m) - sum_k (W F_k) t_k - W M Delta
        wf_m, wf_r = il.point_matmul(w, f_m, f_r)
        contrib = il.mag(wf_m, wf_r).reshape(n, 6, -1) * rad[:, :, None]  # (box, x_k, entry)
        second = il.round_up(np.abs(w) @ il.round_up(m_abs @ delta, 6), 6).reshape(n, -1)
        e_m, e_r = (v.reshape(n, -1) for v in il.point_matmul(w, *j_mid))
        ub_first = il.round_up(np.abs(e_m) + e_r + contrib.sum(axis=1) + second, 10)
        nat = il.round_up(np.abs(w) @ il.round_up(np.abs(j_mid[0]) + j_mid[1] + delta, 2), 6).reshape(n, -1)
        ub = np.minimum(ub_first, nat)
        ub = np.where(regular[:, None] & ~np.isnan(ub), ub, np.inf)
        rows = np.arange(n)
        worst = np.argmax(ub, axis=1)
        bound = ub[rows, worst]
        smear = np.where(np.isfinite(contrib[rows, :, worst]), contrib[rows, :, worst], 0.0)
        smear = np.where(regular[:, None], smear, regular_smear)
        # values reached: at the midpoint, and at the corner where the worst entry's linear
        # part is largest in magnitude
        slope = -(wf_m.reshape(n, 6, -1)[rows, :, worst]) * np.sign(e_m[rows, worst])[:, None]
        corner = np.where(slope > 0, hi, np.where(slope < 0, lo, mid))
        (ec_m, ec_r), regular_c = self.point_entries(corner)
        at_mid = np.where(regular_mid, np.max(_below(np.abs(e_m) - e_r), axis=1), -np.inf)
        at_corner = np.where(regular_c, np.max(_below(np.abs(ec_m) - ec_r), axis=1), -np.inf)
        reached = np.maximum(at_mid, at_corner)
        reached_pose = np.where((at_corner > at_mid)[:, None], corner, mid)
        return regular, bound, smear, reached, reached_pose

    def point_entries(self, x):
        """Enclosures ``(e_m, e_r)`` (n, entries) of the entries at poses ``x`` (n, 6), and
        where A is proved regular there."""
        (_, (a_lo, a_hi), _) = self.values.enclose(x, x)
        a_m, a_r = il.from_bounds(a_lo, a_hi)
        regular, _, _, jm, jr = il.inverse(a_m, a_r, self.weights)
        e_m, e_r = il.point_matmul(self.w, jm, jr)
        n = x.shape[0]
        return (e_m.reshape(n, -1), e_r.reshape(n, -1)), regular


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
