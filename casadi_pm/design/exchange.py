"""The exchange (active-pose) solve for problems with many poses.

The min-max optimum over a workspace is set by a handful of poses (the shipped
hexapod_workspace: 4 active entries of 1,800), yet the design NLP carries every pose's
joints, actuators and sensitivities: 729 orientation poses are 35k variables, and IPOPT's
large design steps over hundreds of coupled poses wander (issue 21).  So the NLP is solved
on a small subset of the poses and the subset is grown until it holds every pose that
matters (an exchange or cutting-plane method, as for semi-infinite programs):

1. start from the poses worst at the start design for each objective entry, the poses where
   each constraint kind (stroke, joint limits, joint cones, leg clearance, interference) is
   nearest to active, and the poses nearest the corners of the workspace's bounding box;
2. solve the usual :class:`~.nlp.DesignNLP` on the subset;
3. analyse ALL poses at the new design (tracking the last configurations);
4. add the poses whose objective entries exceed the subset's objective by more than
   :data:`EXCHANGE_RTOL` (relative), or that violate a constraint (the checks report.md
   makes, as relative slacks: :func:`constraint_margins`): violations first, then
   the largest entries, at most :data:`MAX_ADDED_PER_ROUND` per round;
5. re-solve from the previous design (the configurations of every subset pose from the full
   analysis) until no pose is added.

A subset solution whose design no outside pose beats (within the tolerance) and no pose
violates is optimal for the full problem up to that tolerance: the full problem's feasible
set is contained in the subset's, and the subset optimum is feasible for the full one.
The caller (:func:`.optimize.optimize_design`) then inverts the epigraph over ALL poses,
so the reported objective is the true max over every pose.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from ..errors import KinematicsError
from ..notices import notice
from .nlp import DesignNLP, NLPSolution
from .solve_nlp import solve_design_nlp

# Above this many poses ``solver.exchange: auto`` solves by exchange (the 100-pose shipped
# workspace is solved whole in 15 iterations; the 729-pose orientation workspace is not).
EXCHANGE_MIN_POSES = 64
# A pose outside the subset is added when one of its entries exceeds the subset's objective
# by more than this share of it: the reported optimum is then within this relative
# tolerance of the full problem's (it is recomputed over every pose all the same).
EXCHANGE_RTOL = 1e-4
MAX_ADDED_PER_ROUND = 16  # poses added per round, the worst first: bounds each round's NLP growth
MAX_ROUNDS = 30
START_WORST_OVERALL = 4  # besides the worst pose per entry, the few worst poses over all entries
START_NEAREST_PER_KIND = 2  # poses nearest to active per constraint kind
# a constraint's relative slack (constraint_margins) below minus this is a violation: the
# checks report.md makes use absolute tolerances of 1e-9 on margins of order 1e-2 .. 1
VIOLATION_RTOL = 1e-7


@dataclass
class ExchangeRound:
    """One round: the subset solved, the objective before (the subset's true max at the
    round's start design) and after, and the poses added for the next round (1-based)."""

    round: int
    poses: int
    objective_start: float
    objective: float
    iterations: int
    status: str
    added: List[int]
    worst_pose: Optional[int]  # the worst pose outside the subset, 1-based, and its value
    worst_value: Optional[float]

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class ExchangeSolve:
    """What :func:`solve_by_exchange` hands back to :func:`.optimize.optimize_design`."""

    nlp: DesignNLP  # the last round's NLP (its backend is reported)
    solution: NLPSolution  # over ALL poses: configurations from the final full analysis
    final_poses: Optional[list]
    final_error: Optional[str]
    rounds: List[ExchangeRound]


def use_exchange(problem) -> bool:
    """``solver.exchange``: always, never, or auto (more than EXCHANGE_MIN_POSES poses)."""
    mode = getattr(problem.solver, "exchange", "auto")
    if mode == "always":
        return True
    if mode == "never":
        return False
    return problem.n_poses > EXCHANGE_MIN_POSES


def pose_maxima(problem, analyzer, nlp_block, design, poses) -> np.ndarray:
    """(K, n_entries) |objective entries| at every analysed pose (the robust objective: its bounds)."""
    from .objectives import objective_entries, pose_states

    kin = analyzer.kin
    rows = []
    confs = [pa.configuration for pa in poses]
    states = [None] * len(confs) if nlp_block.robust else pose_states(problem, kin, confs, design)
    for conf, state in zip(confs, states):
        if nlp_block.robust:
            rows.append(nlp_block.robust.bounds(design, conf))
        else:
            jac = kin.jacobian(conf.theta, conf.q, design)
            rows.append(objective_entries(jac, problem.objective, problem.load, state))
    return np.abs(np.array(rows, float))


def constraint_margins(problem, analyzer, poses, design) -> dict:
    """Per constraint kind, a relative slack per pose (smaller: nearer to active; negative:
    violated); only the kinds the problem has."""
    from ..precision.stiffness import load_margins, load_model, uses_loads

    kin = analyzer.kin
    confs = [pa.configuration for pa in poses]
    out = {}
    limits = [j for j in problem.constraints.joint_limits if j.name in problem.joints]
    if limits:
        idx = [list(problem.joints).index(j.name) for j in limits]
        lo = np.array([j.lower for j in limits])
        hi = np.array([j.upper for j in limits])
        th = np.array([np.asarray(c.theta, float)[idx] for c in confs])
        span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        out["joint_limit"] = np.min(np.minimum(th - lo, hi - th) / span, axis=1)
    frames = [kin.pose(c.theta, c.q, design) for c in confs]
    rot, base, plat = (np.array([np.asarray(f[i], float) for f in frames]) for i in (1, 3, 4))
    q = np.array([c.q for c in confs], float) if problem.platform_poses else None
    if problem.constraints.objective_bounds:  # a Pareto point's epsilon constraint (design/pareto.py)
        from .pareto import bound_margins

        out["objective_bound"] = bound_margins(problem, kin, confs, design)
    if uses_loads(problem):  # max_deflection, max_leg_force (precision/stiffness.py)
        jacs = [kin.jacobian(c.theta, c.q, design) for c in confs]
        eul = np.array([np.asarray(f[2], float).ravel() for f in frames])
        carried = [getattr(pose, "wrench", None) for pose in problem.poses]
        wrenches: Optional[list] = carried
        if len(carried) != len(confs) or any(w is None for w in carried):
            wrenches = None  # not a timed trajectory's samples (or not one per pose)
        elif getattr(problem.poses[0], "motion", None) is not None:  # leg masses (precision/leg_masses.py)
            from ..precision.dynamics import dynamics_model
            from ..precision.leg_masses import split_motion

            legs = dynamics_model(problem).legs
            assert legs is not None and wrenches is not None  # leg masses on a timed trajectory
            points = [np.asarray(f[0], float).ravel() for f in frames]
            wrenches = [
                np.asarray(w, dtype=float) + np.asarray(legs(b, pt, *split_motion(pose.motion)), dtype=float).ravel()
                for w, b, pt, pose in zip(wrenches, plat, points, problem.poses)
            ]
        centres = [np.asarray(f[0], float).ravel() for f in frames]
        loads = load_model(problem).batch(
            jacs, [c.q for c in confs], rot, eul, wrenches, plats=plat, points=centres, bases=base
        )
        out.update(load_margins(problem, loads))
    return {**frame_margins(problem, q, rot, base, plat), **out}


def frame_margins(problem, q, rot, base, plat) -> dict:
    """The relative slacks of :func:`constraint_margins` that follow from the actuator values
    ``q`` (K, m; None: no stroke check) and the frames: ``rot`` (K, 3, 3), joint centres
    ``base``, ``plat`` (K, m, 3).  Shared with the box search (design/box_exchange.py)."""
    from ..spec.schema import default_pairs
    from .interference import paper_rule_batch
    from .joint_cones import cone_angles

    out = {}
    stroke = problem.constraints.stroke
    if stroke and q is not None:
        lo, hi = np.array(stroke, float).T
        out["stroke"] = np.min(np.minimum(q - lo, hi - q) / (hi - lo), axis=1)
    cones = problem.constraints.joint_cones
    if cones:
        lim = np.array([c.max_angle for c in cones])
        out["joint_cone"] = np.min((lim - cone_angles(cones, rot, base, plat)) / lim, axis=1)
    lc = problem.constraints.leg_clearance
    if lc is not None:
        from .clearance import pair_gaps

        gaps = pair_gaps(lc, base, plat)[0]
        out["leg_clearance"] = (np.min(gaps, axis=1) - lc.clearance) / max(lc.clearance, 1e-12)
    inter = problem.constraints.interference
    if inter is not None and inter.d_min:
        slack = np.full(base.shape[0], np.inf)
        for a, b in inter.pairs or default_pairs(base.shape[1]):
            d, applies = paper_rule_batch(base[:, a], plat[:, a], base[:, b], plat[:, b])
            slack = np.where(applies, np.minimum(slack, (d - inter.d_min) / inter.d_min), slack)
        if np.isfinite(slack).any():
            out["interference"] = slack
    return out


def start_subset(problem, analyzer, block, design, poses) -> List[int]:
    """The first round's poses (0-based, sorted): worst per objective entry and overall,
    nearest to active per constraint kind, nearest the corners of the workspace."""
    chosen: set = set()
    ent = pose_maxima(problem, analyzer, block, design, poses)
    chosen.update(int(k) for k in np.argmax(ent, axis=0))
    chosen.update(int(k) for k in np.argsort(-ent.max(axis=1))[:START_WORST_OVERALL])
    for slack in constraint_margins(problem, analyzer, poses, design).values():
        chosen.update(int(k) for k in np.argsort(slack)[:START_NEAREST_PER_KIND])
    if problem.platform_poses:
        pts = np.array([np.asarray(p.point, float) for p in problem.poses])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = np.where(hi > lo, hi - lo, 1.0)
        for corner in np.array(np.meshgrid(*zip(lo, hi))).reshape(3, -1).T:
            chosen.add(int(np.argmin(np.linalg.norm((pts - corner) / span, axis=1))))
    return sorted(chosen)


def _tracked(problem, poses):
    confs = [pa.configuration for pa in poses]
    return [(c.theta, c.q) for c in confs] if problem.platform_poses else [c.theta for c in confs]


def _solved_into(problem, tracked, subset, sol) -> None:
    """Put the subset NLP's configurations (``sol``) into the all-pose ``tracked`` list."""
    for j, k in enumerate(subset):
        tracked[k] = (sol.thetas[j], sol.qs[j]) if problem.platform_poses else sol.thetas[j]


def _round_line(rec, n_poses, objective, n_violating, rounds) -> str:
    """One round in a sentence: what was solved, how the objective moved, what was added and why."""
    line = f"exchange round {rec.round}: {rec.poses} of {n_poses} poses solved, objective {rec.objective_start:.6g} -> "
    line += f"{objective:.6g}"
    if len(rounds) > 1 and objective > rounds[-2].objective * (1 + 1e-9):
        line += " (above the previous round's: the poses added there constrain the design)"
    outside = (
        ""
        if rec.worst_pose is None
        else f"the largest outside the subset: pose {rec.worst_pose}, {rec.worst_value:.6g}"
    )
    if not rec.added:
        return line + f"; no pose outside exceeds it or violates a constraint ({outside}): done"
    above = len(rec.added) - n_violating
    why = ", ".join(
        t
        for t in (
            f"{n_violating} violating a constraint" if n_violating else "",
            f"{above} above the objective" if above else "",
        )
        if t
    )
    return line + f"; {len(rec.added)} poses added ({why}; {outside})"


def _candidates(problem, analyzer, block, design, poses, subset, rtol):
    """(poses to add, worst outside pose, its value, subset objective): violators first, then
    the outside poses beating the subset's objective by more than rtol, worst first."""
    ent = pose_maxima(problem, analyzer, block, design, poses).max(axis=1)
    inside = np.zeros(len(poses), bool)
    inside[subset] = True
    sub_obj = float(ent[inside].max())
    violated: dict = {}  # outside pose -> its largest relative violation (the solved subset meets its own)
    for slack in constraint_margins(problem, analyzer, poses, design).values():
        for k in np.where((slack < -VIOLATION_RTOL) & ~inside)[0]:
            violated[int(k)] = max(violated.get(int(k), 0.0), float(-slack[k]))
    outside = np.where(~inside)[0]
    worst = int(outside[np.argmax(ent[outside])]) if outside.size else None
    beating = [int(k) for k in outside[np.argsort(-ent[outside])] if ent[k] > sub_obj * (1 + rtol)]
    order = sorted(violated, key=lambda k: -violated[k]) + [k for k in beating if k not in violated]
    return order, worst, (float(ent[worst]) if worst is not None else None), sub_obj, len(violated)


def solve_by_exchange(
    problem, analyzer, initial_poses, scaled=None, quiet=False, max_iter=None, rtol=EXCHANGE_RTOL, stop_when=None
):
    """The exchange solve (module docstring); a :class:`ExchangeSolve` over all poses."""
    from .pose_block import PoseBlock

    block = PoseBlock(problem, analyzer.functions)
    design = np.asarray(problem.design_initial, float)
    poses = initial_poses
    subset = start_subset(problem, analyzer, block, design, poses)
    rounds: List[ExchangeRound] = []
    iterations, ipopt_wall = 0, 0.0
    history: Dict[str, list] = {"obj": [], "inf_pr": [], "inf_du": []}
    status, success, final_error, nlp, sol = "Exchange_Rounds_Exceeded", False, None, None, None
    for r in range(1, MAX_ROUNDS + 1):
        confs = [poses[k].configuration for k in subset]
        nlp, sol, start_obj = solve_design_nlp(
            problem, analyzer, design, confs, scaled, subset, quiet, max_iter, f"design_nlp_exchange_{r}", stop_when
        )
        iterations += sol.iterations
        ipopt_wall += sol.wall_s
        for key in history:
            history[key] += sol.history.get(key, [])
        rec = ExchangeRound(r, len(subset), start_obj, float(sol.t), sol.iterations, sol.status, [], None, None)
        rounds.append(rec)
        if not sol.success:
            status, success = sol.status, False
            why = (
                ": the subset's constraints are a relaxation of the full problem's, which IPOPT therefore "
                "also finds (locally) infeasible"
                if sol.status == "Infeasible_Problem_Detected"
                else ""
            )
            notice(
                f"exchange round {r}: {len(subset)} of {problem.n_poses} poses solved, IPOPT stopped: {sol.status}{why}"
            )
            break
        tracked = _tracked(problem, poses)
        _solved_into(problem, tracked, subset, sol)
        try:
            poses = analyzer.analyze_design(sol.design, tracked=tracked)
        except KinematicsError as exc:
            status, success, final_error = "Exchange_Analysis_Failed", False, str(exc)
            notice(f"exchange round {r}: the full analysis at the new design failed: {exc}")
            break
        design = np.asarray(sol.design, float)
        order, worst, worst_value, sub_obj, n_violating = _candidates(
            problem, analyzer, block, design, poses, subset, rtol
        )
        rec.objective, rec.worst_pose, rec.worst_value = sub_obj, (None if worst is None else worst + 1), worst_value
        rec.added = [k + 1 for k in order[:MAX_ADDED_PER_ROUND]]
        notice(_round_line(rec, problem.n_poses, sub_obj, min(n_violating, len(rec.added)), rounds))
        if not order:
            status, success = sol.status, True
            break
        subset = sorted(set(subset) | set(order[:MAX_ADDED_PER_ROUND]))
    assert nlp is not None and sol is not None
    if status == "Exchange_Rounds_Exceeded":
        notice(f"exchange: still {len(order)} pose(s) to add after {MAX_ROUNDS} rounds; stopped, not converged")
    # every pose's configuration at the last design: the full analysis's where it ran there,
    # else (IPOPT or that analysis failed) the solved subset's and the previous round's elsewhere
    analysed = success or status == "Exchange_Rounds_Exceeded"
    tracked = _tracked(problem, poses)
    if not analysed:
        # the poses outside the subset were never in this NLP: solved again at its last design
        # (from the previous round's configurations), so the last-iterate checks see closure
        # errors the iterate has, not the previous design's (486 "closure violations" of a
        # 29-pose NLP stopped by --max-iter 5 in the trial)
        try:
            poses = analyzer.analyze_design(np.asarray(sol.design, float), tracked=tracked)
            tracked = _tracked(problem, poses)
        except KinematicsError:
            pass  # the caller's own re-analysis says why; the previous configurations stay
        _solved_into(problem, tracked, subset, sol)
    final_poses = poses if analysed else None  # None: the caller re-analyses (unless final_error says why not)
    thetas = [t[0] for t in tracked] if problem.platform_poses else tracked
    qs = [t[1] for t in tracked] if problem.platform_poses else [pa.q for pa in poses]
    full = dataclasses.replace(
        sol,
        status=status,
        success=success,
        iterations=iterations,
        wall_s=ipopt_wall,
        thetas=thetas,
        qs=qs,
        history=history,
    )
    return ExchangeSolve(nlp, full, final_poses, final_error, rounds)
