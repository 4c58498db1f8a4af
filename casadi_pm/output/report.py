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

import math
from typing import Any

import numpy as np

from ..results.types import EulerAngles, PoseDesign, PoseFailure, Result, SingularPose
from ..results.units import with_unit
from .active_report import active_summary, actuator_unit
from .box_report import box_paragraph
from .dynamics_report import report_lines as dynamics_lines
from .load_report import report_lines as load_lines
from .precision_report import report_lines as precision_lines

SHOWN_POSES = 10
SHOWN_VIOLATIONS = 12


def _num(v) -> str:
    return "-" if v is None else f"{v:.6g}"


def vector_text(v) -> str:
    """``(0.1, 0, 1.2)``: a point, round-off below 1e-12 shown as 0."""
    return "(" + ", ".join(f"{float(x) if abs(float(x)) > 1e-12 else 0.0:.4g}" for x in v) + ")"


def point_text(v, unit: str) -> str:
    """``(17, -17, 91.5) mm``: a point with its length unit."""
    return with_unit(vector_text(v), unit)


def _deg(a) -> str:
    d = math.degrees(float(a))
    return f"{d if abs(d) > 1e-9 else 0.0:.4g}"  # round-off of an angle that is zero reads as 0


def euler_text(e: EulerAngles) -> str:
    """``Euler zyx (phi, psi, theta) = (90, 0, 0) deg``."""
    return f"Euler {e.convention} (phi, psi, theta) = ({', '.join(_deg(a) for a in (e.phi, e.psi, e.theta))}) deg"


def design_unit(result: Result, name: str) -> str:
    """The unit ``name``'s values are written in ("" a pure number or not known)."""
    return (result.design.units or {}).get(name, "")


def design_value(result: Result, name: str, v) -> str:
    """``60 mm``: a design value with its unit."""
    return with_unit(_num(v), design_unit(result, name))


def _severity(v) -> float:
    """How far a violation is from its limit (closure and pose errors: their size)."""
    return abs(v.value - v.limit)


def _listing(items, total_key) -> list:
    """Sub-bullets: every violation when there are few, else per kind the count and the worst."""
    if len(items) <= SHOWN_VIOLATIONS:
        return [f"  - {v.message}" for v in items]
    lines = []
    for kind in dict.fromkeys(v.kind for v in items):
        group = [v for v in items if v.kind == kind]
        worst = max(group, key=_severity)
        poses = len({v.pose for v in group})
        lines.append(f"  - {kind}: {len(group)} violation(s) at {poses} pose(s); the worst: {worst.message}")
    lines.append(f"  - every one is listed in result.json ({total_key})")
    return lines


NEAR_BOUND_SHARE = 0.01  # a final value this close to a bound, as a share of the range, is named


def _near_bounds(result) -> list:
    """'name = v (0.09 % of the range below its upper bound 120)' per final value near a bound
    but not on it (those are in diagnostics.on_bounds); the trial's 119.897 of 120 was silent."""
    des = result.design
    if des is None or not des.final or not des.bounds:
        return []
    on = {h.name for h in (result.diagnostics.on_bounds.get("final") or [])} if result.diagnostics else set()
    out = []
    for name, v in des.final.items():
        lo, hi = des.bounds.get(name, [float("-inf"), float("inf")])
        if name in on or not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
            continue
        gap, side, limit = min((v - lo, "above its lower", lo), (hi - v, "below its upper", hi))
        if 0 < gap <= NEAR_BOUND_SHARE * (hi - lo):
            out.append(
                f"{name} = {design_value(result, name, v)} ({gap / (hi - lo):.2%} of the range {side} bound "
                f"{design_value(result, name, limit)})"
            )
    return out


