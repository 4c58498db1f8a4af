"""The per-task budget of a global search (issue 21): the losers of a multi-start search
are the tasks that run much longer than the ones that converge (an H-811 hexapod: 11 of
16 starts reached one optimum in about 10 s each, 5 spent 133-235 s on the iteration
limit).  Once :data:`MIN_CONVERGED` tasks have converged, each task submitted later gets
IPOPT limits from the median converged task: ``max_wall_time`` :data:`FACTOR` (3) times
its wall time, ``max_iter`` :data:`ITERATION_FACTOR` (10) times its iterations, a guard
only, as iteration counts spread wider (never above the file's own limits, nor below
:data:`MIN_WALL_S` / :data:`MIN_ITERATIONS`).  The limits are IPOPT options of the
task's solve, known when the task is submitted (the engine keeps at most one task per
worker in flight, so later tasks see the budget of the ones finished before them); the
tasks that run before the budget exists are not limited.  Where the design NLP is solved
by exchange rounds (many poses), the limits hold for each round's IPOPT call.

A task IPOPT stopped at the budget's limit is recorded as stopped over budget
(``TaskRecord.stopped``).  When its stopped iterate's objective is within
:data:`NEAR_BEST_RTOL` of the best converged objective (or better), it is not given up:
the engine runs it again without a budget (``TaskRecord.budget`` then says so), so the
budget never stops a task that is heading for the best optimum."""

from __future__ import annotations

import statistics
from typing import List, Optional

FACTOR = 3.0  # a task may run this many times the median converged task's wall time
# ... and this many times its iterations: they spread wider than the wall time (H-811, 8 starts,
# all converged to one optimum: 17 to 120 iterations, 5.8 to 17.9 s), so the wall time decides
ITERATION_FACTOR = 10.0
MIN_CONVERGED = 3  # converged tasks needed before there is a budget
MIN_WALL_S = 2.0  # the wall-time limit is never below this (jitter of a shared machine)
MIN_ITERATIONS = 50  # the iteration limit is never below this
NEAR_BEST_RTOL = 0.1  # a stopped iterate this close to the best objective (relative) is run again
LIMIT_STATUSES = ("Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded")


def budget_from(tasks, file_max_iter: int, file_max_wall_s: Optional[float]) -> Optional[dict]:
    """The budget of a task submitted now, from the finished ``tasks``; None while fewer than
    MIN_CONVERGED have converged.  Keys: ``wall_s``, ``iterations`` (IPOPT's limits for
    the task), ``median_wall_s``, ``median_iterations``, ``converged`` (tasks it is from)."""
    ok = [t for t in tasks if t.success and not t.way_in and t.iterations is not None]
    if len(ok) < MIN_CONVERGED:
        return None
    med_wall = float(statistics.median(t.wall_s for t in ok))
    med_it = float(statistics.median(t.iterations for t in ok))
    wall = max(MIN_WALL_S, FACTOR * med_wall)
    iterations = max(MIN_ITERATIONS, int(round(ITERATION_FACTOR * med_it)))
    if file_max_wall_s:
        wall = min(wall, float(file_max_wall_s))
    iterations = min(iterations, int(file_max_iter))
    return {
        "wall_s": round(wall, 3),
        "iterations": iterations,
        "median_wall_s": round(med_wall, 3),
        "median_iterations": med_it,
        "converged": len(ok),
    }


def stopped_text(rec, budget: dict) -> str:
    """The record's words for a task IPOPT stopped at the budget's limit."""
    if rec.status == "Maximum_WallTime_Exceeded":
        what = f"{FACTOR:g}x the median converged wall time {budget['median_wall_s']:.3g} s"
    else:
        what = f"{ITERATION_FACTOR:g}x the median converged iterations {budget['median_iterations']:g}"
    return (
        f"stopped: over budget ({rec.wall_s:.1f} s, {rec.iterations} it; IPOPT's limit was "
        f"{what}, of {budget['converged']} converged tasks)"
    )


def over_budget(rec, budget: Optional[dict], file_max_iter: int, file_max_wall_s: Optional[float]) -> bool:
    """Whether IPOPT stopped ``rec`` at a limit of the budget (not at the file's own)."""
    if budget is None or rec.status not in LIMIT_STATUSES:
        return False
    if rec.status == "Maximum_Iterations_Exceeded":
        return budget["iterations"] < int(file_max_iter)
    return not file_max_wall_s or budget["wall_s"] < float(file_max_wall_s)


def near_best(rec, tasks: List) -> bool:
    """A stopped task whose iterate is within NEAR_BEST_RTOL of the best converged objective
    (or below it): it may be heading for the best optimum, so it is run again unlimited."""
    best = [t.objective for t in tasks if t.success and not t.way_in and t.objective is not None]
    if rec.objective is None or not best or getattr(rec, "basin", None) is not None:  # basin stops stay stopped
        return False
    b = min(best)
    return rec.objective <= b + NEAR_BEST_RTOL * max(abs(b), 1e-12)


def describe() -> str:
    """The rule in words, for search.md and result.json."""
    return (
        f"once {MIN_CONVERGED} tasks have converged, each task submitted later runs IPOPT with "
        f"max_wall_time {FACTOR:g}x and max_iter {ITERATION_FACTOR:g}x the median converged task's "
        f"(at least {MIN_WALL_S:g} s and {MIN_ITERATIONS} it, at most the file's limits; each exchange "
        f"round's IPOPT call); a task stopped there is recorded as stopped over budget, or run again "
        f"without budget when its iterate is within {NEAR_BEST_RTOL:g} (relative) of the best objective"
    )
