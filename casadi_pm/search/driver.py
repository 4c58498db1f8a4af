"""The global design search end to end: start designs, tasks on the engine, aggregation,
then the best task's solve re-run in this process (same start design, same mode, same
IPOPT options: the same iterates) to give the run's final design the full analysis of a
usual optimisation Result, with ``result.search`` set.  Writing is the API's business
(:func:`casadi_pm.api.search`: the usual outputs, plus ``search.md`` and ``search.png``
from :func:`write_search_files`, all one output set); this layer sits below the API and
never imports it."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import KinematicsError, ProblemError
from . import aggregate
from . import budget as budgets
from .engine import run_tasks
from .starts import design_starts
from .tail import TailRerun
from .tasks import analyzer_for, initial_poses


def settings(problem, starts=None, seed=None, modes_per_start=None, workers=None, mlsl=None):
    """The search settings: arguments first, then the problem's ``search:`` section, then
    defaults; every value checked here, before any start design is made, with the caps of
    the problem file (``search.starts`` at most :data:`~.spec.sections.MAX_SEARCH_STARTS`)."""
    from ..spec.schema import Search
    from ..spec.sections import MAX_SEARCH_STARTS

    base = problem.search or Search()
    out = {
        "starts": base.starts if starts is None else starts,
        "seed": base.seed if seed is None else seed,
        "modes_per_start": base.modes_per_start if modes_per_start is None else modes_per_start,
        "workers": base.workers if workers is None else workers,
    }
    for key in ("starts", "seed", "modes_per_start", "workers"):
        v = out[key]
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < (0 if key == "seed" else 1):
            raise ProblemError(
                f"search.{key}",
                f"expected a {'non-negative' if key == 'seed' else 'positive'} integer, found {v!r:.60}",
            )
        out[key] = int(v)
    if out["starts"] is not None and out["starts"] > MAX_SEARCH_STARTS:
        raise ProblemError("search.starts", f"expected at most {MAX_SEARCH_STARTS} starts, found {out['starts']}")
    out["mlsl"] = base.mlsl if mlsl is None else mlsl
    if not isinstance(out["mlsl"], bool):
        raise ProblemError("search.mlsl", f"expected true or false, found {out['mlsl']!r:.60}")
    return out


def run_search(
    problem,
    starts=None,
    seed=None,
    modes_per_start=None,
    workers=None,
    scheduler=None,
    max_iter=None,
    progress=None,
    way_in=False,
    mlsl=None,
    tail=None,
    shared=None,
):
    """(SearchSummary, the best task or None): every task, the optima; nothing written.
    ``way_in``: try the NLP from the least-squares configuration of each start without
    assembly (recorded in ``summary.way_in``, kept out of the optima).  ``mlsl``: the
    order and skip rule of :mod:`.mlsl` (None: the problem's ``search.mlsl``, default on).
    ``tail``: a :class:`.tail.TailRerun` the engine may start during its last tasks.
    ``shared``: a running :class:`.cluster.Engine` the tasks run on (left open)."""
    if not problem.design:
        raise ProblemError(
            "design", "no design variables: there is nothing to search; declare at least one under design"
        )
    cfg = settings(problem, starts, seed, modes_per_start, workers, mlsl)
    designs = design_starts(problem, cfg["starts"], cfg["seed"])
    run = run_tasks(
        problem,
        designs,
        cfg["modes_per_start"],
        cfg["workers"],
        scheduler,
        max_iter,
        progress,
        way_in,
        cfg["mlsl"],
        tail,
        shared,
    )
    tasks = [t for t in run.tasks if not t.way_in]
    ways = [t for t in run.tasks if t.way_in]
    optima = aggregate.cluster_optima(problem, tasks)
    records = aggregate.start_records(run.plans, tasks, run.skipped)
    best = None
    if optima:
        start, mode = optima[0].best_task
        best = next(t for t in tasks if (t.start, t.mode) == (start, mode))
    summary = aggregate.SearchSummary(
        starts=cfg["starts"],
        seed=cfg["seed"],
        modes_per_start=cfg["modes_per_start"],
        engine=run.engine,
        workers=run.workers,
        tasks_run=len(tasks),
        tasks_succeeded=sum(t.success for t in tasks),
        tasks_failed=sum(not t.success and t.basin is None for t in tasks),
        starts_without_assembly=sum(1 for r in records if r.tasks == 0 and r.skipped == 0),
        design_tol=aggregate.DESIGN_TOL,
        objective_tol=aggregate.OBJECTIVE_TOL,
        optima=optima,
        final="none: no task converged"
        if best is None
        else f"the best task's solve (start {best.start}, mode {best.mode}) re-run in this process",
        wall_s=run.wall_s,
        tasks_per_second=len(run.tasks) / run.wall_s if run.wall_s > 0 else 0.0,
        start_records=records,
        tasks=tasks,
        notes=list(run.notes),
        way_in=ways if way_in else None,
        incomplete=run.incomplete,
        tasks_stopped=sum(t.stopped is not None and t.basin is None for t in tasks),
        tasks_in_basins=sum(t.basin is not None for t in tasks),
        budget=budgets.describe(),
        timing=dict(run.timing),
        tasks_skipped=len(run.skipped),
        skipped=list(run.skipped),
        mlsl=run.mlsl,
    )
    return summary, best


def final_result(problem, best, quiet=True, max_iter=None):
    """Re-run the best task's solve here with the full analysis: the typed Result."""
    from ..design.optimize import optimize_design
    from ..numeric.analysis import PoseAnalysis
    from ..results import build

    t0 = time.perf_counter()
    analyzer = analyzer_for(problem)
    names = [d.name for d in problem.design]
    p = np.array([best.start_design[n] for n in names], float)
    local = problem.with_design(list(p))
    theta = None
    if not problem.platform_poses:
        a, kin = problem.assembly, analyzer.kin
        q0 = np.asarray(problem.poses[0].q, float)
        modes, stats = analyzer.enumerate_modes(q0, p, seed=a.seed)
        point = np.asarray(best.start_platform_point, float)
        dist = [float(np.linalg.norm(kin.pose(c.theta, c.q, p)[0] - point)) for c in modes]
        if not modes or min(dist) > 1e-6:
            raise KinematicsError(
                f"the best task's mode (platform point {point.tolist()}) is not found again at its start design"
            )
        sel = int(np.argmin(dist))
        theta = modes[sel].theta
    poses = initial_poses(local, analyzer, p, theta)
    if not problem.platform_poses:
        poses[0] = PoseAnalysis(poses[0].q, modes, sel, stats)  # every mode of the start, the task's selected
    outcome = optimize_design(local, analyzer, poses, quiet=quiet, max_iter=max_iter)
    return build.optimization_result(local, analyzer, poses, outcome, time.perf_counter() - t0)


def search(
    problem,
    starts=None,
    seed=None,
    modes_per_start=None,
    workers=None,
    scheduler=None,
    quiet=True,
    max_iter=None,
    progress=None,
    way_in=False,
    mlsl=None,
    shared=None,
):
    """Global search; the Result of the best task's re-run with ``result.search`` set.
    Without any converged task, the Result of the file's initial design analysis carries the
    search section.  Nothing is written (:func:`casadi_pm.api.search` writes the outputs)."""
    tail = TailRerun(lambda task: final_result(problem, task, quiet=quiet, max_iter=max_iter))
    summary, best = run_search(
        problem, starts, seed, modes_per_start, workers, scheduler, max_iter, progress, way_in, mlsl, tail, shared
    )
    if best is None:
        from ..numeric.analysis import Analyzer
        from ..results import build

        analyzer = Analyzer(problem)
        p = np.asarray(problem.design_initial, float)
        result = build.analysis_result(problem, analyzer, analyzer.analyze_design(p, singular="record"), p)
    else:
        t0 = time.perf_counter()
        best_optimum = summary.optima[0]
        converged = [m for m in best_optimum.members if m not in best_optimum.in_basin]
        result = tail.result_for(converged)  # started during the last tasks, if that task is of the best optimum
        if result is not None:
            best = next(t for t in summary.tasks if (t.start, t.mode) == tail.key)
            summary.final = _tail_final(best, best_optimum)
            waited = round(time.perf_counter() - t0, 3)
            summary.timing = {**(summary.timing or {}), "final_rerun_s": round(tail.wall_s or 0.0, 3)}
            summary.timing["final_rerun_waited_s"] = waited  # after the engine's end: the rest overlapped its tasks
        else:
            result = final_result(problem, best, quiet=quiet, max_iter=max_iter)
            summary.timing = {**(summary.timing or {}), "final_rerun_s": round(time.perf_counter() - t0, 3)}
        if result.objective.final is not None and abs(result.objective.final - best.objective) > 1e-8 * max(
            1.0, abs(best.objective)
        ):
            summary.notes.append(
                f"the re-run's objective {result.objective.final:.10g} differs from the best "
                f"task's {best.objective:.10g}"
            )
    result.search = summary
    return result


def _tail_final(task, optimum) -> str:
    """summary.final for the re-run started during the search's tail (search/tail.py)."""
    text = f"the best task's solve (start {task.start}, mode {task.mode}) re-run in this process"
    if [task.start, task.mode] != list(optimum.best_task):
        text = (
            f"the solve of task (start {task.start}, mode {task.mode}) of the best optimum (objective "
            f"{task.objective:.10g}, within the distinctness rule of its best member {tuple(optimum.best_task)}'s "
            f"{optimum.objective:.10g}) re-run in this process"
        )
    return text + ", started while the search's last tasks ran"


def write_search_files(result, problem, outdir: Path, plots=True) -> list:
    """search.md and (with ``plots``) search.png into ``outdir`` (the staging folder of the
    run's output set, :func:`casadi_pm.api.write_outputs`, so they are listed as ours and
    replaced or removed with the rest); their names."""
    from ..atomic import write_atomic

    write_atomic(outdir / "search.md", aggregate.render_markdown(result.search, problem.name))
    names = ["search.md"]
    if plots:
        title = f"{problem.name}: global search"
        aggregate.plot_search(outdir / "search.png", result.search, problem, title)  # atomic (results/plots.save_png)
        names.append("search.png")
    return names


__all__ = ["final_result", "run_search", "search", "settings", "write_search_files"]