def warnings(result: Result) -> list:
    """The bullet lines of the report's opening section (empty when there is nothing to flag)."""
    d, o, s = result.diagnostics, result.objective, result.solver
    out: list = []
    if d is None:
        return out
    if s is not None and not s.success:
        head = (
            f"- **IPOPT did not converge** (status {s.status}, max constraint violation "
            f"{s.max_constraint_violation:.2e}); the final design is IPOPT's last iterate."
        )
        last = d.last_iterate_violations or []
        if last:
            out += [head + " Constraints violated there:", *_listing(last, "diagnostics.last_iterate_violations")]
        elif d.final_violations:  # constraints the last-iterate check does not cover (e.g. the load limits)
            kinds = sorted({v.kind for v in d.final_violations})
            out.append(head + f" The final design violates {', '.join(kinds)} (listed below).")
        else:
            out.append(
                head + " No checked constraint (closure, pose, stroke, interference, joint limits, joint cones, "
                "leg clearance) is "
                "violated there by more than 1e-8: the solver stopped on its iteration limit or "
                "tolerance, not on infeasibility."
            )
        limits = d.last_iterate_at_limits or []
        if limits:
            out += [
                "- Limits the last iterate sits on (IPOPT keeps these bounds exactly, so a stroke or joint "
                "limit that cannot be met shows up as a violated pose or closure equation above):",
                *_listing(limits, "diagnostics.last_iterate_at_limits"),
            ]
    if o.final_error:
        out.append(f"- **The final design could not be analysed**: {o.final_error}")
    before = "Before the solve" if result.optimized else "Before the analysis"
    for line in d.before_solve or []:  # the checks before the solve (printed on stderr then)
        out.append(f"- **{before}**: {line}")
    search = getattr(result, "search", None)
    if search is not None:
        # the best task is re-run from ITS start (a point of the search), so "initial" is not the
        # file's design and "worse than the start" compares with a random point (the trial's report
        # said "worse than the start: 0.73 -> 1.22" against a file start at 4.44)
        what = (
            "the search's best design on the box's start poses, from which the box exchange went on"
            if result.workspace_box
            else "the start of the search's best task"
        )
        out.append(
            f"- The 'initial' design in this report is {what} ({search.final}), "
            "not the file's design; search.md lists every start and the optima they reached."
        )
    elif getattr(result, "pareto", None) is not None:  # the main point of a Pareto front
        pf: Any = result.pareto  # a ParetoFront (output/pareto_report.py)
        out.append(
            f"- This is one point of a Pareto front {pf.kinds[0]} / {pf.kinds[1]}: {pf.main}; its objective is "
            f"{pf.kinds[0]} under the bound on {pf.kinds[1]} (pareto.md lists every point)."
        )
    elif d.worse_than_start:
        line = f"- **The result is worse than the start**: objective {o.initial:.6g} -> {_num(o.final)}."
        if d.initial_violations:  # an infeasible start is no fair comparison: the constraints cost precision
            line += " The start violates constraints (below), so the optimum may be worse than it."
        out.append(line)
    for tag, hits in d.on_bounds.items():
        if hits:
            names = ", ".join(
                f"{h.name} = {design_value(result, h.name, h.value)} (on its {h.bound} bound "
                f"{design_value(result, h.name, h.limit)})"
                for h in hits
            )
            if tag == "final":
                feasible = (s is None or s.success) and not d.final_violations
                out.append(
                    f"- Design variables that ended on their bounds (final design): {names}. "
                    + (
                        "The bound is active: widening it may improve the objective."
                        if feasible
                        else "The final design is not a feasible optimum (see above): resolve that first."
                    )
                )
            else:
                out.append(f"- Design variables that start on their bounds (initial design): {names}.")
    near = _near_bounds(result)
    if near:
        out.append(
            f"- Design variables that ended near a bound (within {NEAR_BOUND_SHARE:.0%} of their range, not on it): "
            + ", ".join(near)
            + ". Likely held by that bound: widening it may improve the objective."
        )
    if d.initial_violations:
        kinds = sorted({v.kind for v in d.initial_violations})
        strokes = [v for v in d.initial_violations if v.kind == "stroke"]
        head = f"- **The initial design violates constraints** ({', '.join(kinds)})"
        if strokes:
            legs, at = len({v.what for v in strokes}), len({v.pose for v in strokes})
            head += (
                f"; **{len(strokes)} leg value(s) outside the stroke** ({legs} leg(s) at {at} pose(s); "
                "a leg at a pose counts once)"
            )
        out += [head + ":", *_listing(d.initial_violations, "diagnostics.initial_violations")]
    if d.final_violations:
        out += [
            "- **The final design violates constraints**:",
            *_listing(d.final_violations, "diagnostics.final_violations"),
        ]
    for line in d.precision_warnings or ():
        out.append(f"- **Error budget:** {line}.")
    recorded = [(k, result.poses[k - 1].initial) for k in d.singular_poses]
    singular = [(k, rec) for k, rec in recorded if isinstance(rec, SingularPose)]
    if singular:
        out.append(
            f"- **{len(singular)} singular pose(s), not analysed** (dF/dtheta near-singular: no platform "
            f"Jacobian there); the other poses are analysed; optimising from this design is refused until "
            f"they are moved or removed:"
        )
        out += [
            f"  - pose {k} at P = {point_text(rec.point, result.units)}, {euler_text(rec.euler)}: "
            f"condition {rec.condition:.3g}"
            for k, rec in singular[:SHOWN_VIOLATIONS]
        ]
        if len(singular) > SHOWN_VIOLATIONS:
            out.append(
                f"  - ... and {len(singular) - SHOWN_VIOLATIONS} more in result.json (diagnostics.singular_poses)"
            )
    return out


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
    if c is None or (c.joint_cones is None and c.leg_clearance is None):
        return []
    tags = ["final", "initial"] if result.optimized else ["initial"]
    lines = []
    for tag in tags:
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


