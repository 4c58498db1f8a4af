"""Which start's local search runs, and in what order: multi-level single linkage (MLSL;
Rinnooy Kan and Timmer, Math. Programming 39, 1987) on the search's start designs.

Every (start, mode) task has a merit, known once its start is planned (:func:`start_merit`:
the largest constraint violation at the start, relative as the exchange solve measures it,
then the objective over every pose); the tasks are submitted best merit first.  A task is
skipped when a task of the same mode index with a better merit, whose start lies within
the critical distance

    r_N = pi^(-1/2) (Gamma(1 + n/2) sigma ln N / N)^(1/n)

of its own (Euclidean, in the design box scaled to the unit cube; n free design variables,
N starts, sigma :data:`SIGMA`), ran and converged (to an optimum, or into a known
optimum's basin): the local search from the better start already covered that
neighbourhood.  This is the conservative form of MLSL's rule (the classic rule skips near
any better sample, run or not): a better start that was itself skipped, failed or stopped
over budget does not skip anyone.  A task waits while a better start within r_N has not
finished, so whether a task runs depends on the outcomes of better starts alone, never on
the number of workers or their timing.  r_N shrinks as the starts grow (16 starts in 3
variables: 0.549; 200: 0.271), so a larger search covers the box more finely.

The risk taken, as MLSL's: a distinct optimum whose basin holds only skipped starts is not
found.  Every skipped task is recorded with the better start and the distance
(``search.skipped``, ``search.md``); ``search.mlsl: false`` (``--no-mlsl``) runs every start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

SIGMA = 4.0  # Rinnooy Kan and Timmer: sigma > 4 keeps the expected number of local searches finite
VIOLATION_TOL = 1e-7  # a start's relative violation below this counts as feasible (exchange.VIOLATION_RTOL)

Key = Tuple[int, int]  # (start, mode)


def critical_distance(n_dims: int, n_starts: int, sigma: float = SIGMA) -> float:
    """MLSL's r_N in the unit cube of ``n_dims`` free design variables (0 for one start)."""
    if n_dims < 1 or n_starts < 2:
        return 0.0
    inner = math.gamma(1 + n_dims / 2) * sigma * math.log(n_starts) / n_starts
    return inner ** (1.0 / n_dims) / math.sqrt(math.pi)


def unit_box(problem):
    """(lower, width, free): the design box's scaling to the unit cube; ``free`` marks the
    variables with a finite positive range (the others do not count as dimensions)."""
    lo = np.array([d.lower for d in problem.design], float)
    width = np.array([d.upper - d.lower for d in problem.design], float)
    free = np.isfinite(width) & (width > 0)
    return lo, np.where(free, width, 1.0), free


def start_merit(problem, analyzer, design, poses) -> dict:
    """``{"violation", "objective"}`` of a start from its analysed poses: the largest relative
    violation of any constraint kind (0 when feasible; :func:`~casadi_pm.design.exchange.
    constraint_margins`) and the largest objective entry over every pose."""
    from ..design.exchange import constraint_margins, pose_maxima

    block = _MeritBlock(problem)
    p = np.asarray(design, float)
    objective = float(np.max(pose_maxima(problem, analyzer, block, p, poses)))
    slacks = [float(np.min(s)) for s in constraint_margins(problem, analyzer, poses, p).values() if len(s)]
    worst = -min(slacks, default=0.0)
    return {"violation": worst if worst > VIOLATION_TOL else 0.0, "objective": objective}


class _MeritBlock:
    """What :func:`~casadi_pm.design.exchange.pose_maxima` reads of a pose block: the robust rows."""

    def __init__(self, problem):
        from ..design.robust import RobustRows

        self.robust = RobustRows(problem) if problem.objective.kind == "robust" else None


def merit_key(merit: Optional[dict]) -> Tuple[float, float]:
    """Smaller is better: feasible before infeasible (the smaller violation first), then the
    smaller objective; a start whose merit is unknown goes last."""
    if not merit or not all(math.isfinite(merit.get(k, math.nan)) for k in ("violation", "objective")):
        return (math.inf, math.inf)
    return (float(merit["violation"]), float(merit["objective"]))


@dataclass
class Decision:
    action: str  # "run", "skip" or "wait"
    reason: Optional[str] = None  # for "skip": the record's words
    near: Optional[Key] = None  # for "skip": the better start that converged


