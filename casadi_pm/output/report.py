"""report.md: a short human summary of a result (reads the typed result only).

Written for an optimisation and for ``--analyze-only`` alike.  It opens with what a
designer must not miss (:class:`~.types.Diagnostics`): design variables on their bounds,
constraints the initial design violates (a leg outside its stroke, interference by the
paper's rule, a joint beyond its cone, leg bodies closer than the clearance), singular
poses named by their platform pose, whether the result is worse than the start, and,
when IPOPT failed, the constraints its last iterate still violates.  Then the design,
the objective with the worst pose (point and Euler angles),
accuracy, the interference tables (which tell "the rule does not apply: the axes meet
outside the legs" from a real small distance), the joint-cone and leg-clearance tables
(which constraints are active at the optimum) and the first poses.
"""

from __future__ import annotations

import numpy as np

from ..results.types import PoseDesign, PoseFailure, Result, SingularPose
from ..results.units import with_unit
from .active_report import active_summary, actuator_display, actuator_unit
from .box_report import box_paragraph
from .dynamics_report import report_lines as dynamics_lines
from .load_report import report_lines as load_lines
from .precision_report import report_lines as precision_lines
from .report_text import _num, design_unit, euler_text, point_text, vector_text
from .report_warnings import warnings

SHOWN_POSES = 10


def _design_table(result: Result) -> list:
    final, bounds = result.design.final, result.design.bounds or {}
    hits: dict = {}
    for tag, items in result.diagnostics.on_bounds.items() if result.diagnostics else ():
        for h in items:
            hits.setdefault(h.name, []).append(f"{tag} on {h.bound} bound")
    final_cell = "final | " if final is not None else ""
    head = "| design variable | unit | lower | initial | " + final_cell + "upper | note |"
    lines = [head, "|---" * (6 + (final is not None)) + "|"]
    for k, v in result.design.initial.items():
        lo, hi = bounds.get(k, (None, None))
        unit = design_unit(result, k) or ("-" if result.design.units is not None else "unknown")
        cells = [k, unit, _num(lo), _num(v)] + ([_num(final.get(k))] if final is not None else []) + [_num(hi)]
        cells.append(", ".join(hits.get(k, [])) or "")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _interference_table(inter, tag, rows_per_pose, unit="") -> list:
    lines = [
        f"Interference, {tag} design (d_min = {with_unit(_num(inter.d_min), unit)}; the paper's rule "
        f"re-evaluated in NumPy at every pose: the distance between two actuator axes counts only where their "
        f"common normal falls between the joint centres):",
        "",
        f"| pair | poses where the rule applies | smallest distance there [{unit}] | satisfied | poses where the rule "
        "does not apply |",
        "|---|---|---|---|---|",
    ]
    by_pair: dict = {}
    for k, rows in enumerate(rows_per_pose):
        for r in rows:
            by_pair.setdefault(tuple(r.pair), []).append((k + 1, r))
    for pair, items in by_pair.items():
        applies = [(k, r) for k, r in items if r.rule_applies]
        outside = [(k, r) for k, r in items if not r.rule_applies]
        if applies:
            kmin, rmin = min(applies, key=lambda item: item[1].distance)
            there = f"{rmin.distance:.6f} (pose {kmin})"
            bad = [k for k, r in applies if not r.satisfied]
            if inter.d_min is None:
                ok = "- (no d_min)"
            else:
                ok = "yes" if not bad else f"**NO** at {len(bad)} pose(s), first pose {bad[0]}"
        else:
            there, ok = "-", "- (rule never applies)"
        if outside:
            kout, rout = min(outside, key=lambda item: item[1].distance)
            far = f"{len(outside)}; the axes come closest ({rout.distance:.3g}, pose {kout}) outside the legs"
        else:
            far = "-"
        lines.append(f"| {pair[0]}-{pair[1]} | {len(applies)} of {len(items)} | {there} | {ok} | {far} |")
    return lines + [""]


def _poses_text(poses) -> str:
    if not poses:
        return "-"
    return f"{len(poses)} (first pose {poses[0]})"


