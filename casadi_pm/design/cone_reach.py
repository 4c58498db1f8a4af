"""Before any solve: can any design of the box keep every joint in its cone (and every leg
in its stroke) over the whole workspace?

The joint centres of a hexapod at a platform pose are closed-form, so the cone angles can
be checked at every pose for the same candidate designs as the strokes
(:func:`.reachability.candidate_designs`) in milliseconds.  Measured on the shipped
hexapod_workspace.yaml with 27 orientations (each Euler angle in {-0.15, 0, 0.15} rad,
729 poses): no design of the box keeps the platform joints within their 40 deg cones
together with the strokes, and IPOPT spent 67 s before ``Infeasible_Problem_Detected``.

Unlike the strokes (:mod:`.reachability`, a refusal), this is a warning said before the
solve: the cone rows are not closed-form in every model and the evidence (sampled designs
plus one least-excess search, a local minimum) is weaker than a proof, so IPOPT runs all
the same and the designer reads why it will probably fail.
"""

from __future__ import annotations

from typing import List

import casadi as ca
import numpy as np

from .joint_cones import cone_angles
from .reachability import candidate_designs, least_excess, leg_joints, pose_arrays, stroke_rows

TOLERANCE = 1e-9  # rad beyond a cone (and relative stroke width) still counted inside


class _Workspace:
    """The poses as arrays, the closed-form joint centres (built once) and their batched
    evaluation at one design."""

    def __init__(self, problem):
        self.problem = problem
        self.n = problem.n_poses
        self.points, self.rot, self.r9 = pose_arrays(problem)
        self.leg_joints = leg_joints(problem)
        self.fn = self.leg_joints.map(self.n)

    def joints(self, design):
        """(base, platform) joint centres, (K, m, 3) each."""
        b, c = (np.asarray(v, float) for v in self.fn(design, self.points, self.r9))
        m = b.shape[1] // self.n
        # the map puts each pose's m columns side by side: column pose * m + leg
        return (x.reshape(3, m, self.n, order="F").transpose(2, 1, 0) for x in (b, c))


def _beyond(problem, ws: _Workspace, design):
    """(cone excess in rad (K, cones), stroke excess in stroke widths (K,), -inf without
    strokes), each <= 0 inside, nan where a leg has no length: at every pose of ``design``."""
    cones = problem.constraints.joint_cones
    base, plat = ws.joints(design)
    over = cone_angles(cones, ws.rot, base, plat) - np.array([c.max_angle for c in cones])
    stroke = problem.constraints.stroke
    if not stroke:
        return over, np.full(ws.n, -np.inf)
    lo, hi = np.array(stroke, float).T
    legs = problem.mechanism.legs
    q = np.linalg.norm(plat - base, axis=2) * np.array([leg.sign for leg in legs]) - np.array(
        [leg.offset for leg in legs]
    )
    return over, np.max(np.maximum(lo - q, q - hi) / (hi - lo), axis=1)


def _excess(problem, ws: _Workspace, design):
    """(largest cone excess in rad, largest stroke excess in widths, worst cone index): <= 0 inside."""
    over, s_over = _beyond(problem, ws, design)
    s_ex = float(np.max(s_over))
    if not np.all(np.isfinite(over)):
        return np.inf, s_ex, 0
    k = int(np.argmax(over.max(axis=0)))
    return float(over.max()), s_ex, k


def check_cones_reachable(problem) -> List[str]:
    """Lines to print before the solve when the start violates a cone and no design found
    keeps every cone and stroke at every pose (empty otherwise)."""
    cones = problem.constraints.joint_cones
    if not cones or not problem.platform_poses or problem.model != "hexapod" or not problem.design:
        return []
    ws = _Workspace(problem)
    designs = candidate_designs(problem, ws.n)
    best, best_key = designs[0], (np.inf,)
    for i, d in enumerate(designs):
        cone_ex, stroke_ex, _ = _excess(problem, ws, d)
        if i == 0 and cone_ex <= TOLERANCE:
            return []  # the start keeps every joint in its cone: nothing to say here
        if cone_ex <= TOLERANCE and stroke_ex <= TOLERANCE:
            return []  # a design of the box meets both: IPOPT may find it
        key = (max(cone_ex, 0.0) + max(stroke_ex, 0.0),)
        if key < best_key:
            best, best_key = d, key
    design = _least_excess_design(problem, ws, best)
    cone_ex, stroke_ex, k = _excess(problem, ws, design)
    if cone_ex <= TOLERANCE and stroke_ex <= TOLERANCE:
        return []
    c = cones[k]
    values = ", ".join(f"{n} = {v:.6g}" for n, v in zip(problem.design_names, design))
    where = (
        f"{c.side} joint {c.leg + 1} still bends {np.degrees(cone_ex):.3g} deg beyond its "
        f"{np.degrees(c.max_angle):.4g} deg cone"
    )
    if stroke_ex > TOLERANCE:
        where += f" and a leg leaves its stroke by {stroke_ex:.3g} of the stroke's width"
    return [
        f"no design found keeps every joint in its cone and every leg in its stroke at all "
        f"{ws.n} poses: {len(designs)} designs within the design bounds checked, and the design least beyond them "
        f"({values}; a local minimum: evidence, not a proof) {where}. The problem is probably infeasible "
        "(IPOPT runs all the same): widen constraints.joint_cones or constraints.stroke, or shrink the "
        "workspace's orientations"
    ]


