"""The epsilon-constraint transcription of a two-objective Pareto front, and the front's
geometry (dominance, knee, non-convexity).

A point of the front minimises objective 1 (the problem's ``objective``, kind k1) subject
to ``max_j |e2_j| <= eps`` over every pose, e2 the entries of objective 2 (kind k2) that
:func:`.objectives.objective_entries` gives for the same platform Jacobian: the usual
epigraph NLP (:mod:`.pose_block`) plus one row set ``-eps <= e2_j(J_k) <= eps`` per pose.
The bound travels in ``problem.constraints.objective_bounds`` (an
:class:`~casadi_pm.spec.schema.ObjectiveBound`), so every path that reads the problem sees
it: the pose block's rows (eps is a bound of those rows, not part of the expression, so the
compiled block serves every eps), the NLP's bounds (:func:`set_bound_limits`), the
dimensionless problem (:mod:`.scaling`: eps divided like the entries) and the exchange
solve's margins (:func:`bound_margins`: a pose beyond eps is added like any violated one).

After the solve both objectives are recomputed in NumPy at every pose from the re-solved
kinematics (:func:`front_values`), never read off the NLP.
"""

from __future__ import annotations

import dataclasses
from typing import List, Sequence

import casadi as ca
import numpy as np

from ..errors import ProblemError
from ..spec.schema import ObjectiveBound
from . import nbi
from .objectives import ENTRY_KINDS, STATE_KINDS, objective_entries, pose_states

MAX_POINTS = 200  # points of a front: more is a mistake (each is a solve)
DOMINANCE_RTOL = 1e-6  # a point is dominated when another is better in both by more than this (relative)


def check_kinds(kinds) -> tuple:
    """``kinds``: two (or three) objective kinds of :data:`ENTRY_KINDS`, as a list or one
    comma-separated string ("precision,force"); refused with the option's name otherwise."""
    if isinstance(kinds, str):
        kinds = [k.strip() for k in kinds.split(",") if k.strip()]
    if not isinstance(kinds, (list, tuple)) or not all(isinstance(k, str) for k in kinds):
        raise ProblemError("pareto", f"expected two objective kinds, e.g. 'precision,force', found {kinds!r:.60}")
    if len(kinds) not in (2, 3):
        raise ProblemError(
            "pareto",
            f"expected two or three objective kinds separated by commas (e.g. precision,force), found {len(kinds)}: "
            f"{','.join(kinds)[:60]!r}",
        )
    for k in kinds:
        if k not in ENTRY_KINDS:
            raise ProblemError("pareto", f"unknown objective kind {k[:40]!r}; expected one of {', '.join(ENTRY_KINDS)}")
    return tuple(kinds)


def check_points(points) -> int:
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 2 <= points <= MAX_POINTS:
        raise ProblemError("points", f"expected an integer from 2 to {MAX_POINTS}, found {points!r:.60}")
    return int(points)


def with_kind(problem, kind: str):
    """``problem`` minimising objective ``kind`` (its rows and characteristic length kept), no bound."""
    objective = dataclasses.replace(problem.objective, kind=kind)
    cons = dataclasses.replace(problem.constraints, objective_bounds=())
    return dataclasses.replace(problem, objective=objective, constraints=cons)


def bounded(problem, kind: str, eps: float, slope: float = 0.0):
    """``problem`` with the epsilon constraint max |entries of ``kind``| <= ``eps`` at every pose
    (``slope``: <= eps + slope t, t objective 1's epigraph variable: normal boundary intersection,
    :mod:`.nbi`), after the bounds it has (a three-objective point has two)."""
    bound = ObjectiveBound(dataclasses.replace(problem.objective, kind=kind), float(eps), float(slope))
    cons = problem.constraints
    return dataclasses.replace(
        problem, constraints=dataclasses.replace(cons, objective_bounds=cons.objective_bounds + (bound,))
    )


def without_bound_value(constraints):
    """``constraints`` with the bounds' eps dropped: what the shared pose block is keyed by (an
    NBI bound's slope enters the rows: it stays)."""
    if not constraints.objective_bounds:
        return constraints
    bounds = tuple(dataclasses.replace(b, bound=0.0) for b in constraints.objective_bounds)
    return dataclasses.replace(constraints, objective_bounds=bounds)


def bound_rows(problem, jac, state=None, t=None):
    """(rows, lower bounds, upper bounds) of the bounds, one set after the other, or an empty row
    set: -eps <= e2_j <= eps, or with an NBI slope c the rows c t -+ e2_j >= -a
    (:func:`.nbi.bound_rows`; ``t`` the epigraph variable); ``state``: the pose's
    :func:`.objectives.pose_state` (the compliance kind needs it)."""
    parts, lb, ub = [], [], []
    for bound in problem.constraints.objective_bounds:
        rows = objective_entries(jac, bound.objective, problem.load, state)
        if bound.slope != 0.0 and t is None:
            raise ValueError("an NBI bound's rows need the epigraph variable t")
        r, rl, ru = nbi.bound_rows(rows, t, bound.bound, bound.slope)
        parts.append(r)
        lb += rl
        ub += ru
    if not parts:
        return ca.SX(0, 1), [], []
    return ca.vertcat(*parts), lb, ub