def _cone_table(cones, tag, items) -> list:
    lines = [
        f"Joint cones, {tag} design (angle between the leg axis and the joint's mounting axis, re-evaluated in "
        f"NumPy by atan2 at every pose; at the limit: within {cones.tolerance_deg:g} deg):",
        "",
        "| joint | mounting axis | cone half-angle (deg) | largest angle (deg) | poses at the limit | poses beyond "
        "it |",
        "|---|---|---|---|---|---|",
    ]
    for c in items.joints:
        axis = cones.axes.get(c.joint, "normal")
        axis_text = axis if isinstance(axis, str) else vector_text(axis)
        bad = f"**{_poses_text(c.violated_poses)}**" if c.violated_poses else "-"
        lines.append(
            f"| {c.joint} | {axis_text} | {c.max_angle_deg:.6g} | {c.worst_angle_deg:.6g} (pose {c.worst_pose}) | "
            f"{_poses_text(c.active_poses)} | {bad} |"
        )
    return lines + [""]


def _angle_table(angles, tag, items) -> list:
    lines = [
        f"Joint ranges, {tag} design (each revolute joint's angle as the family defines it, re-evaluated in "
        f"NumPy at every pose; at the limit: within {angles.tolerance_deg:g} deg):",
        "",
        "| joint | DH variable | range (deg) | smallest (deg) | largest (deg) | poses at a limit | poses beyond |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in items.joints:
        bad = f"**{_poses_text(c.violated_poses)}**" if c.violated_poses else "-"
        lines.append(
            f"| {c.joint} | {c.dh_joint} | [{c.lower_deg:.6g}, {c.upper_deg:.6g}] | {c.smallest_deg:.6g} | "
            f"{c.largest_deg:.6g} | {_poses_text(c.active_poses)} | {bad} |"
        )
    return lines + [""]


def _clearance_table(lc, tag, items, units) -> list:
    bodies = ", ".join(f"{k} {v:g} {units}" for k, v in lc.bodies.items())
    lines = [
        f"Leg clearance, {tag} design (bodies: {bodies}; clearance {lc.clearance:g} {units}; smallest surface gap "
        f"of each pair's bodies, re-evaluated in NumPy at every pose; active: gap below clearance + "
        f"{lc.active_band:g}, the smoothing margin of the NLP row):",
        "",
        f"| pair | smallest gap [{units}] | closest bodies | poses active | poses below the clearance |",
        "|---|---|---|---|---|",
    ]
    for c in items.pairs:
        bad = f"**{_poses_text(c.violated_poses)}**" if c.violated_poses else "-"
        lines.append(
            f"| {c.pair[0]}-{c.pair[1]} | {c.smallest_gap:.6g} (pose {c.worst_pose}) | {'-'.join(c.bodies) or '-'} | "
            f"{_poses_text(c.active_poses)} | {bad} |"
        )
    return lines + [""]


def _active_lines(result: Result) -> list:
    """Which constraints are active (on their limit), final design first."""
    tags = ["final", "initial"] if result.optimized and result.design.final is not None else ["initial"]
    lines = []
    for tag in tags:
        summary = active_summary(result, tag)
        if summary:
            lines += [summary, ""]
    return lines


def _cone_and_clearance_lines(result: Result) -> list:
    """Joint-cone and leg-clearance tables (when the problem has them), final design first."""
    c = result.constraints
    if c is None or (c.joint_cones is None and c.leg_clearance is None and c.joint_angles is None):
        return []
    tags = ["final", "initial"] if result.optimized else ["initial"]
    lines = []
    for tag in tags:
        if c.joint_angles is not None and getattr(c.joint_angles, tag) is not None:
            lines += _angle_table(c.joint_angles, tag, getattr(c.joint_angles, tag))
        if c.joint_cones is not None and getattr(c.joint_cones, tag) is not None:
            lines += _cone_table(c.joint_cones, tag, getattr(c.joint_cones, tag))
        if c.leg_clearance is not None and getattr(c.leg_clearance, tag) is not None:
            lines += _clearance_table(c.leg_clearance, tag, getattr(c.leg_clearance, tag), result.units)
    return lines


def _worst_lines(result: Result) -> list:
    o = result.objective
    if not o.worst_pose:
        return []
    head = (
        "Worst pose of the precision measure max |dX/dq| (with the robust objective the error bound's worst "
        "poses are in the error budget below):"
        if o.kind == "robust"
        else "Worst pose (the one that sets the objective):"
    )
    lines = [head, ""]
    for tag, w in o.worst_pose.items():
        if w is None:
            continue
        orient = f", {euler_text(w.euler)}" if w.euler is not None else ""
        lines.append(f"- {tag} design: pose {w.pose} at P = {point_text(w.point, result.units)}{orient}: {w.value:.6f}")
    return lines + [""]


def _accuracy_lines(result: Result) -> list:
    if not result.accuracy:
        return []
    first = next(iter(result.accuracy.values()))
    u = result.units
    lines = [
        f"Accuracy over the {len(first.poses)} regular poses for an actuator resolution of "
        f"{with_unit(f'{first.actuator_resolution:g}', actuator_unit(result))} (worst case sum_i |J_ri| dq, "
        f"in {u}):",
        "",
        f"| design | X [{u}] | Y [{u}] | Z [{u}] | max cond(J) | closest to singularity: min sigma(dq/dx) |",
        "|---|---|---|---|---|---|",
    ]
    for tag, a in result.accuracy.items():
        w = a.worst_error_bound
        lines.append(
            f"| {tag} | {w['X'].value:.3g} | {w['Y'].value:.3g} | {w['Z'].value:.3g} | "
            f"{a.jacobian_condition['max']:.3g} (pose {a.jacobian_condition['pose']}) | "
            f"{a.closest_to_singularity['inverse_jacobian_sigma_min']:.3g} "
            f"(pose {a.closest_to_singularity['pose']}) |"
        )
    lines.append("")
    for tag, a in result.accuracy.items():
        worst = max(("X", "Y", "Z"), key=lambda ax: a.worst_error_bound[ax].value)
        at = a.worst_error_bound[worst]
        orient = f", {euler_text(at.euler)}" if at.euler is not None else ""
        lines.append(
            f"- {tag} design: largest position error bound {at.value:.3g} {u} ({worst}) at pose {at.pose}, "
            f"P = {point_text(at.point, u)}{orient}"
        )
    return lines + [""]


def _q_text(values) -> str:
    return "(" + ", ".join(f"{float(v):.6g}" for v in values) + ")"


def _count_word(en) -> str:
    """`` (count certified by ...)`` or `` (count not certified)`` of a pose's enumeration record."""
    method = (en or {}).get("method")
    if method in ("homotopy", "polynomial"):
        how = "homotopy" if method == "homotopy" else f"the {en.get('polynomial', '')} polynomial"
        word = "certified" if en.get("certified") else "NOT certified"
        return f" ({en.get('complex', '?')} complex solutions by {how}, count {word})"
    if method == "multi-start":
        return " (multi-start, count not certified)"
    return ""


def _pose_line(k, pose, optimized, unit="", length="", scale=1.0) -> str:
    """One pose: its actuator values (``q``: the pose's own when it gives them, else those the
    inverse kinematics reached; after an optimisation the final design's, the initial ones
    beside them when they differ), its modes and objective."""
    ini = pose.initial
    u = f" {unit}" if unit else ""
    q = _q_text(np.asarray(pose.q, float) * scale) + u
    if isinstance(ini, SingularPose):
        return f"Pose {k}: singular, not analysed: q = {q} reached by inverse kinematics; {ini.error}"
    mi = ini.selected
    where = f"P = {point_text(mi.platform_point, length)}, {euler_text(mi.euler)}"
    count = _count_word(ini.enumeration)
    if not optimized:
        return (
            f"Pose {k}: q = {q}; {len(ini.modes)} mode(s) found{count}; selected-mode objective {mi.objective:.6f}; "
            f"{where}; cond(dF/dtheta) {mi.closure_condition:.1f}; closure residual {mi.closure_residual:.1e}."
        )
    if isinstance(pose.final, PoseFailure) or not isinstance(pose.final, PoseDesign):
        err = pose.final.error if isinstance(pose.final, PoseFailure) else "not analysed"
        return f"Pose {k}: q (initial design) = {q}; final analysis failed: {err}"
    mf = pose.final.selected
    q_final = np.array([float(v) for v in mf.actuators.values()]) * scale
    q_initial = np.asarray(pose.q, float).ravel() * scale
    if q_final.shape == q_initial.shape and np.allclose(q_final, q_initial, rtol=1e-12, atol=0):
        q = f"q = {_q_text(q_initial)}{u} (both designs)"
    else:
        q = f"q final = {_q_text(q_final)}{u} (initial {_q_text(q_initial)})"
    final_modes = pose.final.enumeration.get("method") or f"{len(pose.final.modes)} found"
    return (
        f"Pose {k}: {q}; modes found initial {len(ini.modes)}{count}, final: {final_modes}; selected-mode "
        f"objective {mi.objective:.6f} -> {mf.objective:.6f}; final P = {point_text(mf.platform_point, length)}, "
        f"{euler_text(mf.euler)}; cond(dF/dtheta) {mi.closure_condition:.1f} -> {mf.closure_condition:.1f}; "
        f"closure residual {mf.closure_residual:.1e}."
    )


def _exchange_paragraph(rounds, box_rounds: int = 0) -> list:
    """One paragraph on an exchange solve (design/exchange.py): the rounds, their subsets and
    objectives; ``box_rounds`` > 1: it is the last of a box's solves (design/box_exchange.py)."""
    if not rounds:
        return []
    within = (
        f" This is the solve of the last of the {box_rounds} box rounds (each round's solve is under "
        "Continuous workspace below)."
        if box_rounds > 1
        else ""
    )
    parts = [
        f"round {r['round']}: {r['poses']} poses, {r['iterations']} iterations, objective "
        f"{_num(r['objective_start'])} -> {_num(r['objective'])}, {len(r['added'])} added"
        for r in rounds
    ]
    return [
        f"Solved by exchange (active poses, design/exchange.py): the NLP on a subset of the poses, grown "
        f"by the poses that beat its objective or violate a constraint at its optimum, in {len(rounds)} "
        f"round(s): {'; '.join(parts)}. The objective below is recomputed over every pose; the iterations "
        f"above are summed over the rounds." + within,
        "",
    ]


def _continuation_paragraph(steps) -> list:
    """One paragraph on min_frequency's continuation (design/frequency_start.py)."""
    if not steps:
        return []
    parts = [
        f"{r['min_frequency']:.6g} Hz: {r['status']}, {r['iterations']} iterations"
        + ("" if r["carried_on"] else " (not carried on)")
        for r in steps
    ]
    text = (
        f"The start is below constraints.min_frequency: solved first with the bound relaxed to the start's "
        f"first frequency and raised in steps, each warm-started from the last converged one ({'; '.join(parts)}); "
        + (
            f"the step at {steps[-1]['min_frequency']:.6g} Hz did not converge, so the higher bounds and the "
            "file's were not tried: the solver line above is that step's solve."
            if steps[-1].get("stopped_here")
            else "the solver line above is the last solve, at the file's bound."
        )
    )
    reached = [r for r in steps if r.get("design")]
    if reached and not steps[-1]["carried_on"]:
        last = reached[-1]
        values = ", ".join(f"{k} = {v:.6g}" for k, v in last["design"].items())
        text += (
            f"  That last solve did not converge; the last converged step meets min_frequency "
            f"{last['min_frequency']:.6g} Hz with {values} (the file's units; result.json solver.continuation)."
        )
    return [text, ""]


def _evaluation_lines(result: Result) -> list:
    """How the run was evaluated (result.json ``evaluation``, chosen by codegen/evaluation.py)."""
    ev = result.evaluation

    def code(path):
        return f" (`{path}`)" if path else ""

    text = f"Evaluation: kinematics {ev.kinematics}{code(ev.kinematics_path)}"
    if ev.nlp_path:
        text += f"; NLP {ev.nlp}{code(ev.nlp_path)}"
    return [text + ".", ""]


def render(result: Result, plots=()) -> str:
    """report.md of ``result``; ``plots``: file names written beside it (PNGs are embedded,
    view.html linked)."""
    o, s = result.objective, result.solver
    kind = "optimisation report" if result.optimized else "analysis report (initial design, not optimised)"
    lines = [f"# {result.problem}: {kind}", ""]
    if result.units_note:
        lines += [
            f"Units: {result.units_note}. Design values are as the file writes them.",
            "",
        ]
    warn = warnings(result)
    lines += ["## Warnings and diagnostics", ""]
    lines += warn or [
        "- None: no design variable on a bound, no constraint violated by the initial design"
        + (", IPOPT converged, the result is no worse than the start." if result.optimized else ".")
    ]
    lines.append("")
    if s is not None:
        lines += [
            f"Solver: IPOPT, status **{s.status}** (success: {s.success}), {s.iterations} iterations, "
            f"{s.wall_s:.3f} s in IPOPT, {s.total_wall_s:.2f} s from building the kinematics to the final "
            f"design's analysis{' (the box searches and the certificate included)' if result.workspace_box else ''}; "
            "reading the file, the checks before it and writing these files and figures are not counted; "
            "max constraint violation "
            f"{s.max_constraint_violation:.2e}, KKT stationarity {s.kkt_stationarity:.2e}.",
            "",
        ]
        lines += _exchange_paragraph(s.exchange, len(result.workspace_box.rounds) if result.workspace_box else 0)
        lines += _continuation_paragraph(s.continuation)
    lines += _evaluation_lines(result)
    lines += box_paragraph(result.workspace_box, result.units)
    lines += _design_table(result) + [""]
    if result.optimized:
        what = (
            "the largest worst-case error bound (geometric + actuator) over the poses; the NLP's epigraph "
            "variable t is that bound divided by the largest tolerance or resolution (design/robust.py)"
            if o.kind == "robust"
            else "the largest |dynamic leg force| (N) over the samples"
            if o.kind == "dynamic_force"
            else "max |entry|"
        )
        lines += [
            f"Objective ({_kind_rows(o)}): {what}: "
            f"{_num(o.initial)} -> {_num(o.final)} (epigraph slack t = {_num(o.final_epigraph_t)}).",
            "",
            "Active entries at the optimum: " + (", ".join(o.active_entries or []) or "-"),
            "",
        ]
    else:
        lines += [
            f"Objective ({_kind_rows(o)}) of the initial design: max |entry| {_num(o.initial)}.",
            "",
        ]
    lines += _active_lines(result)
    lines += _worst_lines(result)
    lines += _accuracy_lines(result)
    lines += precision_lines(result)  # the error budget of tolerances: (output/precision_report.py)
    lines += load_lines(result)  # stiffness and payload (results/loads.py)
    lines += dynamics_lines(result)  # a timed trajectory (results/dynamics.py)
    scale, q_unit = actuator_display(result)  # rotary actuators of a degree file in degrees
    if result.constraints is not None:
        inter = result.constraints.interference
        if inter.d_min is None:  # the rule's tables without a d_min only say where it would apply
            lines += ["Interference (constraints.interference): not set.", ""]
        else:
            lines += _interference_table(inter, "initial", inter.initial, result.units)
            if result.optimized and inter.final:
                lines += _interference_table(inter, "final", inter.final, result.units)
        lines += _cone_and_clearance_lines(result)
        if result.constraints.stroke:
            lines += [
                "Stroke limits: "
                + ", ".join(f"[{lo * scale:.6g}, {hi * scale:.6g}]" for lo, hi in result.constraints.stroke)
                + (f" ({q_unit})." if q_unit else "."),
                "",
            ]
    for k, pose in enumerate(result.poses[:SHOWN_POSES]):
        lines.append(_pose_line(k + 1, pose, result.optimized, q_unit, result.units, scale))
    if len(result.poses) > SHOWN_POSES:
        lines.append(f"... and {len(result.poses) - SHOWN_POSES} more poses in result.json.")
    lines.append("")
    for p in plots:
        if str(p).endswith(".html"):
            lines.append(
                f"Interactive 3D view (open in a browser, works offline with the plotly.min.js beside it): [{p}]({p})"
            )
        else:
            lines.append(f"![{p}]({p})")
    return "\n".join(lines) + "\n"


def _kind_rows(o) -> str:
    """``precision, rows X, Y, Z``; the dynamic-force kind's entries are leg forces: no rows."""
    if o.kind == "dynamic_force":
        return o.kind
    return f"{o.kind}, rows {', '.join(o.rows)}"
