"""The lines ``pm-optimize`` prints of a result: the analysis (modes, Jacobians, the objective),
the optimisation (IPOPT's status, the design's moves), the report's warnings as plain lines,
and why a solve stopped.  The command line (:mod:`casadi_pm.cli.optimize`) decides what to print when;
this module only says it."""

from __future__ import annotations

import sys
from typing import Optional

import numpy as np

from ..results.types import PoseDesign, Result, SingularPose

# What stopped IPOPT, in a sentence, for the line on stderr of a run that did not converge
STOP_REASONS = {
    "Maximum_WallTime_Exceeded": "the wall-time limit solver.max_wall_time = {wall:g} s was reached",
    "Maximum_CpuTime_Exceeded": "the CPU-time limit was reached",
    "Maximum_Iterations_Exceeded": "the iteration limit {iters} was reached (solver.max_iter or --max-iter)",
    "Infeasible_Problem_Detected": "the constraints look infeasible (the final design's violations, listed "
    "with the warnings and in report.md, say which: check constraints.stroke, joint_cones, leg_clearance, "
    "joint_limits, interference.d_min, max_leg_force and max_deflection against the poses)",
    "Restoration_Failed": "IPOPT could not find a feasible point near its iterate (restoration failed)",
    "Search_Direction_Becomes_Too_Small": "the steps became too small to make progress",
    "Diverging_Iterates": "the iterates diverged",
    "Invalid_Number_Detected": "a function gave NaN or inf at an iterate (a singular configuration?)",
    "Error_In_Step_Computation": "the linear solver failed (a singular KKT matrix)",
    "Not_Enough_Degrees_Of_Freedom": "there are more equality constraints than variables",
}


def stop_reason(result: Result, problem, max_iter) -> str:
    """One line: why a solve did not converge."""
    s = result.solver
    if s is None:
        return "no solve"
    if s.success:
        return f"IPOPT finished ({s.status}) but the final design could not be analysed: {result.objective.final_error}"
    iters = problem.solver.max_iter if max_iter is None else max_iter
    why = STOP_REASONS.get(s.status, "see solver.status in result.json and report.md")
    return f"IPOPT stopped after {s.iterations} iterations: {s.status}, " + why.format(
        wall=problem.solver.max_wall_time, iters=iters
    )


def _fmt(v):
    return np.array2string(np.asarray(v, float), precision=5, suppress_small=True, max_line_width=120)


def describe_enumeration(en: dict, n_modes: int) -> str:
    """One line on how the modes of a pose were found, and whether the count is certified."""
    method = en.get("method")
    if method == "homotopy":
        word = "certified" if en.get("certified") else "NOT certified"
        return (
            f"{n_modes} assembly modes: every solution by homotopy ({en['complex']} complex, {en['real']} real, "
            f"{en['infinity']} at infinity, {en['failed_paths']} failed; count {word})"
        )
    if method == "polynomial":
        word = "certified" if en.get("certified") else "NOT certified"
        return (
            f"{n_modes} assembly modes: every solution of the {en['polynomial']} polynomial ({en['complex']} "
            f"complex, {en['real']} real; count {word}"
            + (f"; multi-start added {en['multistart_added']}" if "multistart_added" in en else "")
            + ")"
        )
    if method == "multi-start":
        return (
            f"{n_modes} assembly modes found by multi-start ({en['starts']} starts, seed {en['seed']}, "
            f"{en['converged']} converged; count not certified"
            + (f": {en['not_certified']}" if "not_certified" in en else "")
            + ")"
        )
    if "target_point" in en:
        return f"solved by {method} for the platform point {_fmt(en['target_point'])}"
    return f"{n_modes} mode(s), {method}"