def _pose_line(k, pose, optimized, unit="", length="") -> str:
    """One pose: its actuator values (``q``: the pose's own when it gives them, else those the
    inverse kinematics reached; after an optimisation the final design's, the initial ones
    beside them when they differ), its modes and objective."""
    ini = pose.initial
    u = f" {unit}" if unit else ""
    q = _q_text(pose.q) + u
    if isinstance(ini, SingularPose):
        return f"Pose {k}: singular, not analysed: q = {q} reached by inverse kinematics; {ini.error}"
    mi = ini.selected
    where = f"P = {point_text(mi.platform_point, length)}, {euler_text(mi.euler)}"
    if not optimized:
        return (
            f"Pose {k}: q = {q}; {len(ini.modes)} mode(s) found; selected-mode objective {mi.objective:.6f}; "
            f"{where}; cond(dF/dtheta) {mi.closure_condition:.1f}; closure residual {mi.closure_residual:.1e}."
        )
    if isinstance(pose.final, PoseFailure) or not isinstance(pose.final, PoseDesign):
        err = pose.final.error if isinstance(pose.final, PoseFailure) else "not analysed"
        return f"Pose {k}: q (initial design) = {q}; final analysis failed: {err}"
    mf = pose.final.selected
    q_final = np.array([float(v) for v in mf.actuators.values()])
    q_initial = np.asarray(pose.q, float).ravel()
    if q_final.shape == q_initial.shape and np.allclose(q_final, q_initial, rtol=1e-12, atol=0):
        q = f"q = {_q_text(q_initial)}{u} (both designs)"
    else:
        q = f"q final = {_q_text(q_final)}{u} (initial {_q_text(q_initial)})"
    final_modes = pose.final.enumeration.get("method") or f"{len(pose.final.modes)} found"
    return (
        f"Pose {k}: {q}; modes found initial {len(ini.modes)}, final: {final_modes}; selected-mode "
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
                + ", ".join(f"[{lo:g}, {hi:g}]" for lo, hi in result.constraints.stroke)
                + (f" ({actuator_unit(result)})." if actuator_unit(result) else "."),
                "",
            ]
    for k, pose in enumerate(result.poses[:SHOWN_POSES]):
        lines.append(_pose_line(k + 1, pose, result.optimized, actuator_unit(result), result.units))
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
