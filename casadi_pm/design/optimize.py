"""Optimum synthesis from an analysed initial design: build the design NLP, solve it with
IPOPT, re-analyse the final design tracking the solved configurations, and invert the
epigraph (the reported objective is recomputed from the re-solved kinematics).

Returns a :class:`DesignOutcome`; :mod:`casadi_pm.results.build` turns it into the
typed result.  Nothing here writes files or decides exit codes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from ..errors import KinematicsError, ProblemError
from .epigraph import Epigraph
from .nlp import DesignNLP, NLPSolution
from .objectives import objective_entries
from .scaling import ScaledDesign


@dataclass
class DesignOutcome:
    # the NLP IPOPT solved: the dimensionless one when the problem was scaled (see .scaling);
    # solution.design, thetas, qs and t are in the problem's units, solution.x and the
    # multipliers in the NLP's
    nlp: DesignNLP
    solution: NLPSolution
    final_poses: Optional[list]  # PoseAnalysis per pose; None when the final analysis failed
    final_error: Optional[str]
    objective: Optional[float]  # max |e_j| recomputed at the final design
    active_entries: List[str]
    wall_s: float  # NLP build + IPOPT + final analysis

    @property
    def design(self) -> np.ndarray:
        return self.solution.design


def optimize_design(problem, analyzer, initial_poses, quiet=False, max_iter=None) -> DesignOutcome:
    """Solve the design NLP from the analysed initial configurations ``initial_poses``."""
    if not problem.design:
        raise ProblemError(
            "design",
            "no design variables: there is nothing to optimise; declare at least one "
            "under design, or analyse this fixed geometry with --analyze-only",
        )
    kin = analyzer.kin
    t0 = time.perf_counter()
    p0 = np.asarray(problem.design_initial, float)
    confs = [pa.configuration for pa in initial_poses]
    # scale-free numerics: IPOPT solves the problem made dimensionless (see .scaling)
    scaled = ScaledDesign.of(problem, kin, confs[0], codegen=kin.codegen)
    if scaled is None:
        nlp = DesignNLP(problem, analyzer.functions, codegen=kin.codegen)
        x0 = nlp.pack(p0, confs, [kin.sensitivity(c.theta, c.q, p0) for c in confs])
        sol = nlp.solve(x0, quiet=quiet, max_iter=max_iter)
    else:
        nlp = DesignNLP(scaled.problem, scaled.functions, codegen=kin.codegen)
        nlp.backend += f"; solved dimensionless ({scaled.scaling.describe()})"
        x0 = nlp.pack(*scaled.start(problem, p0, confs))
        sol = scaled.scaling.solution(problem, nlp.solve(x0, quiet=quiet, max_iter=max_iter))
    design = sol.design

    # inverse of the epigraph step: recompute every entry from the solved kinematics
    final_poses, final_error, objective, active = None, None, None, []
    try:
        tracked = list(zip(sol.thetas, sol.qs)) if problem.platform_poses else sol.thetas
        final_poses = analyzer.analyze_design(design, tracked=tracked)
    except KinematicsError as exc:
        final_error = str(exc)
    if final_poses is not None and nlp.block.robust:  # robust: the budget's worst-case bounds, recomputed
        bounds = [nlp.block.robust.bounds(design, pa.configuration) for pa in final_poses]
        objective, active = Epigraph.invert(np.concatenate(bounds), nlp.epigraph.labels)
    elif final_poses is not None:
        entries = [
            objective_entries(
                kin.jacobian(pa.configuration.theta, pa.configuration.q, design), problem.objective, problem.load
            )
            for pa in final_poses
        ]
        objective, active = Epigraph.invert(np.concatenate(entries), nlp.epigraph.labels)
    return DesignOutcome(nlp, sol, final_poses, final_error, objective, active, time.perf_counter() - t0)