def _pose_rows(problem, joints: ca.Function) -> ca.Function:
    """``cone_stroke_rows(p, point, rotation) -> (cos deficit per cone, q per leg)`` at one
    pose: ``cos(max) - cos(angle)`` (<= 0 inside the cone) and the actuator values, from
    the joint centres ``joints`` (:func:`.reachability.leg_joints`)."""
    p = ca.SX.sym("p", len(problem.design))
    point = ca.SX.sym("point", 3)
    r9 = ca.SX.sym("rotation", 9)
    b, c = joints(p, point, r9)
    rot = ca.reshape(r9, 3, 3)
    deficit = []
    for cone in problem.constraints.joint_cones:
        u = c[:, cone.leg] - b[:, cone.leg]
        axis = ca.DM(cone.axis) if cone.side == "base" else ca.mtimes(rot, ca.DM(cone.axis))
        deficit.append(np.cos(cone.max_angle) - ca.dot(u, axis) / ca.norm_2(u))
    legs = problem.mechanism.legs
    q = [ca.norm_2(c[:, j] - b[:, j]) * leg.sign - leg.offset for j, leg in enumerate(legs)]
    return ca.Function(
        "cone_stroke_rows",
        [p, point, r9],
        [ca.vertcat(*deficit), ca.vertcat(*q)],
        ["p", "point", "rotation"],
        ["deficit", "q"],
    )


SUBSET_POSES = 48  # the poses nearest to violation the feasibility phase solves on (then grown)
SUBSET_ROUNDS = 4


def _pose_excess(problem, ws: _Workspace, design) -> np.ndarray:
    """Per pose: the largest of the cone excess (rad) and the stroke excess (widths)."""
    over, s_over = _beyond(problem, ws, design)
    worst = np.maximum(over.max(axis=1), s_over)
    return np.where(np.isfinite(worst), worst, np.inf)


def _least_excess_design(problem, ws: _Workspace, start):
    """min s over the design box s.t. every cone row cos(max) - cos(angle) <= s and every
    stroke row (in widths) <= s, from ``start``; the better of it and ``start``.  Solved on
    the :data:`SUBSET_POSES` poses nearest to violation, grown by the worst pose outside
    while one is beyond the subset's optimum (thousands of rows cost 11-18 s as one NLP)."""
    rows_fn = _pose_rows(problem, ws.leg_joints)
    design = np.asarray(start, float)
    subset = set(np.argsort(-_pose_excess(problem, ws, design))[:SUBSET_POSES].tolist())
    best = design
    for _ in range(SUBSET_ROUNDS):
        idx = sorted(subset)
        design = _solve_on(problem, ws, rows_fn, idx, design)
        ex = _pose_excess(problem, ws, design)
        if ex.max() < _pose_excess(problem, ws, best).max():
            best = design
        inside = ex[idx].max()
        worse = [int(k) for k in np.argsort(-ex)[:SUBSET_POSES] if ex[k] > inside + TOLERANCE and k not in subset]
        if not worse:
            break
        subset.update(worse)
    return best


def _solve_on(problem, ws: _Workspace, rows_fn, idx, start):
    """The feasibility phase (:func:`.reachability.least_excess`) on the poses ``idx``: cone
    rows (cosine deficits) and stroke rows (in widths) below one s."""
    stroke = problem.constraints.stroke
    points, r9 = ca.DM(ws.points[:, idx]), ca.DM(ws.r9[:, idx])

    def rows_of(p):
        deficit, q = rows_fn.map(len(idx))(p, points, r9)
        rows = [ca.vec(deficit)]
        if stroke:
            lo, hi = np.array(stroke, float).T
            rows.append(stroke_rows(q, lo, hi))
        return ca.vertcat(*rows)

    return least_excess(problem, "cone_feasibility", rows_of, 1.0, start)
