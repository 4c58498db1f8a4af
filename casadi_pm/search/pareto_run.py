"""The runs of a two-objective Pareto front (epsilon constraint, :mod:`casadi_pm.design.pareto`):
the two anchors, then the interior points in chunks, each chunk warm-started point after
point along the front; in this process, or on Dask through the search's engine
(:func:`.engine.start_cluster`, the same LocalCluster or ``--scheduler`` cluster, its watch
of a stalled or lost scheduler).

Points are numbered along the front from anchor 1 (objective 1 alone: its least value, the
largest objective 2, eps_max) to anchor 2 (objective 2 alone, eps_min); point k (1 <= k <=
n - 2) minimises objective 1 subject to max |objective-2 entries| <= eps_k, the eps_k evenly
from eps_max down to eps_min (``method="nbi"``: <= a_k + c objective 1, normal boundary
intersection's point of b1 = 1 - k / (n - 1) on the anchors' utopia line, :mod:`casadi_pm.design.nbi`).
Locally the interior points run from anchor 1 down, each
from the previous converged point's design and configurations; on W > 1 workers they are
cut into W contiguous chunks, those in the upper half of the front started from anchor 1
and run downward, the others from anchor 2 and run upward (so a chunk's first point is
warm-started from the anchor on its side).  A point that fails is recorded with its status
and error and the next one starts from the last converged point: nothing is dropped.

Every task is a plain function of picklable arguments carrying the parsed problem; each
worker builds (or loads from the compile cache) one Analyzer per problem
(:func:`.tasks.analyzer_for`).
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import numpy as np

from ..design import nbi
from ..design import pareto as front
from ..errors import PMError
from ..results.types import Record
from .pareto_checks import point_checks, worst_violation
from .tasks import OK_STATUSES, _where, analyzer_for

ANCHOR_1, ANCHOR_2, ANCHOR_3, INTERIOR, NBI = "anchor 1", "anchor 2", "anchor 3", "eps", "nbi"
ANCHORS = (ANCHOR_1, ANCHOR_2, ANCHOR_3)  # anchor k minimises kind k alone
METHODS = ("epsilon", "nbi")  # --pareto-method


@dataclass(repr=False)
class ParetoPoint(Record):
    """One point of the front: what was solved, how it went, and both objectives recomputed
    in NumPy at every pose of the final design."""

    index: int  # 0: anchor 1 ... n - 1: anchor 2
    role: str  # "anchor 1" | "anchor 2" | "eps" | "nbi"
    # the bound on objective 2 (None for the anchors); NBI: max |e2| <= eps + slope * objective 1
    eps: Optional[float]
    warm_start: str  # where it started: "initial design" or "point k"
    slope: float = 0.0  # NBI: D2 / D1 (design/nbi.py); 0 for the epsilon constraint
    beta: Optional[List[float]] = None  # NBI: beta of the point's foot F* + Phi beta on the utopia line (plane)
    # three objectives: the bound on objective 3, max |e3| <= eps_3 + slope_3 * objective 1
    eps_3: Optional[float] = None
    slope_3: float = 0.0
    nbi_t: Optional[float] = None  # NBI: t along the quasi-normal at the solution (max t solved)
    # NBI: max_k |Phi beta + t n - (F - F*)|_k / |n_k| at the solution (0: on the quasi-normal; > 0: a bound is slack)
    normal_residual: Optional[float] = None
    status: Optional[str] = None
    success: bool = False  # IPOPT succeeded and the final design was re-analysed at every pose
    iterations: Optional[int] = None
    kkt_stationarity: Optional[float] = None  # of the NLP solved (dimensionless when scaled)
    max_violation: Optional[float] = None  # largest constraint violation of the NLP's last iterate
    design: Optional[Dict[str, float]] = None
    objectives: Optional[Dict[str, float]] = None  # kind -> max over every pose (NaN-free, or None)
    # every constraint re-checked at the final design by the report's independent checks
    # (search/pareto_checks.py: strokes, joint limits, the interference rule, cones, clearance,
    # max_deflection, max_leg_force static and dynamic, min_frequency): their messages, empty when feasible
    violations: Optional[List[str]] = None
    worst_violation: Optional[str] = None  # the one farthest beyond its limit (relative), named
    first_frequency_hz: Optional[float] = None  # min over the poses (stiffness and payload given)
    worst_leg_force: Optional[float] = None  # N, largest |static leg force| over poses and legs
    worst_dynamic_leg_force: Optional[float] = None  # N, along a timed trajectory
    worst_deflection: Optional[float] = None  # the file's length unit, largest |dX|, |dY|, |dZ| of P
    bound_met: Optional[bool] = None  # objective 2 <= eps (1e-6 relative) for an interior point
    dominated: bool = False
    knee: bool = False
    non_convex: bool = False  # above the chord of its neighbours (normalised objectives)
    wall_s: float = 0.0
    worker: Optional[str] = None
    error: Optional[str] = None


@dataclass
class Job:
    index: int
    role: str
    eps: Optional[float]
    slope: float = 0.0
    beta: Optional[tuple] = None
    utopia: Optional[tuple] = None  # NBI: (F*, Phi) of design/nbi.Utopia
    eps_3: Optional[float] = None  # three objectives: the bound on objective 3 (with slope_3)
    slope_3: float = 0.0


@dataclass
class PointRun:
    """A finished point and the start of the next point of its chain: the last converged
    point's design and configurations (``origin`` names it)."""

    point: ParetoPoint
    tracked: Optional[list]  # its final configurations (None when it failed)
    next_design: Optional[list]
    next_tracked: Optional[list]
    origin: str


