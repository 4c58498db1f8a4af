"""What one worker does in a global search, and the records it sends back.

Two kinds of work, both plain functions of picklable arguments (the parsed
:class:`~casadi_pm.spec.schema.Problem` travels with every call, never a path):

- :func:`plan_start`: at one start design, the assembly modes at the first pose
  (actuator poses: ``Analyzer.enumerate_modes``, the certified homotopy where the legs
  are distance constraints, else the multi-start with the problem's ``assembly``
  settings; ordered by the first-pose rule: nearest to ``assembly.platform_point`` if
  given, else best-conditioned first); for platform poses the one inverse-kinematics
  configuration of each pose.  A start that does not assemble comes back with its reason.
- :func:`run_task`: one (start, mode) pair: the existing local solve
  (:func:`casadi_pm.design.optimize.optimize_design`) from that start design and mode, and
  a small :class:`TaskRecord`.  Any exception becomes the record's ``error``; nothing
  raised here stops a search.

Each worker process builds (or loads from the compile cache) its own Analyzer once per
problem and keeps it for later calls.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from ..memo import Memo
from ..results.types import Record
from . import budget as budgets

OK_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# per process, keyed by the problem's content: a worker's tasks share one or two problems
_ANALYZERS: Memo = Memo("analyzer", 4, "an Analyzer holds the model's Functions and compiled libraries (tens of MB)")


@dataclass(repr=False)
class StartPlan(Record):
    """The modes found at one start design (or why there are none)."""

    start: int
    design: Dict[str, float]
    modes_found: int
    modes: List[dict]  # {"mode", "theta", "platform_point", "condition", "merit"} in task order
    reason: Optional[str] = None  # why no task runs from this start
    wall_s: float = 0.0


@dataclass(repr=False)
class TaskRecord(Record):
    """One (start, mode) local solve."""

    start: int
    mode: int
    start_design: Dict[str, float]
    start_platform_point: Optional[List[float]] = None
    status: Optional[str] = None  # IPOPT's return status; None when the task failed before IPOPT
    success: bool = False  # IPOPT succeeded and the final design was re-analysed
    final_design: Optional[Dict[str, float]] = None
    objective: Optional[float] = None  # max |e_j| recomputed from the re-solved kinematics
    start_objective: Optional[float] = None
    iterations: Optional[int] = None
    violation: Optional[float] = None
    wall_s: float = 0.0
    error: Optional[str] = None  # why the task failed (an exception, or the final analysis)
    worker: Optional[str] = None
    optimum: Optional[int] = None  # index into the search's optima (set by aggregation)
    way_in: bool = False  # a start without assembly, solved from its least-squares configuration (mode -1)
    # the IPOPT limits this task ran with (search/budget.py), None before the budget existed
    budget: Optional[dict] = field(default=None, metadata={"omit_none": True})
    stopped: Optional[str] = field(default=None, metadata={"omit_none": True})  # "stopped: over budget (...)"
    # stopped in the basin of a known optimum (search/basin.py): [start, mode] of the task that found it
    basin: Optional[List[int]] = field(default=None, metadata={"omit_none": True})
    # where the task's wall went (:func:`run_task`): setup_s (the worker's Analyzer and the start's
    # configurations), ipopt_s (inside IPOPT, every exchange round), rest_s (NLP construction,
    # exchange analyses, the final analysis); ran_s [start, end] in seconds since the search began
    timing: Optional[dict] = field(default=None, metadata={"omit_none": True})
    # the start's merit {"violation", "objective"} (search/mlsl.py: the tasks run best merit first)
    merit: Optional[dict] = field(default=None, metadata={"omit_none": True})
    # why the task did not run (search/mlsl.py), and [start, mode] of the better task that converged
    skipped: Optional[str] = field(default=None, metadata={"omit_none": True})
    near: Optional[List[int]] = field(default=None, metadata={"omit_none": True})


def analyzer_for(problem):
    """This process's Analyzer of ``problem``, built once."""
    from ..numeric.analysis import Analyzer

    return _ANALYZERS.get((problem,), lambda: Analyzer(problem), owner=problem)


def _named(problem, values) -> Dict[str, float]:
    return {d.name: float(v) for d, v in zip(problem.design, np.asarray(values, float))}


