"""A Pareto front end to end: its options checked, the points run (:mod:`.pareto_run`),
dominated points, the knee and non-convex stretches marked (:mod:`..output.pareto_report`),
and the run's main Result: the knee's point re-solved in this process from the knee's own
design and configurations (an epsilon-constraint solve started at its optimum: a few
iterations), built like any optimisation's Result from the file's initial design's analysis,
so result.json's objective.final and design.final are the knee's.  Without a knee (2
points, or every interior point on the anchors' line) it is anchor 1 (objective 1 alone);
with two equal kinds the front is that one point.  Writing is the API's business
(:func:`casadi_pm.api.pareto`, :func:`write_pareto_files`)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..design import pareto as front
from ..errors import ProblemError
from ..output.pareto_report import ParetoFront, mark, plot_pareto, render_markdown
from ..results import build
from .pareto_run import ANCHORS, INTERIOR, METHODS, Job, point_problem, run_front, solve_point
from .tasks import analyzer_for


def check_method(method) -> str:
    """``method``: one of :data:`.pareto_run.METHODS` (ProblemError naming --pareto-method)."""
    if method not in METHODS:
        raise ProblemError("pareto-method", f"expected one of {', '.join(METHODS)}, found {str(method)[:40]!r}")
    return method


def check_three(kinds, method) -> None:
    """Three objectives only by normal boundary intersection (its simplex of beta), all different."""
    if len(kinds) != 3:
        return
    if method != "nbi":
        raise ProblemError(
            "pareto",
            f"{','.join(kinds)}: three objectives are computed by normal boundary intersection only (the simplex "
            "of beta; an epsilon grid would hold infeasible corners): add --pareto-method nbi",
        )
    if len(set(kinds)) != 3:
        raise ProblemError("pareto", f"{','.join(kinds)}: three objectives must be three different kinds")


def check_pareto(problem, kinds, points) -> tuple:
    """(kinds, points) checked against ``problem`` before any solve (ProblemError, key path named)."""
    kinds = front.check_kinds(kinds)
    points = front.check_points(points)
    if not problem.design:
        raise ProblemError("design", "no design variables: a Pareto front needs at least one under design")
    if problem.workspace_box is not None:
        raise ProblemError(
            "workspace.box",
            "a Pareto front is solved on a grid or list of poses; the box's exchange does not carry the "
            "epsilon constraint: use a grid workspace",
        )
    if "compliance" in kinds and problem.stiffness is None:
        raise ProblemError("stiffness", "the compliance objective needs the legs' stiffness (stiffness: {leg: ...})")
    if "force" in kinds and not (np.any(problem.load.force) or np.any(problem.load.moment)):
        raise ProblemError("load", "the force objective needs a load (load: {force: [...], moment: [...]}), found none")
    if "dynamic_force" in kinds:  # the samples' Newton-Euler wrenches (precision/dynamics.py)
        pair = ",".join(kinds)
        if problem.trajectory_times is None:
            raise ProblemError(
                "pareto",
                f"{pair}: dynamic_force is the leg forces along a timed trajectory, and this workspace has none: "
                "give workspace.trajectory with duration, or pair other kinds",
            )
        if problem.payload is None:
            raise ProblemError("pareto", f"{pair}: dynamic_force needs the moving mass: add payload: {{mass, ...}}")
    return kinds, points


def objective_units(problem, kinds) -> list:
    """What each kind's value is, with its unit (pareto.md's and pareto.png's axis labels):
    :func:`front_label` of each kind."""
    return [front_label(problem, k) for k in kinds]


def front_label(problem, kind: str) -> str:
    """What the front's value of ``kind`` is: the max over every pose of which entries, with the unit."""
    from ..design.scaling import ANGLE, MixedDimension, dimensions

    o, u = problem.objective, problem.units
    rows = ",".join(r for r in o.rows)
    if kind == "force":
        return "max |F_i| driving force of the actuators under the load [N]"
    if kind == "dynamic_force":
        return "max |f_i| dynamic leg force along the trajectory [N]"
    if kind == "compliance":
        rot = " (rotations x characteristic length)" if set(o.rows) - {"X", "Y", "Z"} else ""
        return f"max |deflection ({rows})| of P under the payload{rot} [{u.length}]"
    try:
        dims = {dimensions(problem)[n] for n in problem.actuators}
    except (MixedDimension, KeyError):
        dims = set()
    unit = ""
    if dims == {ANGLE}:
        unit = f" [{u.length}/{u.angle}]"
    elif dims and ANGLE not in dims:
        unit = f" [{u.length}/{u.length}]"
    rot = " (orientation rows x characteristic length)" if set(o.rows) - {"X", "Y", "Z"} else ""
    return f"max |d({rows})/dq_i| over rows and actuators{rot}{unit}"


METHOD_TEXT = {
    "epsilon": "epsilon constraint: min objective 1 s.t. max |objective-2 entries| <= eps at every pose",
    "nbi": "normal boundary intersection (Das & Dennis 1998): max t s.t. Phi beta + t n = F(x) - F*, "
    "F* the utopia point, Phi the shifted pay-off matrix of the anchors, n = -Phi e the quasi-normal; as "
    "min objective 1 s.t. max |objective-2 entries| <= a + c objective 1 at every pose (with three objectives "
    "objective 3 bounded likewise, design/nbi.py)",
}