def _tracked(problem, poses):
    confs = [pa.configuration for pa in poses]
    if problem.platform_poses:
        return [(np.asarray(c.theta, float), np.asarray(c.q, float)) for c in confs]
    return [np.asarray(c.theta, float) for c in confs]


def _clipped(problem, design) -> dict:
    return {d.name: min(max(float(v), d.lower), d.upper) for d, v in zip(problem.design, design)}


def point_problem(problem, kinds, job: Job, design=None):
    """The problem a job solves: objective 1 (anchor 2: objective 2) minimised, an interior
    point's bound on objective 2, from ``design`` (None: the file's initial design)."""
    kind = kinds[ANCHORS.index(job.role)] if job.role in ANCHORS else kinds[0]
    out = front.with_kind(problem, kind)
    if design is not None:
        out = out.with_design(_clipped(problem, design))
    if job.eps is None:
        return out
    out = front.bounded(out, kinds[1], job.eps, job.slope)
    return out if job.eps_3 is None else front.bounded(out, kinds[2], job.eps_3, job.slope_3)


def solve_point(problem, kinds, job: Job, start_design=None, start_tracked=None, max_iter=None, keep=False):
    """One point: (its record, its final configurations or None, the outcome if ``keep``)."""
    from ..design.optimize import optimize_design

    t0 = time.perf_counter()
    rec = ParetoPoint(job.index, job.role, job.eps, "initial design" if start_design is None else "", worker=_where())
    rec.slope, rec.beta = job.slope, None if job.beta is None else [float(b) for b in job.beta]
    rec.eps_3, rec.slope_3 = job.eps_3, job.slope_3
    outcome = None
    try:
        base = front.with_kind(problem, kinds[0])
        analyzer = analyzer_for(base)  # one per worker and problem, whatever the point
        prob = point_problem(problem, kinds, job, start_design)
        p = np.asarray(prob.design_initial, float)
        poses = (
            analyzer.analyze_design(p) if start_tracked is None else analyzer.analyze_design(p, tracked=start_tracked)
        )
        outcome = optimize_design(prob, analyzer, poses, quiet=True, max_iter=max_iter)
        sol = outcome.solution
        if sol.status == "User_Requested_Stop" and sol.stop_reason is None:  # Ctrl-C inside IPOPT: stop the front
            raise KeyboardInterrupt(f"during the IPOPT solve of point {job.index}")
        rec.status, rec.iterations = sol.status, int(sol.iterations)
        rec.kkt_stationarity, rec.max_violation = float(sol.kkt_stationarity), float(sol.max_violation)
        rec.design = {n: float(v) for n, v in zip(problem.design_names, outcome.design)}
        tracked = None
        if outcome.final_poses is not None:
            values = front.front_values(prob, analyzer.kin, outcome.final_poses, outcome.design, kinds)
            rec.objectives = dict(zip(kinds, values))
            checks = point_checks(prob, analyzer.kin, outcome.final_poses, sol.design)
            rec.violations = [v.message for v in checks.violations]
            rec.worst_violation = worst_violation(checks.violations)
            rec.first_frequency_hz, rec.worst_leg_force = checks.first_frequency_hz, checks.worst_leg_force
            rec.worst_dynamic_leg_force, rec.worst_deflection = checks.worst_dynamic_leg_force, checks.worst_deflection
            if checks.notes:
                rec.error = "; ".join(checks.notes)
            tracked = _tracked(prob, outcome.final_poses)
            # an NBI bound moves with the NLP's epigraph value s (>= objective 1; = it unless the
            # bounds hold s up), so it is checked at s; an epsilon bound has no slope
            s = max(float(sol.t), values[0]) if job.slope or job.slope_3 else values[0]
            if job.eps is not None:
                limits = [(1, job.eps + job.slope * s)]
                if job.eps_3 is not None:
                    limits.append((2, job.eps_3 + job.slope_3 * s))
                rec.bound_met = all(values[k] <= lim + 1e-6 * abs(lim) + 1e-12 for k, lim in limits)
            if job.utopia is not None and job.beta is not None:
                u = nbi.Utopia(*job.utopia)
                rec.nbi_t = nbi.t_of(u, job.beta, s)
                rec.normal_residual = nbi.normal_residual(u, job.beta, values, s)
        else:
            rec.error = f"the final design could not be analysed: {outcome.final_error}"
        rec.success = bool(sol.success and sol.status in OK_STATUSES and outcome.final_poses is not None)
    except Exception as exc:  # recorded, never raised: the front goes on
        rec.error = f"{type(exc).__name__}: {exc}"[:500]
        if not isinstance(exc, PMError):  # not one of the project's named errors: where it came from
            rec.error += " | " + traceback.format_exc(limit=3)[-300:]
        tracked = None
    rec.wall_s = time.perf_counter() - t0
    return rec, tracked, (outcome if keep else None)