def _brief(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"[:500]


def _where() -> str:
    import os
    import socket

    return f"{socket.gethostname()}:{os.getpid()}"


def plan_start(problem, start: int, design, modes_per_start: Optional[int] = None) -> StartPlan:
    """Assembly modes at the first pose of ``design`` (see the module docstring)."""
    t0 = time.perf_counter()
    p = np.asarray(design, float)
    named = _named(problem, p)
    poses = None
    try:
        analyzer = analyzer_for(problem)
        kin = analyzer.kin
        if problem.platform_poses:
            poses = analyzer.analyze_design(p)
            conf = poses[0].configuration
            modes: List[dict] = [
                {
                    "mode": 0,
                    "theta": None,
                    "platform_point": list(map(float, poses[0].q)),
                    "condition": float(conf.condition),
                }
            ]
            found = 1
        else:
            a = problem.assembly
            q = np.asarray(problem.poses[0].q, float)
            confs, how = analyzer.enumerate_modes(q, p, seed=a.seed)  # homotopy where the legs allow it
            found = len(confs)
            if not confs:
                return StartPlan(
                    start,
                    named,
                    0,
                    [],
                    f"no assembly mode at q = {q.tolist()} ({_method(how)})",
                    time.perf_counter() - t0,
                )
            if a.platform_point is not None:
                key = [float(np.linalg.norm(kin.pose(c.theta, c.q, p)[0] - a.platform_point)) for c in confs]
            else:
                key = [float(c.condition) for c in confs]
            confs = [confs[i] for i in np.argsort(key, kind="stable")]
            modes = [
                {
                    "mode": i,
                    "theta": c.theta.tolist(),
                    "platform_point": [float(v) for v in kin.pose(c.theta, c.q, p)[0]],
                    "condition": float(c.condition),
                }
                for i, c in enumerate(confs)
            ]
    except Exception as exc:  # a start that cannot be analysed is recorded, not raised
        return StartPlan(start, named, 0, [], _brief(exc), time.perf_counter() - t0)
    if modes_per_start is not None:
        modes = modes[:modes_per_start]
    for m in modes:
        m["merit"] = _merit(problem, analyzer, p, m, poses)
    return StartPlan(start, named, found, modes, None, time.perf_counter() - t0)


def _merit(problem, analyzer, p, mode, poses) -> Optional[dict]:
    """The start's merit in this mode (search/mlsl.py), None when it cannot be evaluated
    (the task then runs last; its own solve says what is wrong)."""
    from .mlsl import start_merit

    try:
        if poses is None:  # actuator poses: the mode continued over every pose, as the task starts
            poses = initial_poses(problem.with_design(list(p)), analyzer, p, mode["theta"])
        return start_merit(problem, analyzer, p, poses)
    except Exception:  # an unknown merit orders the task last; nothing here stops a search
        return None


def initial_poses(problem, analyzer, design, theta):
    """The analysed start configurations of one task: mode ``theta`` at the first actuator
    pose (polished by Newton), later poses by continuation; platform poses by IK."""
    from ..numeric.analysis import PoseAnalysis

    p = np.asarray(design, float)
    if problem.platform_poses:
        return analyzer.analyze_design(p)
    kin = analyzer.kin
    out: list = []
    for k, pose in enumerate(problem.poses):
        q = np.asarray(pose.q, float)
        if k == 0:
            conf = kin.solve_fk(q, p, np.asarray(theta, float))
        else:
            prev = out[-1].configuration
            conf = kin.continuation(q, p, prev.theta, prev.q, steps=20)
        out.append(PoseAnalysis(q, [conf], 0, {"method": "search task: the start's mode, continued"}))
    return out


def least_squares_poses(problem, analyzer, design, tries=10, seed=0):
    """For a design that does not assemble: at each actuator pose the configuration of least
    closure residual (Levenberg-Marquardt from ``tries`` seeded random joint values; later
    poses from the previous one), as the analysed poses of an NLP start."""
    from scipy.optimize import least_squares

    from ..numeric.analysis import PoseAnalysis

    kin, p = analyzer.kin, np.asarray(design, float)
    n = analyzer.model.n_unknowns
    ranges = np.asarray(analyzer.model.sample_ranges or [(-np.pi, np.pi)] * n, float)
    rng = np.random.default_rng(seed)
    out: list = []
    previous = None
    for pose in problem.poses:
        q = np.asarray(pose.q, float)
        guesses = (
            [previous] if previous is not None else [rng.uniform(ranges[:, 0], ranges[:, 1]) for _ in range(tries)]
        )
        best: Any = None  # scipy's OptimizeResult of the lowest cost
        for th0 in guesses:
            r = least_squares(
                lambda th, q=q: kin.closure_and_jacobian(th, q, p)[0],
                th0,
                method="lm",
                max_nfev=200,
                jac=lambda th, q=q: kin.closure_and_jacobian(th, q, p)[1],
            )
            if best is None or r.cost < best.cost:
                best = r
        previous = best.x
        conf = kin.check(best.x, q, p)
        out.append(PoseAnalysis(q, [conf], 0, {"method": f"least squares, residual {conf.residual:.3g}"}))
    return out


def run_way_in(problem, start: int, design, max_iter: Optional[int] = None, seed: int = 0) -> TaskRecord:
    """A start without assembly: the NLP from its least-squares configuration (at most 100
    IPOPT iterations unless ``max_iter``); ``success`` says whether it reached a design that
    assembles (re-analysed at every pose).  Actuator poses only.  Never raises."""
    from ..design.optimize import optimize_design

    t0 = time.perf_counter()
    rec = TaskRecord(start=int(start), mode=-1, start_design=_named(problem, design), worker=_where(), way_in=True)
    try:
        if problem.platform_poses:
            raise ValueError("no least-squares way in for platform poses")
        analyzer = analyzer_for(problem)
        local = problem.with_design(list(np.asarray(design, float)))
        poses = least_squares_poses(local, analyzer, design, seed=seed + int(start))
        outcome = optimize_design(local, analyzer, poses, quiet=True, max_iter=100 if max_iter is None else max_iter)
        _fill(rec, problem, outcome)
    except Exception as exc:  # recorded with its reason
        rec.error = _brief(exc)
    rec.wall_s = time.perf_counter() - t0
    return rec


def _fill(rec: TaskRecord, problem, outcome) -> None:
    sol = outcome.solution
    rec.status, rec.iterations = sol.status, int(sol.iterations)
    rec.violation = float(sol.max_violation)
    rec.final_design = _named(problem, sol.design)
    rec.objective = None if outcome.objective is None else float(outcome.objective)
    rec.start_objective = float(sol.history["obj"][0]) if sol.history.get("obj") else None
    rec.error = outcome.final_error
    rec.success = bool(sol.status in OK_STATUSES and outcome.final_error is None and rec.objective is not None)


def file_limits(problem, max_iter: Optional[int] = None):
    """(max_iter, max_wall_time) of a task without budget: the run's ``max_iter`` else the file's."""
    return (problem.solver.max_iter if max_iter is None else int(max_iter)), problem.solver.max_wall_time


def run_task(
    problem,
    start: int,
    design,
    mode: dict,
    max_iter: Optional[int] = None,
    budget: Optional[dict] = None,
    basins: Optional[list] = None,
) -> TaskRecord:
    """One local solve from (start design, mode); never raises.  ``budget``
    (:func:`.budget.budget_from`): IPOPT's wall-time and iteration limits for this task,
    never above the file's; a task stopped at them says so in ``stopped``.  ``basins``
    (:func:`.basin.basins_from`): the optima known when it was submitted; a task whose
    iterate settles in the basin of one stops there (``stopped``, ``basin``)."""
    from ..design.optimize import optimize_design
    from .basin import BasinStop

    t0 = time.perf_counter()
    rec = TaskRecord(
        start=int(start),
        mode=int(mode["mode"]),
        start_design=_named(problem, design),
        start_platform_point=mode.get("platform_point"),
        worker=_where(),
        budget=budget,
        merit=mode.get("merit"),
    )
    file_iter, file_wall = file_limits(problem, max_iter)
    epoch, setup_s, ipopt_s = time.time(), None, None
    try:
        analyzer = analyzer_for(problem)
        local = problem.with_design(list(np.asarray(design, float)))
        if budget is not None:
            solver = dataclasses.replace(
                local.solver,
                max_wall_time=min(float(budget["wall_s"]), file_wall or float("inf")),
            )
            local = dataclasses.replace(local, solver=solver)
            max_iter = min(int(budget["iterations"]), file_iter)
        poses = initial_poses(local, analyzer, design, mode.get("theta"))
        setup_s = time.perf_counter() - t0
        stop = BasinStop(problem, basins) if basins else None
        outcome = optimize_design(local, analyzer, poses, quiet=True, max_iter=max_iter, stop_when=stop)
        ipopt_s = float(outcome.solution.wall_s)
        _fill(rec, problem, outcome)
        if stop is not None and stop.hit is not None:
            rec.stopped = f"stopped: {outcome.solution.stop_reason}"
            rec.basin = list(stop.hit["task"])
    except Exception as exc:  # recorded with its reason, the search goes on
        rec.error = _brief(exc)
        if len(rec.error) < 40:
            rec.error += " | " + traceback.format_exc(limit=2)[-300:]
    rec.wall_s = time.perf_counter() - t0
    rec.timing = _timing(rec.wall_s, setup_s, ipopt_s, epoch)
    if rec.basin is None and budget is not None and budgets.over_budget(rec, budget, file_iter, file_wall):
        rec.stopped = budgets.stopped_text(rec, budget)
    return rec


def _timing(wall_s: float, setup_s, ipopt_s, epoch: float) -> dict:
    """A task's ``timing``; ``epoch_s`` (when it began, time.time()) becomes ``ran_s`` in the engine."""
    out = {"setup_s": None if setup_s is None else round(setup_s, 4), "ipopt_s": None, "rest_s": None}
    if setup_s is not None and ipopt_s is not None:
        out["ipopt_s"] = round(ipopt_s, 4)
        out["rest_s"] = round(max(wall_s - setup_s - ipopt_s, 0.0), 4)
    out["epoch_s"] = epoch
    return out


def skipped_record(problem, start: int, design, mode: dict, reason: Optional[str], near) -> TaskRecord:
    """The record of a task that did not run (search/mlsl.py): its start, its reason."""
    return TaskRecord(
        start=int(start),
        mode=int(mode["mode"]),
        start_design=_named(problem, design),
        start_platform_point=mode.get("platform_point"),
        merit=mode.get("merit"),
        skipped=reason,
        near=list(near),
    )


def _method(stats) -> str:
    """How the modes were looked for, for a start that has none."""
    if stats.get("method") in ("homotopy", "polynomial"):
        return f"{stats['method']}: {stats.get('real', 0)} real of {stats.get('complex', 0)} complex solutions"
    return f"multi-start: {stats.get('starts', '?')} starts, seed {stats.get('seed', '?')}"
