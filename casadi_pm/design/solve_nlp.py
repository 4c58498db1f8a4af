"""One design NLP built and solved, on the dimensionless problem when the problem scales
(:mod:`.scaling`), on the file's problem otherwise; the solution handed back in the file's
units.  Shared by the whole-problem solve (:mod:`.optimize`) and each round of the
exchange solve (:mod:`.exchange`), which solves on a subset of the poses."""

from __future__ import annotations

import dataclasses
from typing import Optional, Sequence, Tuple

import numpy as np

from .nlp import DesignNLP, NLPSolution


def solve_design_nlp(
    problem,
    analyzer,
    design,
    configurations,
    scaled=None,
    subset: Optional[Sequence[int]] = None,
    quiet: bool = False,
    max_iter=None,
    solver_name: str = "design_nlp",
    stop_when=None,
) -> Tuple[DesignNLP, NLPSolution, float]:
    """(nlp, solution in the file's units, the start's epigraph t in the file's units).

    ``problem``: the file's problem (all poses); ``configurations``: the start's analysed
    configurations of the poses solved, in the file's units; ``subset``: 0-based indices of
    those poses (None: all); ``scaled``: a :class:`.scaling.ScaledDesign` or None;
    ``stop_when(design, t, violation)``: in the file's units, may stop IPOPT (the search's
    basin stop)."""
    design = np.asarray(design, float)
    sub = problem if subset is None else dataclasses.replace(problem, poses=tuple(problem.poses[k] for k in subset))
    kin = analyzer.kin
    if scaled is None:
        nlp = DesignNLP(sub, analyzer.functions, codegen=kin.codegen)
        x0 = nlp.pack(design, configurations, [kin.sensitivity(c.theta, c.q, design) for c in configurations])
        sol = nlp.solve(x0, quiet=quiet, max_iter=max_iter, solver_name=solver_name, stop_when=stop_when)
        return nlp, sol, float(x0[-1])
    if subset is None:  # the whole problem: the rounded start (the same bits in m and in mm)
        scaled_problem = scaled.problem
        start = scaled.start(problem, design, configurations)
    else:
        scaled_problem = dataclasses.replace(scaled.problem, poses=tuple(scaled.problem.poses[k] for k in subset))
        start = _plain_start(scaled, problem, design, configurations)
    nlp = DesignNLP(scaled_problem, scaled.functions, codegen=kin.codegen)
    nlp.backend += f"; solved dimensionless ({scaled.scaling.describe()})"
    x0 = nlp.pack(*start)
    in_file_units = None
    if stop_when is not None:  # the predicate speaks the file's units
        pf, of = scaled.scaling.factors(problem.design_names), scaled.scaling.objective_factor

        def in_file_units(design, t, viol):
            return stop_when(np.asarray(design) * pf, t * of, viol)

    sol = nlp.solve(x0, quiet=quiet, max_iter=max_iter, solver_name=solver_name, stop_when=in_file_units)
    return nlp, scaled.scaling.solution(sub, sol), float(x0[-1]) * scaled.scaling.objective_factor


def _plain_start(scaled, original, design, configurations):
    """The start divided by its units (:meth:`.scaling.ScaledDesign.divided`), not solved
    again: a subset's poses are not the scaled analyser's whole pose list."""
    p, confs = scaled.divided(original, design, configurations)
    return p, confs, [scaled.analyzer.kin.sensitivity(c.theta, c.q, p) for c in confs]