def chained(problem, kinds, job: Job, previous: Optional[PointRun] = None, max_iter=None) -> PointRun:
    """``job`` warm-started from ``previous``'s chain (the last converged point before it; None:
    the file's initial design).  On Dask ``previous`` is the future of the point before, so a
    chunk of the front is a chain of tasks, one progress line each."""
    design = previous.next_design if previous is not None else None
    start = previous.next_tracked if previous is not None else None
    origin = previous.origin if previous is not None else "initial design"
    rec, final, _ = solve_point(problem, kinds, job, design, start, max_iter)
    rec.warm_start = origin
    if rec.success and final is not None:
        return PointRun(rec, final, list(rec.design.values()), final, f"point {job.index}")
    return PointRun(rec, final, design, start, origin)


@dataclass
class FrontRun:
    points: List[ParetoPoint]
    tracked: List[Optional[list]]
    engine: str
    workers: int
    wall_s: float
    notes: List[str] = field(default_factory=list)
    incomplete: Optional[str] = None


def interior_jobs(eps: List[float]) -> List[Job]:
    return [Job(k + 1, INTERIOR, e) for k, e in enumerate(eps)]


def nbi_jobs(u: nbi.Utopia, n_points: int) -> List[Job]:
    """The interior points of normal boundary intersection (design/nbi.py): two objectives b1
    from 1 to 0, three the simplex lattice's points that are not anchors, in its snake order."""
    lattice: List[tuple]
    if len(u.f_star) == 2:
        lattice = [(b1, 1.0 - b1) for b1 in [1.0, *nbi.betas(n_points), 0.0]]
    else:
        lattice = nbi.simplex(n_points)[1]
    anchors = set(nbi.anchor_indices(lattice))
    out = []
    for k, beta in enumerate(lattice):
        if k in anchors:
            continue
        bounds = nbi.line_bounds(u, beta)
        job = Job(k, NBI, bounds[0][0], bounds[0][1], tuple(beta), (u.f_star, u.phi))
        if len(bounds) > 1:
            job.eps_3, job.slope_3 = bounds[1]
        out.append(job)
    return out