def print_analysis(result: Result, out=None) -> None:
    from ..output.active_report import actuator_display
    from ..output.report_text import design_value

    out = out or sys.stdout
    scale, q_unit = actuator_display(result)  # rotary actuators of a degree file in degrees

    def w(s=""):
        print(s, file=out)

    o = result.objective
    w(f"problem {result.problem}  (objective: {o.kind}, rows {o.rows})")
    w(f"evaluation: {result.evaluation.kinematics}")
    w(
        "design: "
        + (
            ", ".join(f"{k} = {design_value(result, k, v)}" for k, v in result.design.initial.items())
            or "(fixed geometry)"
        )
    )
    shown = 5
    for k, pose in enumerate(result.poses[:shown]):
        info = pose.initial
        if isinstance(info, SingularPose):
            w(f"pose {k + 1}: singular, not analysed: {info.error}")
            continue
        en = info.enumeration
        w(f"pose {k + 1}: q = {_fmt(np.asarray(pose.q, float) * scale)}" + (f" {q_unit}" if q_unit else ""))
        w(f"  {describe_enumeration(en, len(info.modes))}; selected mode {info.selected_mode}")
        for i, m in enumerate(info.modes):
            mark = "*" if i == info.selected_mode else " "
            w(
                f"  {mark} mode {i}: P = {_fmt(m.platform_point)}  objective {m.objective:.6f}  "
                f"residual {m.closure_residual:.1e}  cond(dF/dtheta) {m.closure_condition:.1f}"
            )
        w(f"  platform Jacobian of the selected mode (rows X Y Z phi psi theta, columns q1..q{len(pose.q)}):")
        for row in np.asarray(info.selected.jacobian):
            w("    " + _fmt(row))
    if len(result.poses) > shown:
        w(f"... {len(result.poses) - shown} more poses in result.json")
    w(f"objective (initial design): {o.initial:.6f}")
    if (line := certificate_summary(result)) is not None:
        w(line)
    print_warnings(result, out)


def certificate_summary(result: Result) -> Optional[str]:
    """One line on the certificate over a box workspace: certified, or which constraints it
    disproved and how much of the box (None without a certificate)."""
    cert = result.certificate
    if cert is None:
        return None
    if cert.certified:
        if cert.not_covered:
            return (
                f"certificate over the box: certified (every property it covers proved; not covered, checked at "
                f"the box search's poses only: {', '.join(cert.not_covered)}); "
                f"objective bound {cert.objective_bound:.6g}"
            )
        return (
            f"certificate over the box: certified (every property proved); objective bound {cert.objective_bound:.6g}"
        )
    bad = []
    for name, v in cert.verdicts.items():
        if v.status == "disproved":
            share = v.volume_shares.get("proved")
            bad.append(
                f"{name} disproved"
                + (
                    f" ({100 * v.sampled.share_violating:.3g} % of {v.sampled.samples} Sobol poses violate, "
                    f"worst {v.sampled.worst_violation:.4g} {v.sampled.worst_violation_unit})"
                    if v.sampled is not None
                    else ""
                )
                + (f", proved on {100 * share:.3g} % of the box" if share is not None else "")
            )
        elif v.status == "undecided":
            bad.append(f"{name} undecided")
    bound = "-" if cert.objective_bound is None else f"{cert.objective_bound:.6g}"
    why = "; ".join(bad) or "the objective is not proved"
    return f"certificate over the box: NOT certified (disproved or undecided): {why}; objective bound {bound}"


def print_warnings(result: Result, out=None) -> None:
    """The report's warnings (bounds, violated constraints, singular poses, ...) as plain lines."""
    from ..output.report_warnings import warnings

    for line in warnings(result):
        print(("warning: " + line[2:] if line.startswith("- ") else line).replace("**", ""), file=out or sys.stdout)


def print_optimization(result: Result, out=None) -> None:
    from ..output.report_text import design_unit
    from ..results.units import with_unit

    out = out or sys.stdout
    s, o = result.solver, result.objective
    assert s is not None and result.design.final is not None, "an optimisation result"
    print(f"evaluation: kinematics {result.evaluation.kinematics}; NLP {result.evaluation.nlp}", file=out)
    print(
        f"IPOPT: {s.status} after {s.iterations} iterations ({s.wall_s:.3f} s), "
        f"constraint violation {s.max_constraint_violation:.2e}",
        file=out,
    )
    for k, v in result.design.initial.items():
        unit = design_unit(result, k)
        print(f"  {k}: {v:.7g} -> {with_unit(f'{result.design.final[k]:.7g}', unit)}", file=out)
    fin = "-" if o.final is None else f"{o.final:.7g}"
    cert = result.certificate
    if cert is not None and cert.certified and cert.objective_pose_set is not None:
        fin += f" (the certified bound over the whole box; {cert.objective_pose_set:.7g} on the final pose set)"
    print(f"objective: {o.initial:.7g} -> {fin}; active: {', '.join(o.active_entries or []) or '-'}", file=out)
    if (line := certificate_summary(result)) is not None:
        print(line, file=out)
    final = result.poses[0].final
    if not isinstance(final, PoseDesign):
        print(f"final design could not be analysed: {o.final_error}", file=out)
    print_warnings(result, out)
