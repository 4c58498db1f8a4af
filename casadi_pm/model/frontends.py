"""The front ends behind one interface: build the model, check it, guess a configuration.

Each front end (:mod:`.dh_loops`, :mod:`.hexapod`) turns its part of the spec into a
:class:`~.kinematic_model.KinematicModel`; :func:`build_model` picks it by the
mechanism's ``kind`` and refuses, for both, a closure that cannot determine its unknowns.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Optional

import casadi as ca
import numpy as np

from ..errors import ProblemError
from . import delta_ik, dh_loops, hexapod, planar_3rpr_ik, planar_3rrr_ik, prs3_ik, rus_ik
from .kinematic_model import KinematicModel


@dataclass(frozen=True)
class FrontEnd:
    build: Callable  # problem -> KinematicModel
    initial_guess: Optional[Callable] = None  # (problem, point, rotation) -> unknowns; None: no platform poses


RANK_TOL = 1e-9  # singular values below RANK_TOL * max(sigma_max, 1) count as zero
FRONT_ENDS = {"dh_loops": FrontEnd(dh_loops.build), "hexapod": FrontEnd(hexapod.build, hexapod.initial_guess)}


def build_model(problem, with_errors: bool = False) -> KinematicModel:
    """The symbolic model of ``problem``, whichever front end describes it, rank-checked
    (and reduced to its independent closure equations, :func:`check_closure_rank`).
    ``with_errors``: ``p`` is ``[design; geometric deviations]``
    (:mod:`.geometric_errors`; the deviations are zero on the drawing)."""
    model = FRONT_ENDS[problem.mechanism.kind].build(problem, with_errors=with_errors)
    n_e = model.p.numel() - len(problem.design)
    model = check_closure_rank(model, list(problem.design_initial) + [0.0] * n_e, source=problem.source)
    dof = problem.platform.dof
    return replace(model, task_dof=tuple(dof)) if dof is not None and len(dof) < 6 else model


def initial_guess(problem, point, rotation) -> np.ndarray:
    """Unknowns placing the platform near (point, rotation), to start inverse kinematics
    (a hexapod's: its pose; see :func:`initial_configuration` for every front end)."""
    guess = FRONT_ENDS[problem.mechanism.kind].initial_guess
    if guess is None:  # the spec refuses platform poses for such front ends; say so if the API got here
        raise ProblemError(
            "poses",
            f"platform poses need a front end that can place the platform "
            f"(model: hexapod or a family of {', '.join(FAMILY_CONFIGURATIONS)}), not "
            f"{problem.family or problem.mechanism.kind}",
        )
    return guess(problem, point, rotation)


# families whose template knows its closed-form inverse kinematics: (problem, point, rotation,
# design) -> (theta, q), the start of inverse kinematics at a platform pose
FAMILY_CONFIGURATIONS: dict = {
    "rus_hexapod": rus_ik.initial_configuration,
    "delta": delta_ik.initial_configuration,
    "planar_3rpr": planar_3rpr_ik.initial_configuration,
    "planar_3rrr": planar_3rrr_ik.initial_configuration,
    "prs3": prs3_ik.initial_configuration,
}


def initial_configuration(problem, point, rotation, design) -> tuple:
    """(theta, q) near the configuration placing the platform at (point, rotation) at
    ``design``, to start inverse kinematics: a family's closed form where it has one
    (:data:`FAMILY_CONFIGURATIONS`), else the front end's guess with q = 0."""
    family = FAMILY_CONFIGURATIONS.get(problem.family)
    if family is not None:
        return family(problem, point, rotation, design)
    return initial_guess(problem, point, rotation), np.zeros(len(problem.actuators))


def check_closure_rank(model, design_values, samples=3, seed=12345, source=None) -> KinematicModel:
    """Refuse a closure that cannot determine its unknowns; reduce a redundant one.

    The generic rank r of dF/dtheta at random joint values (``samples`` draws, the largest):
    a closure of rank r < n (a joint that only appears in a sum with another, a hexapod with
    coincident legs) can never be solved by Newton.  A closure of more equations than
    unknowns whose rank is n (a planar or spherical mechanism written as bare loops: only
    3 of each loop's 6 equations are independent) is reduced once, here, to n independent
    rows: the rows of declared loops (``equations:``) are kept, the others are chosen by a
    QR factorisation with column pivoting of dF/dtheta^T at the first draw (the rows that
    add most to the span first).  Returns the model, reduced or as it was.
    """
    n, neq = model.n_unknowns, model.closure.numel()
    labels = model.closure_labels or tuple(f"equation {i + 1}" for i in range(neq))
    droppable = np.array(model.droppable or (False,) * neq, bool)
    jac = ca.Function(
        "closure_rank_probe",
        [model.theta, model.q, model.p],
        [ca.jacobian(model.closure, model.theta)],
        ["theta", "q", "p"],
        ["F_theta"],
    )
    rng = np.random.default_rng(seed)
    points = [(rng.uniform(-np.pi, np.pi, n), rng.uniform(0.5, 2.0, model.n_actuators)) for _ in range(samples)]
    draws = [np.array(jac(th, q, design_values)) for th, q in points]
    ranks = [_rank(j) for j in draws]
    best = max(ranks)
    found = _found(model, labels, draws[int(np.argmax(ranks))], best)
    if neq < n or (neq > n and (best < n or not droppable.any())):
        raise ProblemError(
            "joints",
            f"the {_loop_count(labels)} give {neq} closure equations but {n} passive joints are declared; "
            f"{found}; they must be equal (move joints to actuators or add loops"
            f"{'' if neq < n else ', or write a loop as {matrices: [...], equations: planar | spherical}'})",
            source=source,
        )
    if best < n:
        null = np.linalg.svd(draws[int(np.argmax(ranks))])[2][-1]
        names = [model.unknown_names[i] for i in np.argsort(-np.abs(null))[:3] if abs(null[i]) > 1e-6]
        raise ProblemError(
            "joints",
            f"the closure is rank-deficient: generic rank {best} for {n} unknowns; "
            f"joints {', '.join(names)} cannot be determined independently",
            source=source,
        )
    if neq == n:
        return model
    keep = _independent_rows(draws[int(np.argmax(ranks))], droppable, n)
    if keep is None:
        raise ProblemError(
            "loops",
            f"{found}, but the equations of the declared loops (equations: ...) are not independent "
            f"of each other; declare fewer equations or write the loops as bare lists",
            source=source,
        )
    dropped = [i for i in range(neq) if i not in set(keep)]
    _check_dropped_constants(model, dropped, labels, design_values, points, source)
    given = model.closure_jacobian
    return replace(
        model,
        closure=model.closure[keep],
        closure_jacobian=(given[0][keep, :], given[1][keep, :]) if given else None,
        closure_labels=tuple(labels[i] for i in keep),
        droppable=(False,) * len(keep),
    )


def _rank(j) -> int:
    sv = np.linalg.svd(j, compute_uv=False)
    return int(np.sum(sv > RANK_TOL * max(sv[0] if sv.size else 0.0, 1.0)))


def _loop_count(labels) -> str:
    loops = {lab.rsplit(" ", 1)[0] for lab in labels if lab.startswith("loop ")}
    if not loops:
        return f"{len(labels)} equations"
    return f"{len(loops)} loop{'s' if len(loops) != 1 else ''}"


def _found(model, labels, j, rank) -> str:
    """What the rank check found, for its messages: the generic rank, and per loop."""
    per: dict[str, list[int]] = {}
    for i, lab in enumerate(labels):
        per.setdefault(lab.rsplit(" ", 1)[0] if lab.startswith("loop ") else "", []).append(i)
    text = f"at random joint values they have generic rank {rank}"
    if len(per) > 1 or "" not in per:
        text += " (" + ", ".join(f"{k}: rank {_rank(j[rows, :])} of {len(rows)}" for k, rows in per.items()) + ")"
    return text


def _independent_rows(j, droppable, n):
    """n row indices of ``j`` (sorted) that are independent: every row that is not
    droppable, then the droppable rows in the pivot order of a QR of what the kept rows do
    not span; None if the kept rows are dependent."""
    fixed = np.flatnonzero(~droppable)
    if fixed.size and _rank(j[fixed, :]) < fixed.size:
        return None
    basis = np.linalg.qr(j[fixed, :].T)[0] if fixed.size else np.zeros((j.shape[1], 0))
    free = np.flatnonzero(droppable)
    rest = j[free, :].T - basis @ (basis.T @ j[free, :].T)  # columns: the free rows off the kept span
    import scipy.linalg  # here: numpy has no pivoted QR, and scipy.linalg costs ~0.4 s CPU to import

    _, r, piv = scipy.linalg.qr(rest, pivoting=True, mode="economic")
    need = n - fixed.size
    scale = max(float(np.abs(j).max()), 1.0)
    if need > min(r.shape) or abs(r[need - 1, need - 1]) <= RANK_TOL * scale:
        return None
    return sorted([*fixed.tolist(), *free[piv[:need]].tolist()])


def _check_dropped_constants(model, dropped, labels, design_values, points, source) -> None:
    """A dropped row that no joint moves (its gradient zero at every draw) must hold by
    itself: a planar loop whose z translation is not zero at the initial design never closes."""
    if not dropped:
        return
    rows = model.closure[dropped]
    joints = ca.vertcat(model.theta, model.q)
    f = ca.Function(
        "closure_dropped_rows",
        [model.theta, model.q, model.p],
        [rows, ca.jacobian(rows, joints)],
        ["theta", "q", "p"],
        ["F", "F_z"],
    )
    evaluated = [f(th, q, design_values) for th, q in points]
    for k, i in enumerate(dropped):
        grad = max(float(np.max(np.abs(np.array(g)[k, :]))) for _, g in evaluated)
        value = float(np.array(evaluated[0][0])[k, 0])
        if grad <= RANK_TOL * max(abs(value), 1.0) and abs(value) > 1e-9:
            words = labels[i].split()
            raise ProblemError(
                f"loops[{int(words[1]) - 1}]" if words[0] == "loop" else "loops",
                f"{labels[i]} is {value:.6g} whatever the joints (a redundant equation no joint moves): "
                f"the loop can never close at the initial design",
                source=source,
            )
