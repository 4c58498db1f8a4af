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
from ..precision.dynamics import with_sample_wrenches
from .epigraph import Epigraph
from .exchange import ExchangeRound, pose_maxima, solve_by_exchange, use_exchange
from .nlp import DesignNLP, NLPSolution
from .objectives import pose_entry_labels
from .scaling import ScaledDesign
from .solve_nlp import solve_design_nlp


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
    exchange: Optional[List[ExchangeRound]] = None  # the rounds of an exchange solve (design/exchange.py)

    @property
    def design(self) -> np.ndarray:
        return self.solution.design


def optimize_design(problem, analyzer, initial_poses, quiet=False, max_iter=None, stop_when=None) -> DesignOutcome:
    """Solve the design NLP from the analysed initial configurations ``initial_poses``."""
    if not problem.design:
        raise ProblemError(
            "design",
            "no design variables: there is nothing to optimise; declare at least one "
            "under design, or analyse this fixed geometry with --analyze-only",
        )
    t0 = time.perf_counter()
    # a timed trajectory's dynamic leg-force rows: each pose carries its sample's wrench (and
    # motion) into the pose subsets and the dimensionless problem (precision/dynamics.py)
    problem = with_sample_wrenches(problem)
    kin = analyzer.kin
    p0 = np.asarray(problem.design_initial, float)
    confs = [pa.configuration for pa in initial_poses]
    # scale-free numerics: IPOPT solves the problem made dimensionless (see .scaling)
    scaled = ScaledDesign.of(problem, kin, confs[0], codegen=kin.codegen)
    rounds = None
    if use_exchange(problem):  # many poses: solved on a growing subset (design/exchange.py)
        ex = solve_by_exchange(
            problem, analyzer, initial_poses, scaled, quiet=quiet, max_iter=max_iter, stop_when=stop_when
        )
        nlp, sol, final_poses, final_error, rounds = ex.nlp, ex.solution, ex.final_poses, ex.final_error, ex.rounds
    else:
        nlp, sol, _ = solve_design_nlp(
            problem, analyzer, p0, confs, scaled, quiet=quiet, max_iter=max_iter, stop_when=stop_when
        )
        final_poses, final_error = None, None
    design = sol.design

    # inverse of the epigraph step: recompute every entry, at EVERY pose, from the solved kinematics
    if final_poses is None and final_error is None:
        try:
            tracked = list(zip(sol.thetas, sol.qs)) if problem.platform_poses else sol.thetas
            final_poses = analyzer.analyze_design(design, tracked=tracked)
        except KinematicsError as exc:
            final_error = str(exc)
    objective, active = None, []
    if final_poses is not None:
        labels = pose_entry_labels(problem.objective, nlp.na, problem.n_poses)
        entries = pose_maxima(problem, analyzer, nlp.block, design, final_poses)
        objective, active = Epigraph.invert(entries.ravel(), labels)
    return DesignOutcome(nlp, sol, final_poses, final_error, objective, active, time.perf_counter() - t0, rounds)
