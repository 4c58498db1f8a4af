"""Before any solve: can the strokes reach the workspace at all?

A hexapod's actuator values at a platform pose are closed-form (leg length
``|t + R c_k - b_k| = sign_k (q_k + offset_k)``), so the strokes can be checked at every
pose for many designs in milliseconds, long before the NLP is built.  A workspace 50 mm
too high for the strokes otherwise costs a full IPOPT run (minutes) before
``Infeasible_Problem_Detected``.

The designs checked: the start, the corners of the design box (every corner up to
:data:`MAX_CORNER_DIMS` design variables, else :data:`SAMPLED_CORNERS` seeded random
corners) and :data:`INTERIOR_POINTS` seeded uniform points inside it (not scipy's Sobol: importing
scipy.stats costs seconds, more than the whole check) (a dimension with an
infinite bound keeps its initial value).  When the start keeps every leg in its stroke
nothing is said.  Otherwise:

* some checked design does: the start's violations are reported (the caller prints them
  before the solve) with that design, and IPOPT starts from the file's design all the same;
* none does: :func:`check_reachable` raises a ProblemError (exit 2) naming each leg that
  cannot reach, the actuator range the poses need against its stroke, and the poses.  It
  is a refusal on evidence, not a proof: it says how many designs were checked, and a
  designer who knows better widens the box or the strokes.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, List, Optional

import casadi as ca
import numpy as np

from ..errors import ProblemError
from ..model.hexapod import joint_point
from ..model.rotations import rotation_from_euler
from ..spec.expr import resolve_all
from ..spec.units import degree_like_euler

MAX_CORNER_DIMS = 8  # 256 corners
SAMPLED_CORNERS = 256
INTERIOR_POINTS = 64
MAX_EVALUATIONS = 4_000_000  # designs x poses; fewer interior points beyond it (10,000 poses: ~300 designs)
TOLERANCE = 1e-9  # relative to the stroke's width


@dataclass
class LegShortfall:
    """One leg at the start: the range of actuator values the poses need against its stroke."""

    actuator: str
    needed: tuple  # (min, max) of q over the poses
    stroke: tuple
    poses: List[int]  # 1-based poses outside the stroke
    unit: str = ""  # the actuator values' unit as the file writes them ("mm"; "" when not one length)

    def text(self) -> str:
        shown = ", ".join(map(str, self.poses[:8])) + (", ..." if len(self.poses) > 8 else "")
        lo, hi = self.stroke
        u = f" {self.unit}" if self.unit else ""
        return (
            f"{self.actuator} needs {self.needed[0]:.6g} .. {self.needed[1]:.6g}{u} over the poses, stroke "
            f"[{lo:.6g}, {hi:.6g}]{u}: {len(self.poses)} pose(s) outside ({shown})"
        )


@dataclass
class Reachability:
    """What the check found; ``ok`` when the start keeps every leg in its stroke."""

    designs_checked: int
    shortfalls: List[LegShortfall] = field(default_factory=list)  # at the start
    feasible_design: Optional[dict] = None  # a checked design keeping every leg in its stroke

    @property
    def ok(self) -> bool:
        return not self.shortfalls

    def lines(self, others: str = "") -> list:
        """The notice printed before the solve when the start is outside the strokes but a
        checked design is not (the start's violations themselves are listed with the others).
        The design was searched for the strokes only; ``others``: what it does to the other
        constraints (results/start_check.py suggested_design_line), if checked."""
        if self.ok or self.feasible_design is None:
            return []
        values = ", ".join(f"{k} = {v:.6g}" for k, v in self.feasible_design.items())
        legs = len(self.shortfalls)
        return [
            f"the start puts {legs} leg{'s' if legs != 1 else ''} (actuator{'s' if legs != 1 else ''} "
            f"{', '.join(s.actuator for s in self.shortfalls)}) outside their strokes at some pose; a design "
            f"within the design bounds keeps every leg in its stroke at every pose ({values}; found for the "
            f"strokes only{'; ' + others if others else ', not checked against the other constraints'}); "
            "IPOPT starts from the file's design all the same"
        ]


def leg_joints(problem) -> ca.Function:
    """``leg_joints(p, point, rotation) -> (base, platform)``: the joint centres (3 x m each,
    in the base frame) with the platform point at ``point`` and ``rotation`` (3 x 3,
    column-major), for design ``p``."""
    p = ca.SX.sym("p", len(problem.design))
    point = ca.SX.sym("point", 3)
    r9 = ca.SX.sym("rotation", 9)
    rot = ca.reshape(r9, 3, 3)
    env = {n: p[i] for i, n in enumerate(problem.design_names)}
    resolve_all(problem.parameters, env)
    origin = point - ca.mtimes(rot, ca.DM(problem.platform.point))
    base = [joint_point(leg.base, env) for leg in problem.mechanism.legs]
    plat = [origin + ca.mtimes(rot, joint_point(leg.platform, env)) for leg in problem.mechanism.legs]
    return ca.Function(
        "leg_joints", [p, point, r9], [ca.horzcat(*base), ca.horzcat(*plat)], ["p", "point", "rotation"], ["b", "c"]
    )


def leg_actuators(problem, joints: Optional[ca.Function] = None) -> ca.Function:
    """``leg_actuators(p, point, rotation) -> q``: the actuator values placing the platform
    point at ``point`` with ``rotation`` (3 x 3, column-major), for design ``p``: the leg
    lengths between :func:`leg_joints` (given, or built here)."""
    p = ca.SX.sym("p", len(problem.design))
    point = ca.SX.sym("point", 3)
    r9 = ca.SX.sym("rotation", 9)
    b, c = (joints or leg_joints(problem))(p, point, r9)
    q = [ca.norm_2(c[:, k] - b[:, k]) * leg.sign - leg.offset for k, leg in enumerate(problem.mechanism.legs)]
    return ca.Function("leg_actuators", [p, point, r9], [ca.vertcat(*q)], ["p", "point", "rotation"], ["q"])


def pose_arrays(problem):
    """(points (3, K), rotations (K, 3, 3), rotations column-major (9, K)) of the platform poses."""
    points = np.array([pose.point for pose in problem.poses], float).T
    rot = np.array([rotation_from_euler(pose.euler, problem.platform.euler) for pose in problem.poses])
    return points, rot, np.array([r.ravel(order="F") for r in rot]).T


def candidate_designs(problem, n_poses: int) -> np.ndarray:
    """The start, the box corners and seeded points inside the box (one design per row)."""
    start = np.asarray(problem.design_initial, float)
    lo = np.array([d.lower for d in problem.design], float)
    hi = np.array([d.upper for d in problem.design], float)
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    rows = [start]
    dims = np.flatnonzero(finite)
    if dims.size:
        if dims.size <= MAX_CORNER_DIMS:
            pattern = np.array(list(itertools.product((0, 1), repeat=dims.size)), float)
        else:
            pattern = np.random.default_rng(0).integers(0, 2, (SAMPLED_CORNERS, dims.size)).astype(float)
        budget = max(0, min(INTERIOR_POINTS, MAX_EVALUATIONS // max(n_poses, 1) - len(pattern) - 1))
        if budget:
            inside = np.random.default_rng(1).random((budget, dims.size))
            pattern = np.vstack([pattern, inside])
        for u in pattern:
            d = start.copy()
            d[dims] = lo[dims] + u * (hi[dims] - lo[dims])
            rows.append(d)
    return np.asarray(rows)


def check_reachable(problem) -> Reachability:
    """The strokes at every platform pose for the candidate designs (module docstring);
    raises a ProblemError when no checked design keeps every leg in its stroke."""
    stroke = problem.constraints.stroke
    if stroke is None or not problem.platform_poses or problem.model != "hexapod":
        return Reachability(0)
    n = problem.n_poses
    points, _, rots = pose_arrays(problem)
    designs = candidate_designs(problem, n)
    lo = np.array([s[0] for s in stroke])[:, None]
    hi = np.array([s[1] for s in stroke])[:, None]
    tol = TOLERANCE * np.maximum(hi - lo, 1e-300)
    fn = leg_actuators(problem).map(n)
    feasible = None
    start_q: Any = None
    best, best_excess = designs[0], np.inf
    for i, d in enumerate(designs):
        q = np.asarray(fn(d, points, rots), float)
        outside = (q < lo - tol) | (q > hi + tol) | ~np.isfinite(q)
        if i == 0:
            start_q, start_outside = q, outside
            if not outside.any():
                return Reachability(len(designs))
        elif not outside.any():
            feasible = d
            break
        excess = _largest_excess(q, lo, hi)
        if excess < best_excess:
            best, best_excess = d, excess
    least: Any = None
    if feasible is None:  # the samples missed it, or there is none: minimise the largest excess from the best
        least, least_excess = _least_excess_design(problem, fn, points, rots, lo, hi, best)
        if least_excess <= float(np.max(tol)):
            feasible = least
    shortfalls = [
        LegShortfall(
            problem.actuators[k],
            (float(np.nanmin(start_q[k])), float(np.nanmax(start_q[k]))),
            tuple(stroke[k]),
            [int(j) + 1 for j in np.flatnonzero(start_outside[k])],
            problem.units.length,  # a hexapod's actuators are leg lengths
        )
        for k in range(len(stroke))
        if start_outside[k].any()
    ]
    report = Reachability(
        len(designs), shortfalls, None if feasible is None else dict(zip(problem.design_names, feasible.tolist()))
    )
    if feasible is None:
        values = ", ".join(f"{k} = {v:.6g}" for k, v in zip(problem.design_names, least))
        hint = degree_like_euler(problem)
        raise ProblemError(
            "constraints.stroke",
            (f"{hint}. No" if hint else "no")  # the likely cause first, before the numbers
            + " design reaches the workspace within the strokes (the absolute range of each leg's length, "
            "constraints.stroke): at the start "
            + "; ".join(s.text() for s in shortfalls)
            + f"; none of the {len(designs)} designs checked (the start, the design box's corners and random points "
            f"inside it) keeps every leg in its stroke at every pose, and the design minimising the largest excess "
            f"over the box (from the best of them) still leaves a leg {least_excess:.6g} {problem.units.length} "
            "beyond its stroke "
            f"({values}; a local minimum: evidence, not a proof). Lower or shrink the workspace, or widen "
            "constraints.stroke, or start from a design you know reaches it",
        )
    return report


def _largest_excess(q, lo, hi) -> float:
    """How far the worst actuator value lies beyond its stroke (<= 0: all inside)."""
    if not np.all(np.isfinite(q)):
        return np.inf
    return float(np.max(np.maximum(lo - q, q - hi)))


def stroke_rows(q, lo, hi):
    """The stroke rows of actuator values ``q`` (m x K, CasADi) in widths of each stroke
    (legs of any size weigh alike): ``(q - hi) / w`` and ``(lo - q) / w``, one column, each
    <= 0 inside; ``lo``, ``hi``: (m,) or (m, 1)."""
    n = q.shape[1]
    lo, hi = (ca.repmat(ca.DM(np.asarray(v, float).reshape(-1, 1)), 1, n) for v in (lo, hi))
    width = hi - lo
    return ca.vertcat(ca.vec((q - hi) / width), ca.vec((lo - q) / width))


def least_excess(problem, name: str, rows_of, s_start: float, start) -> np.ndarray:
    """The feasibility phase: min s over the design box s.t. ``rows_of(p) <= s`` (every row,
    a CasADi column of the design ``p``), from ``start``: one small IPOPT solve, no pose
    unknowns.  The design found, clipped to the box (IPOPT keeps bounds to its tolerance)."""
    nd = len(problem.design)
    x = ca.MX.sym("x", nd + 1)
    lbx = [d.lower for d in problem.design] + [-np.inf]
    ubx = [d.upper for d in problem.design] + [np.inf]
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 200}
    solver = ca.nlpsol(name, "ipopt", {"x": x, "f": x[nd], "g": rows_of(x[:nd]) - x[nd]}, opts)
    res = solver(x0=np.append(start, s_start), lbx=lbx, ubx=ubx, ubg=0)
    return np.clip(np.asarray(res["x"]).ravel()[:nd], lbx[:nd], ubx[:nd])


def _least_excess_design(problem, fn, points, rots, lo, hi, start):
    """The strokes' feasibility phase (:func:`least_excess`) from ``start``.  Returns
    (design, its largest excess, recomputed)."""
    q0 = np.asarray(fn(start, points, rots), float)
    s0 = _largest_excess(q0, lo, hi)
    s_start = float(np.max(np.maximum(lo - q0, q0 - hi) / (hi - lo))) if np.isfinite(s0) else 1.0
    design = least_excess(
        problem,
        "stroke_feasibility",
        lambda p: stroke_rows(fn(p, ca.DM(points), ca.DM(rots)), lo, hi),
        s_start,
        start,
    )
    excess = _largest_excess(np.asarray(fn(design, points, rots), float), lo, hi)
    if excess > s0:  # IPOPT made it worse (or failed): keep the sampled best
        return np.asarray(start, float), s0
    return design, excess
