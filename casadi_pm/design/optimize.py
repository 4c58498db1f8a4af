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
from .frequency_start import CONTINUE_BELOW, continuation_bounds, first_frequencies, with_min_frequency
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
    # the relaxed min_frequency solves before this one (design/frequency_start.py): bound (Hz),
    # status, iterations, whether its design was carried on
    continuation: Optional[List[dict]] = None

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
    outcome = _solve(problem, analyzer, initial_poses, quiet, max_iter, stop_when)
    failed = not outcome.solution.success and outcome.solution.status != "User_Requested_Stop"
    steps = _continuation(problem, analyzer, initial_poses) if failed else []
    if steps:  # min_frequency from a start below it, not solved at once: the bound raised in steps
        outcome = _continued(problem, analyzer, initial_poses, steps, outcome, quiet, max_iter, stop_when)
    outcome.wall_s = time.perf_counter() - t0
    return outcome


def _continued(problem, analyzer, initial_poses, steps, direct, quiet, max_iter, stop_when) -> DesignOutcome:
    """The continuation of design/frequency_start.py after the ``direct`` solve failed: the
    relaxed bounds ``steps``, then the file's, each from the last converged design.  The last
    solve's outcome is returned whether it converged or not (the ``direct`` one is only what
    started the continuation), with every step recorded and each converged step's design."""
    done: List[dict] = []
    start, poses = problem, initial_poses
    for f in steps:
        out = _solve(with_min_frequency(start, f), analyzer, poses, quiet, max_iter, stop_when)
        carried = bool(out.solution.success and out.final_poses is not None)
        done.append(
            {
                "min_frequency": f,
                "status": out.solution.status,
                "iterations": out.solution.iterations,
                "carried_on": carried,
            }
        )
        if carried:
            done[-1]["design"] = _clipped(problem, out.design)  # a design meeting this lower bound
            start, poses = start.with_design(done[-1]["design"]), out.final_poses
        else:
            # a relaxed bound already out of reach: the higher ones and the file's are not tried
            # (a new user's 2000 Hz from a 67 Hz start solved two more failing steps and the
            # file's bound, 200 iterations each, 11.5 min in all); this step is the last solve
            done[-1]["stopped_here"] = True
            outcome = out
            outcome.continuation = done
            return outcome
    outcome = _solve(start, analyzer, poses, quiet, max_iter, stop_when)
    if not outcome.solution.success:
        # the last solve, at the file's bound, is what the results report (its status, its last
        # iterate and the violations it has: the report says "the solver line above is the last
        # solve"); a new user's trial found the direct solve's 300-iteration iterate reported
        # instead, while the steps' last converged design (recorded here) met a lower bound
        done.append(
            {
                "min_frequency": problem.constraints.min_frequency,
                "status": outcome.solution.status,
                "iterations": outcome.solution.iterations,
                "carried_on": False,
            }
        )
    outcome.continuation = done
    return outcome


def _clipped(problem, design) -> dict:
    return {d.name: min(max(float(v), d.lower), d.upper) for d, v in zip(problem.design, design)}


def _continuation(problem, analyzer, initial_poses) -> List[float]:
    """The relaxed min_frequency bounds to solve first (design/frequency_start.py), or none."""
    f_min = problem.constraints.min_frequency
    if f_min is None or not problem.solver.frequency_continuation:
        return []
    firsts = first_frequencies(problem, analyzer, problem.design_initial, initial_poses)
    f0 = float(np.min(firsts))
    return continuation_bounds(f0, f_min) if f0 < f_min * CONTINUE_BELOW else []


def _solve(problem, analyzer, initial_poses, quiet, max_iter, stop_when) -> DesignOutcome:
    """One solve of ``problem`` from its initial design and the analysed ``initial_poses``."""
    t0 = time.perf_counter()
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