def front_size(kinds, n_points: int) -> int:
    """How many points the front has: one for equal kinds, the simplex lattice's for three."""
    if len(set(kinds)) == 1:
        return 1
    return len(nbi.simplex(n_points)[1]) if len(kinds) == 3 else n_points


def chunks(jobs: List[Job], n: int, n_points: int) -> List[tuple]:
    """(jobs in run order, which anchor starts it: 0 or n_points - 1) for ``n`` contiguous chunks."""
    parts = [list(c) for c in np.array_split(np.arange(len(jobs)), max(1, min(n, len(jobs)))) if len(c)]
    out = []
    for part in parts:
        chunk = [jobs[i] for i in part]
        middle = np.mean([j.index for j in chunk])
        if middle <= (n_points - 1) / 2:
            out.append((chunk, 0))
        else:
            out.append((chunk[::-1], n_points - 1))
    return out


def run_front(
    problem,
    kinds,
    n_points,
    workers=None,
    scheduler=None,
    max_iter=None,
    say: Optional[Callable] = None,
    method: str = "epsilon",
) -> FrontRun:
    """Every point of the front (module docstring); ``say`` gets a line per finished point
    (None: at most one a minute on stderr); ``method``: "epsilon" or "nbi" (the interior points'
    subproblems, :mod:`casadi_pm.design.nbi`)."""
    from .engine import capped_workers

    say = say or _throttled()
    t0 = time.perf_counter()
    notes: List[str] = []
    workers = capped_workers(workers, scheduler, notes, say, "pareto")
    dask = scheduler is not None or (workers is not None and int(workers) > 1)
    if not dask:
        return _run_local(problem, kinds, n_points, max_iter, say, t0, notes, method)
    return _run_dask(problem, kinds, n_points, workers, scheduler, max_iter, say, t0, notes, method)


def _throttled() -> Callable[[str], None]:
    """Without ``say`` (``--quiet``): a point's line on stderr at most once per progress interval
    (60 s, CASADI_PM_PROGRESS_INTERVAL), as the search's task lines."""
    from ..notices import notice
    from ..progress import interval_s

    last = [time.monotonic()]

    def say(line: str) -> None:
        now = time.monotonic()
        period = interval_s()
        if period > 0 and now - last[0] >= period:
            last[0] = now
            notice(line)

    return say


def _line(rec: ParetoPoint, kinds, n_points, t0) -> str:
    beta = "" if rec.beta is None else ", ".join(f"{b:.3g}" for b in rec.beta)
    what = rec.role if rec.eps is None else (f"eps {rec.eps:.6g}" if rec.beta is None else f"nbi beta ({beta})")
    if rec.objectives:
        vals = ", ".join(f"{k} {rec.objectives[k]:.6g}" for k in kinds)
    else:
        vals = rec.error or "no values"
    return (
        f"pareto: point {rec.index} (of 0..{n_points - 1}) ({what}): {rec.status or 'failed'}, {rec.iterations} "
        f"iterations, {vals}; {time.perf_counter() - t0:.1f} s elapsed"
    )


def _run_local(problem, kinds, n_points, max_iter, say, t0, notes, method) -> FrontRun:
    n_points = front_size(kinds, n_points)
    runs: Dict[int, PointRun] = {}
    for job in _end_jobs(kinds, n_points):
        runs[job.index] = chained(problem, kinds, job, None, max_iter)
        say(_line(runs[job.index].point, kinds, n_points, t0))
    if n_points > 2:
        previous = runs[0]
        for job in _interior(runs, kinds, n_points, notes, method):
            previous = runs[job.index] = chained(problem, kinds, job, previous, max_iter)
            say(_line(previous.point, kinds, n_points, t0))
    return _front(runs, "in-process (no Dask)", 1, t0, notes, None)


def _end_jobs(kinds, n_points) -> List[Job]:
    """The anchors: two at the ends; three at the simplex lattice's corners (:func:`.nbi.simplex`)."""
    if n_points == 1:
        return [Job(0, ANCHOR_1, None)]
    if len(kinds) == 3:
        return [Job(i, role, None) for i, role in zip(nbi.anchor_indices(nbi.simplex(n_points)[1]), ANCHORS)]
    return [Job(0, ANCHOR_1, None), Job(n_points - 1, ANCHOR_2, None)]