class Schedule:
    """The tasks in submission order and the rule (module docstring).  :meth:`add` gives the
    candidates ``(start, mode, design vector, merit)``: with the rule, every task at once
    (the order needs every merit); with ``enabled`` False, as the starts are planned (the
    tasks run in the order they are added, none skipped)."""

    def __init__(self, problem, n_starts: int, enabled: bool = True, sigma: float = SIGMA):
        self.lo, self.width, self.free = unit_box(problem)
        self.enabled = bool(enabled)
        self.n_dims, self.n_starts, self.sigma = int(self.free.sum()), int(n_starts), float(sigma)
        self.radius = critical_distance(self.n_dims, self.n_starts, sigma) if self.enabled else 0.0
        self.x: Dict[Key, np.ndarray] = {}
        self.merit: Dict[Key, Tuple[float, float]] = {}
        self.rank: Dict[Key, int] = {}
        self.pending: List[Key] = []  # not yet run nor skipped, in order
        self.outcome: Dict[Key, str] = {}  # "converged", "not converged" or "skipped"

    def add(self, candidates) -> None:
        if self.enabled and self.x:
            raise RuntimeError("the rule orders every task at once: add them in one call")
        new = []
        for start, mode, design, merit in candidates:
            key = (int(start), int(mode))
            self.x[key] = ((np.asarray(design, float) - self.lo) / self.width)[self.free]
            self.merit[key] = merit_key(merit)
            new.append(key)
        if self.enabled:
            new.sort(key=lambda k: (self.merit[k], k))
        for key in new:
            self.rank[key] = len(self.rank)
            self.pending.append(key)

    def describe(self) -> str:
        """The rule in words, for search.md and result.json."""
        if not self.enabled:
            return "off: every start's tasks run, in (start, mode) order"
        return (
            f"multi-level single linkage: tasks run best start first (feasible first, then the objective "
            f"over every pose); a task is skipped when a better start of the same mode index within the "
            f"critical distance {self.radius:.3g} (unit design box, {self.n_dims} variables, {self.n_starts} "
            f"starts, sigma {self.sigma:g}) converged"
        )

    def finished(self, key: Key, converged: bool) -> None:
        self.outcome[key] = "converged" if converged else "not converged"

    def decide(self, key: Key) -> Decision:
        """Run, skip or wait, from the outcomes of the better tasks within the radius."""
        if not self.enabled or self.radius <= 0:
            return Decision("run")
        waiting = False
        for other in self._better_near(key):
            state = self.outcome.get(other)
            if state == "converged":
                d = float(np.linalg.norm(self.x[key] - self.x[other]))
                return Decision("skip", self._reason(key, other, d), other)
            if state is None:
                waiting = True
        return Decision("wait" if waiting else "run")

    def _better_near(self, key: Key) -> List[Key]:
        """The tasks ranked before ``key``, of its mode index, within the radius, best first."""
        mine = self.rank[key]
        out = [
            k
            for k in self.x
            if self.rank[k] < mine and k[1] == key[1] and float(np.linalg.norm(self.x[key] - self.x[k])) <= self.radius
        ]
        return sorted(out, key=self.rank.__getitem__)

    def _reason(self, key: Key, other: Key, distance: float) -> str:
        return (
            f"skipped (multi-level single linkage): start {other[0]} mode {other[1]} starts better "
            f"({_merit_text(self.merit[other])} against {_merit_text(self.merit[key])}), lies {distance:.3g} "
            f"away in the unit design box (within the critical distance {self.radius:.3g}) and converged"
        )

    def take(self, limit: int) -> Tuple[List[Key], List[Tuple[Key, Decision]]]:
        """Up to ``limit`` tasks to run now, in order, and every task skipped on the way (marked
        skipped here); the tasks that wait stay pending.  One pass settles every task it
        reaches: a task's decision depends only on the tasks ranked before it."""
        run: List[Key] = []
        skipped: List[Tuple[Key, Decision]] = []
        for key in list(self.pending):
            if len(run) >= limit:
                break
            decision = self.decide(key)
            if decision.action == "wait":
                continue
            self.pending.remove(key)
            if decision.action == "skip":
                self.outcome[key] = "skipped"
                skipped.append((key, decision))
            else:
                run.append(key)
        return run, skipped


def _merit_text(key: Tuple[float, float]) -> str:
    violation, objective = key
    if not math.isfinite(objective):
        return "merit unknown"
    if violation > 0:
        return f"objective {objective:.4g}, violating {violation:.3g}"
    return f"objective {objective:.4g}, feasible"