def run_pareto(problem, kinds, points, workers=None, scheduler=None, max_iter=None, progress=None, method="epsilon"):
    """The Result of the front's main point with ``result.pareto`` set (module docstring)."""
    t0 = time.perf_counter()
    run = run_front(problem, kinds, points, workers, scheduler, max_iter, progress, method)
    knee, bumps = mark(run.points, kinds)
    notes = list(run.notes)
    if len(set(kinds)) == 1:
        notes.append(f"both objectives are {kinds[0]}: the front is one point, its optimum")
    if len(kinds) == 3:
        notes.append(
            f"three objectives: {len(run.points)} points, the simplex lattice of beta with at most {points} points "
            "(anchors at its corners); no knee and no non-convexity marks (those are drawn against the anchors' "
            "line of a two-objective front)"
        )
    if knee is not None and _beyond_line(run.points, kinds, knee):
        notes.append(
            f"the knee (point {knee}) lies on the far side of the anchors' line from the ideal point (the front is "
            "concave there): it is where the front bends most, not a compromise better than the line through the "
            "anchors"
        )
    chosen = knee if knee is not None else (0 if run.points and run.points[0].success else None)
    if chosen is None:
        main = "none: anchor 1 failed; the result is the analysis of the initial design"
    elif knee is not None:
        main = f"the knee, point {knee}, re-solved in this process from its own design (iterations in solver)"
    else:
        why = (
            "two equal kinds"
            if len(set(kinds)) == 1
            else (
                "three objectives: no knee" if len(kinds) == 3 else "no knee (no interior point off the anchors' line)"
            )
        )
        main = f"anchor 1, point 0 ({why}), re-solved in this process from its own design"
    pf = ParetoFront(
        kinds=list(kinds),
        units=objective_units(problem, kinds),
        points_asked=points,
        points=run.points,
        knee=knee,
        main=main,
        engine=run.engine,
        workers=run.workers,
        wall_s=run.wall_s,
        non_convex=bumps,
        method=METHOD_TEXT[method],
        notes=notes,
        incomplete=run.incomplete,
    )
    result = _main_result(problem, kinds, run, chosen, t0)
    result.pareto = pf
    return result


def _beyond_line(points, kinds, k) -> bool:
    """Point ``k`` above the anchors' line in the normalised objectives (anchors at (0, 1), (1, 0))."""
    from ..output.pareto_report import values_of

    v = values_of(points, kinds)
    z = front.normalised(v, v[0], v[-1])
    return bool(z[k].sum() > 1 + 1e-9)


def _main_result(problem, kinds, run, chosen, t0):
    base = front.with_kind(problem, kinds[0])
    analyzer = analyzer_for(base)
    p0 = np.asarray(problem.design_initial, float)
    initial = analyzer.analyze_design(p0)
    if chosen is None:
        return build.analysis_result(base, analyzer, initial, p0)
    point = run.points[chosen]
    role = point.role if point.role in ANCHORS else INTERIOR
    job = Job(point.index, role, point.eps, point.slope, point.beta, None, point.eps_3, point.slope_3)
    rec, _, outcome = solve_point(
        problem, kinds, job, list(point.design.values()), run.tracked[chosen], keep=True, max_iter=None
    )
    if outcome is None:  # the re-solve raised: the analysis of the initial design, and why
        result = build.analysis_result(base, analyzer, initial, p0)
        run.notes.append(f"the main point's re-solve failed: {rec.error}")
        return result
    return build.optimization_result(
        point_problem(problem, kinds, job), analyzer, initial, outcome, time.perf_counter() - t0
    )


def summary_lines(pf: ParetoFront) -> list:
    ok = sum(p.success for p in pf.points)
    lines = [
        f"pareto front {' / '.join(pf.kinds)}: {len(pf.points)} points ({ok} converged), {pf.engine}, "
        f"{pf.wall_s:.1f} s",
        f"main result: {pf.main}",
    ]
    for p in pf.points:
        o = p.objectives or {}
        marks = [m for m, on in (("knee", p.knee), ("dominated", p.dominated), ("non-convex", p.non_convex)) if on]
        vals = ", ".join(f"{k} {o[k]:.6g}" for k in pf.kinds) if o else (p.error or "no values")
        lines.append(
            f"  point {p.index} ({p.role}): {p.status or 'failed'}, {vals}"
            + (f" [{', '.join(marks)}]" if marks else "")
        )
    lines += pf.notes
    return lines


def write_pareto_files(result, problem, outdir: Path, pool) -> list:
    """pareto.md and (with a figure ``pool``) pareto.png into ``outdir`` (the staging folder of
    the run's output set); the names of the figures."""
    from ..atomic import write_atomic

    pf = result.pareto
    write_atomic(outdir / "pareto.md", render_markdown(pf, problem))
    if pool is None:
        return []
    pool.draw(plot_pareto, outdir / "pareto.png", pf, f"{problem.name}: Pareto front {' / '.join(pf.kinds)}")
    return ["pareto.png"]