def _interior(runs, kinds, n_points, notes, method="epsilon") -> List[Job]:
    """The interior points' jobs from the anchors' objectives (epsilon: eps evenly in objective 2;
    nbi: b1 evenly along the utopia line); none when an anchor failed or, for NBI, when the
    anchors do not trade (said in the notes)."""
    ends = [runs[j.index].point for j in _end_jobs(kinds, n_points)]
    if not all(a.success and a.objectives for a in ends):
        notes.append(
            "an anchor failed: the interior points were not solved ("
            + ("no utopia line to spread them on" if method == "nbi" else "no range for eps")
            + ")"
        )
        return []
    a1, a2 = ends[0], ends[-1]
    if method == "nbi":
        u = nbi.utopia(*([a.objectives[k] for k in kinds] for a in ends))
        if nbi.degenerate(u):
            notes.append(
                "normal boundary intersection: the anchors do not trade (quasi-normal "
                + ", ".join(f"{v:.3g}" for v in u.normal)
                + ": a component not below 0): no utopia line, the interior points were not solved"
            )
            return []
        return nbi_jobs(u, n_points)
    high, low = a1.objectives[kinds[1]], a2.objectives[kinds[1]]
    return interior_jobs(front.epsilons(min(low, high), max(low, high), n_points))


def _front(runs, engine, workers, t0, notes, incomplete) -> FrontRun:
    order = sorted(runs)
    return FrontRun(
        [runs[k].point for k in order],
        [runs[k].tracked for k in order],
        engine,
        workers,
        time.perf_counter() - t0,
        notes,
        incomplete,
    )


def _run_dask(problem, kinds, n_points, workers, scheduler, max_iter, say, t0, notes, method) -> FrontRun:
    from .engine import _dask_tracebacks_dropped, _result, _Watch, close_cluster, start_cluster

    n_points = front_size(kinds, n_points)
    runs: Dict[int, PointRun] = {}
    cluster = client = None
    incomplete = None
    interrupted = False
    engine, n_workers = "Dask", 0
    try:
        cluster, client, engine = start_cluster(workers, scheduler, "the Pareto front")
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        watch = _Watch(client, say)

        def submit(job, previous):
            return client.submit(chained, problem, kinds, job, previous, max_iter, pure=False, retries=3)

        with _dask_tracebacks_dropped():
            futs = [submit(job, None) for job in _end_jobs(kinds, n_points)]
            incomplete = _collect(futs, runs, kinds, n_points, t0, say, watch, _result)
            jobs = _interior(runs, kinds, n_points, notes, method) if incomplete is None and n_points > 2 else []
            futs = []
            for chunk, anchor in chunks(jobs, n_workers, n_points):
                previous = runs[anchor]
                for job in chunk:  # a chain of tasks: each point's argument is the future of the one before
                    previous = submit(job, previous)
                    futs.append(previous)
            if futs:
                incomplete = _collect(futs, runs, kinds, n_points, t0, say, watch, _result)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        lost = incomplete is not None or (client is not None and client.status != "running")
        close_cluster(client, cluster, interrupted or lost)
    return _front(runs, engine, n_workers, t0, notes, incomplete)


def _collect(futs, runs, kinds, n_points, t0, say, watch, result_of) -> Optional[str]:
    """Wait for the point tasks ``futs`` (in completion order, a line each) into ``runs``;
    None, or why the engine stopped (a lost scheduler, a task Dask gave up on).  Polled as the
    search's engine does, so a stalled or lost scheduler is reported by its watch, not waited on."""
    from distributed import as_completed

    from .engine import POLL_S, _Stopped

    pending, left = as_completed(futs), len(futs)
    while left:
        batch = pending.next_batch(block=False)
        if not batch:
            reason = watch.idle(left)
            if reason is not None:
                return reason
            time.sleep(POLL_S)
            continue
        for fut in batch:
            left -= 1
            try:
                value = result_of(fut, watch, left + 1)
            except Exception as exc:  # Dask gave up on it (its workers kept dying) or lost it
                return f"Dask gave up on a point of the front: {type(exc).__name__}: {str(exc)[:300]}"
            if isinstance(value, _Stopped):
                return value.reason
            watch.progressed()
            runs[value.point.index] = value
            say(_line(value.point, kinds, n_points, t0))
            fut.release()
    return None
