"""The basin stop of a search task (multi-level single linkage style).

A task whose IPOPT iterate comes close to an optimum already found, feasible and with its
objective, is heading for that optimum: it is stopped there and counted for it instead of
being polished to the tolerance a second time (on the H-811-class problem 15 of 16 tasks
reach the same optimum).  "Close" is wider than the search's distinctness rule
(:data:`.aggregate.DESIGN_TOL`, 1e-3 of each design range), since its purpose is to
save the iterations of the final approach: every design variable within
:data:`BASIN_DESIGN_TOL` of its range, the epigraph objective within
:data:`BASIN_OBJECTIVE_RTOL` (relative), the constraint violation at most
:data:`BASIN_VIOLATION`, for :data:`BASIN_ITERATIONS` consecutive iterations.  The risk MLSL
accepts is said in the record: a distinct optimum closer than that radius to a known one
is not found from this start.  In an exchange solve the objective of a round is the
subset's (a lower bound), so the test is only met where the subset already holds the
active poses.
"""

from __future__ import annotations

from typing import List, Optional

import numpy as np

BASIN_DESIGN_TOL = 1e-2
BASIN_OBJECTIVE_RTOL = 1e-2
BASIN_VIOLATION = 1e-6
BASIN_ITERATIONS = 2
MAX_BASINS = 32  # the best optima passed to a task (its predicate runs at every iteration)


def basins_from(tasks) -> List[dict]:
    """The known optima of the finished ``tasks`` as the tasks are given them: one per
    converged design (the best first), ``{"design": {name: value}, "objective", "task"}``."""
    ok = sorted(
        (t for t in tasks if t.success and not t.way_in and t.objective is not None and t.final_design),
        key=lambda t: t.objective,
    )
    return [{"design": dict(t.final_design), "objective": float(t.objective), "task": [t.start, t.mode]} for t in ok][
        :MAX_BASINS
    ]


class BasinStop:
    """``stop_when(design, t, violation)`` for :func:`casadi_pm.design.optimize.optimize_design`:
    a reason once the iterate has stayed in a known optimum's basin long enough, else None."""

    def __init__(self, problem, basins: List[dict]):
        names = [d.name for d in problem.design]
        self.lo = np.array([d.lower for d in problem.design], float)
        width = np.array([d.upper - d.lower for d in problem.design], float)
        self.width = np.where(np.isfinite(width) & (width > 0), width, 1.0)
        self.basins = [(np.array([b["design"][n] for n in names], float), b) for b in basins]
        self.run = 0
        self.last: Optional[int] = None
        self.hit: Optional[dict] = None

    def __call__(self, design, t, violation) -> Optional[str]:
        design = np.asarray(design, float)
        inside = None
        if violation <= BASIN_VIOLATION:
            for k, (x, b) in enumerate(self.basins):
                near = np.max(np.abs(design - x) / self.width) <= BASIN_DESIGN_TOL
                if near and abs(t - b["objective"]) <= BASIN_OBJECTIVE_RTOL * abs(b["objective"]):
                    inside = k
                    break
        self.run = self.run + 1 if inside is not None and inside == self.last else int(inside is not None)
        self.last = inside
        if inside is None or self.run < BASIN_ITERATIONS:
            return None
        self.hit = self.basins[inside][1]
        return (
            f"in the basin of the optimum of task {tuple(self.hit['task'])} (objective {self.hit['objective']:.7g}): "
            f"design within {BASIN_DESIGN_TOL:g} of each range, objective within {BASIN_OBJECTIVE_RTOL:g}, "
            f"feasible, for {BASIN_ITERATIONS} iterations; counted for it (a distinct optimum that close "
            "would not be found from this start)"
        )