def set_bound_limits(problem, block, lbg, ubg) -> None:
    """The bound rows of every pose in the stacked ``lbg``, ``ubg`` set to the bounds of
    ``problem`` (the block may have been built for other eps: :func:`.pose_block.shared_block`)."""
    bounds = problem.constraints.objective_bounds
    if not bounds or block.bound_rows.stop == block.bound_rows.start:
        return
    start = block.bound_rows.start
    for bound, size in zip(bounds, block.bound_sizes):
        upper = np.inf if bound.slope != 0.0 else bound.bound  # NBI: c t -+ e2_j >= -a
        for k in range(len(lbg) // block.ng):
            lbg[k * block.ng + start : k * block.ng + start + size] = -bound.bound
            ubg[k * block.ng + start : k * block.ng + start + size] = upper
        start += size


def pose_values(problem, kin, confs, design, objective) -> np.ndarray:
    """max_j |e_j| of ``objective`` at each configuration (NumPy, from the platform Jacobian)."""
    p = np.asarray(design, float)
    out = []
    if objective.kind == "dynamic_force" and len(confs) == len(problem.poses):  # each sample's wrench on its pose
        from ..precision.dynamics import with_sample_wrenches

        problem = with_sample_wrenches(dataclasses.replace(problem, objective=objective))
    # the deflection needs the pose's legs and rotation, a dynamic force its sample's wrench too
    states = pose_states(problem, kin, confs, p) if objective.kind in STATE_KINDS else [None] * len(confs)
    for c, state in zip(confs, states):
        entries = objective_entries(kin.jacobian(c.theta, c.q, p), objective, problem.load, state)
        out.append(float(np.max(np.abs(entries))))
    return np.array(out)


def bound_margins(problem, kin, confs, design) -> np.ndarray:
    """Relative slack (eps - max|e2|) / eps per pose, the least over the bounds (the exchange
    solve's margins); with an NBI slope eps is a + c t, t objective 1's max over ``confs`` at
    ``design``."""
    out = np.full(len(confs), np.inf)
    t = None
    for bound in problem.constraints.objective_bounds:
        values = pose_values(problem, kin, confs, design, bound.objective)
        limit = bound.bound
        if bound.slope != 0.0:
            if t is None:
                t = float(np.max(pose_values(problem, kin, confs, design, problem.objective)))
            limit += bound.slope * t
        out = np.minimum(out, (limit - values) / max(abs(limit), 1e-300))
    return out


def front_values(problem, kin, poses, design, kinds: Sequence[str]) -> List[float]:
    """Each kind's objective max over every pose of the analysed ``poses`` at ``design``."""
    confs = [pa.configuration for pa in poses]
    return [
        float(np.max(pose_values(problem, kin, confs, design, dataclasses.replace(problem.objective, kind=k))))
        for k in kinds
    ]


def epsilons(low: float, high: float, n: int) -> List[float]:
    """The n - 2 interior bounds, evenly between the anchors' values of objective 2, from
    ``high`` (anchor 1's objective 2) down to ``low`` (anchor 2's: the least objective 2)."""
    return [float(v) for v in np.linspace(high, low, n)[1:-1]]


def dominated(values: np.ndarray) -> np.ndarray:
    """(n,) True where another point is better in both objectives (at least as good in both,
    better by more than DOMINANCE_RTOL in one); NaN rows (failed points) are neither."""
    v = np.asarray(values, float)
    ok = np.all(np.isfinite(v), axis=1)
    out = np.zeros(len(v), bool)
    scale = np.maximum(np.nanmax(np.abs(v[ok]), axis=0), 1e-300) if ok.any() else np.ones(v.shape[1])
    for i in np.where(ok)[0]:
        other = v[ok]
        no_worse = np.all(other <= v[i] + DOMINANCE_RTOL * scale, axis=1)
        better = np.any(other < v[i] - DOMINANCE_RTOL * scale, axis=1)
        out[i] = bool(np.any(no_worse & better))
    return out


def normalised(values: np.ndarray, anchor1, anchor2) -> np.ndarray:
    """Objectives mapped so anchor 1 is (0, 1) and anchor 2 is (1, 0) (each objective over
    its range between the anchors; a range of 0 leaves that objective at 0)."""
    v = np.asarray(values, float)
    lo = np.minimum(anchor1, anchor2)
    span = np.abs(np.asarray(anchor2) - np.asarray(anchor1))
    return (v - lo) / np.where(span > 0, span, 1.0)


def knee(values: np.ndarray, usable: np.ndarray) -> int:
    """Index of the usable point farthest from the line through the anchors (rows 0 and
    n - 1, objectives normalised by the anchors); -1 when no interior point is off that line."""
    v = np.asarray(values, float)
    if len(v) < 3 or not (usable[0] and usable[-1]):
        return -1
    z = normalised(v, v[0], v[-1])
    a, b = z[0], z[-1]
    d = b - a
    norm = float(np.hypot(*d))
    if norm == 0:
        return -1
    dist = np.abs(d[0] * (z[:, 1] - a[1]) - d[1] * (z[:, 0] - a[0])) / norm
    dist[~usable] = -np.inf
    dist[0] = dist[-1] = -np.inf
    k = int(np.argmax(dist))
    return k if np.isfinite(dist[k]) and dist[k] > 1e-9 else -1


def non_convex(values: np.ndarray, usable: np.ndarray) -> List[int]:
    """Points (indices) above the chord of their usable neighbours in the normalised
    objectives: where the front is not convex (a weighted sum would miss them, and a point
    there may be a local optimum worse than its neighbours)."""
    v = np.asarray(values, float)
    idx = [i for i in range(len(v)) if usable[i]]
    if len(idx) < 3:
        return []
    z = normalised(v, v[idx[0]], v[idx[-1]])
    out = []
    for a, i, b in zip(idx, idx[1:], idx[2:]):
        (x0, y0), (x1, y1), (x2, y2) = z[a], z[i], z[b]
        if x2 == x0:
            continue
        chord = y0 + (y2 - y0) * (x1 - x0) / (x2 - x0)
        if y1 > chord + 1e-6:
            out.append(i)
    return out
