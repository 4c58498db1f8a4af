"""The front ends behind one interface: build the model, check it, guess a configuration.

Each front end (:mod:`.dh_loops`, :mod:`.hexapod`) turns its part of the spec into a
:class:`~.kinematic_model.KinematicModel`; :func:`build_model` picks it by the
mechanism's ``kind`` and refuses, for both, a closure that cannot determine its unknowns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import casadi as ca
import numpy as np

from ..errors import ProblemError
from . import dh_loops, hexapod
from .kinematic_model import KinematicModel


@dataclass(frozen=True)
class FrontEnd:
    build: Callable  # problem -> KinematicModel
    initial_guess: Optional[Callable] = None  # (problem, point, rotation) -> unknowns; None: no platform poses


FRONT_ENDS = {"dh_loops": FrontEnd(dh_loops.build), "hexapod": FrontEnd(hexapod.build, hexapod.initial_guess)}


def build_model(problem, with_errors: bool = False) -> KinematicModel:
    """The symbolic model of ``problem``, whichever front end describes it, rank-checked.
    ``with_errors``: ``p`` is ``[design; geometric deviations]``
    (:mod:`.geometric_errors`; the deviations are zero on the drawing)."""
    model = FRONT_ENDS[problem.mechanism.kind].build(problem, with_errors=with_errors)
    n_e = model.p.numel() - len(problem.design)
    check_closure_rank(model, list(problem.design_initial) + [0.0] * n_e, source=problem.source)
    return model


def initial_guess(problem, point, rotation) -> np.ndarray:
    """Unknowns placing the platform near (point, rotation), to start inverse kinematics."""
    guess = FRONT_ENDS[problem.mechanism.kind].initial_guess
    if guess is None:  # the spec refuses platform poses for such front ends; say so if the API got here
        raise ProblemError(
            "poses",
            f"platform poses need a front end that can place the platform "
            f"(model: hexapod), not {problem.mechanism.kind}",
        )
    return guess(problem, point, rotation)


def check_closure_rank(model, design_values, samples=3, seed=12345, source=None) -> None:
    """Refuse a closure that cannot determine its unknowns.

    Counts first (equations vs. unknowns), then the generic rank of dF/dtheta at random
    joint values: a closure that is rank-deficient everywhere (a joint that only appears
    in a sum with another, a hexapod with coincident legs) can never be solved by Newton.
    """
    n, neq = model.n_unknowns, model.closure.numel()
    if neq != n:
        raise ProblemError(
            "joints",
            f"the {neq // 6} loops give {neq} closure equations but {n} passive joints are "
            f"declared; they must be equal (move joints to actuators or add loops)",
            source=source,
        )
    jac = ca.Function(
        "closure_rank_probe",
        [model.theta, model.q, model.p],
        [ca.jacobian(model.closure, model.theta)],
        ["theta", "q", "p"],
        ["F_theta"],
    )
    rng = np.random.default_rng(seed)
    best, null = -1, np.zeros(n)  # the best rank's null vector (set by the first sample)
    for _ in range(samples):
        j = np.array(jac(rng.uniform(-np.pi, np.pi, n), rng.uniform(0.5, 2.0, model.n_actuators), design_values))
        sv = np.linalg.svd(j, compute_uv=True)
        rank = int(np.sum(sv[1] > 1e-9 * max(sv[1][0], 1.0)))
        if rank > best:
            best, null = rank, sv[2][-1]
    if best < n:
        names = [model.unknown_names[i] for i in np.argsort(-np.abs(null))[:3] if abs(null[i]) > 1e-6]
        raise ProblemError(
            "joints",
            f"the closure is rank-deficient: generic rank {best} for {n} unknowns; "
            f"joints {', '.join(names)} cannot be determined independently",
            source=source,
        )
