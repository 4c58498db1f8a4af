"""The ``precision`` section of a result: the error budget of ``tolerances:`` (geometric
tolerances and the actuator resolution) at every regular pose of each analysed design,
the ranked contributors at the worst pose of each axis, and the Monte Carlo check on the
exact kinematics (:mod:`casadi_pm.precision`)."""

from __future__ import annotations

import numpy as np

from ..precision.budget import POSITION, ErrorBudget
from ..precision.montecarlo import MonteCarlo
from ..precision.sensitivity import OUT_ROWS
from ..progress import Progress
from ..spec.tolerances import classes_of
from . import types as T

TOP_CONTRIBUTORS = 10


def _axes(v) -> dict:
    return {ax: float(x) for ax, x in zip(OUT_ROWS, np.asarray(v, float))}


def precision_report(problem, budget, mc, kin, poses, design):
    """The :class:`~.types.Precision` record of one design (``poses``: its PoseAnalysis list)."""
    regular = [(k, pa.configuration) for k, pa in enumerate(poses) if getattr(pa, "singular", None) is None]
    budgets = [budget.at(c.theta, c.q, design) for _, c in regular]
    points = [kin.pose(c.theta, c.q, design)[0] for _, c in regular]
    rows = [
        T.PrecisionPose(
            pose=k + 1,
            point=pt,
            worst_case=_axes(b.worst),
            worst_case_geometric=_axes(b.worst_geometric),
            worst_case_actuator=_axes(b.worst_actuator),
            three_sigma=_axes(3 * b.sigma),
        )
        for (k, _), b, pt in zip(regular, budgets, points)
    ]
    worst = np.array([b.worst for b in budgets])
    worst_pose, contributors, class_shares = {}, {}, {}
    for i, ax in enumerate(OUT_ROWS):
        j = int(np.argmax(worst[:, i]))
        worst_pose[ax] = T.WorstPose(pose=rows[j].pose, value=float(worst[j, i]), point=points[j])
        terms = budgets[j].contributors(i, budget.names, budget.actuators)
        contributors[ax] = [T.Contributor(c.name, c.worst_case, c.share, c.variance_share) for c in terms][
            :TOP_CONTRIBUTORS
        ]
        if i < POSITION.stop:
            shares: dict = {}
            for c in terms:
                cls = "actuators" if c.name.startswith("actuator ") else classes_of(c.name)[0]
                shares[cls] = shares.get(cls, 0.0) + c.share
            class_shares[ax] = dict(sorted(shares.items(), key=lambda kv: -kv[1]))
    mc_records = []
    settings = budget.tolerances.monte_carlo
    if settings.samples > 0 and mc is not None:
        if settings.poses == "worst":
            chosen = [int(np.argmax([b.position_worst for b in budgets]))]
        elif settings.poses == "all":
            chosen = list(range(len(regular)))
        else:
            chosen = [i for i, (k, _) in enumerate(regular) if k in settings.poses]
        with Progress("Monte Carlo", len(chosen) * settings.samples, "sample") as prog:
            for i in chosen:
                k, conf = regular[i]
                prog.note(pose=k + 1)
                r = mc.run(conf, design, settings.samples, settings.seed, k, budgets[i], prog)
                mc_records.append(
                    T.PrecisionMonteCarlo(
                        pose=k + 1,
                        samples=r.samples,
                        seed=r.seed,
                        failed=r.failed,
                        std=_axes(r.std),
                        linear_sigma=_axes(r.budget.sigma),
                        std_rel_error=_axes(r.std_rel_error),
                        nonlinearity=_axes(r.nonlinearity),
                        mean=_axes(r.mean),
                        max_abs=_axes(r.max_abs),
                        worst_case=_axes(r.budget.worst),
                        vertex_error=_axes(r.vertex_error),
                        vertex_rel_error=_axes(r.vertex_rel_error),
                    )
                )
    return T.Precision(
        distribution=budget.tolerances.distribution,
        actuator_resolution=budget.resolution,
        tolerances={n: float(t) for n, t in zip(budget.names, budget.tol) if t > 0},
        worst_pose=worst_pose,
        contributors=contributors,
        class_shares=class_shares,
        poses=rows,
        monte_carlo=mc_records,
    )


# A Monte Carlo whose perturbed machines failed to assemble more often than this describes
# only the survivors (a biased sample): reported as such, never as figures to trust.
MC_FAILED_WARN = 0.10


def mc_lost_most(mc) -> bool:
    """More than :data:`MC_FAILED_WARN` of a Monte Carlo record's machines did not assemble."""
    drawn = mc.samples + mc.failed
    return drawn > 0 and mc.failed > MC_FAILED_WARN * drawn


def precision_section(problem, kin, designs):
    """``{tag: Precision}`` for (tag, poses, design) triples, or None without ``tolerances:``."""
    if problem.tolerances is None:
        return None
    budget = ErrorBudget(problem)
    mc = MonteCarlo(budget, codegen=kin.codegen) if problem.tolerances.monte_carlo.samples > 0 else None
    return {tag: precision_report(problem, budget, mc, kin, poses, p) for tag, poses, p in designs}


def apply_robust_objective(problem, result) -> None:
    """With ``objective.kind: robust`` the objective is the largest worst-case position bound
    (geometric + actuator) over the poses, the one design/robust.py minimises: the initial
    value from this section (the per-mode ``objective`` stays the Jacobian's max |entry|)."""
    if problem.objective.kind != "robust" or not result.precision:
        return
    rows = result.precision["initial"].poses
    result.objective.initial = max(max(r.worst_case[a] for a in ("X", "Y", "Z")) for r in rows)
