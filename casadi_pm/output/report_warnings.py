"""The opening section of report.md, "Warnings and diagnostics": what a designer must not
miss, as bullets tagged by kind (:func:`flagged`).  The same words reach three readers: the
report, the command line's plain lines (cli/report.py) and, for the kinds that concern the
result (:data:`RESULT_WARNING_KINDS`), a Python caller as :class:`casadi_pm.ResultWarning`
(casadi_pm/api.py)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..results.types import PoseDesign, Result, SingularPose
from .report_text import _num, design_value, euler_text, point_text

SHOWN_VIOLATIONS = 12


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
    return [line for _, lines in flagged(result) for line in lines]


# the kinds of :func:`flagged` that concern the result a caller gets back: issued as
# :class:`casadi_pm.ResultWarning` by the API (casadi_pm/api.py); the others are notes
RESULT_WARNING_KINDS = (
    "not_converged",
    "final_unanalysed",
    "worse_than_start",
    "on_bounds",
    "infeasible_start",
    "final_violations",
    "singular_poses",
    "serial_singularity",
)

# cond(dX/dq) beyond this at a pose of the final design: the Jacobian has lost rank there (a
# column ~ 0, an arm stretched, a rod square to its rail), not merely mixed units of its rows
# (1e2-1e4 on the shipped problems); trial 13's Delta and 3-PRS optima sat at 2e11 and 4.5e10
SERIAL_CONDITION = 1e8


def _serial_singular(result) -> list:
    """(pose, cond(dX/dq)) of the poses where the design's selected mode (the final one after
    an optimisation) has a rank-deficient platform Jacobian."""
    out = []
    for k, pose in enumerate(result.poses, start=1):
        rec = pose.final if result.optimized and pose.final is not None else pose.initial
        if not isinstance(rec, PoseDesign):
            continue
        sv = np.linalg.svd(np.asarray(rec.selected.jacobian, float), compute_uv=False)
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
        if not cond <= SERIAL_CONDITION:
            out.append((k, cond))
    return out


def flagged(result: Result) -> list:
    """The report's opening section as (kind, lines): one bullet and its sub-bullets each."""
    d, o, s = result.diagnostics, result.objective, result.solver
    out: list = []
    if d is None:
        return out

    def add(kind: str, *lines: str) -> None:
        out.append((kind, list(lines)))

    if s is not None and not s.success:
        head = (
            f"- **IPOPT did not converge** (status {s.status}, max constraint violation "
            f"{s.max_constraint_violation:.2e}); the final design is IPOPT's last iterate."
        )
        last = d.last_iterate_violations or []
        if last:
            add(
                "not_converged",
                head + " Constraints violated there:",
                *_listing(last, "diagnostics.last_iterate_violations"),
            )
        elif d.final_violations:  # constraints the last-iterate check does not cover (e.g. the load limits)
            kinds = sorted({v.kind for v in d.final_violations})
            add("not_converged", head + f" The final design violates {', '.join(kinds)} (listed below).")
        else:
            add(
                "not_converged",
                head + " No checked constraint (closure, pose, stroke, interference, joint limits, joint cones, "
                "leg clearance) is "
                "violated there by more than 1e-8: the solver stopped on its iteration limit or "
                "tolerance, not on infeasibility.",
            )
        limits = d.last_iterate_at_limits or []
        if limits:
            add(
                "last_iterate_limits",
                "- Limits the last iterate sits on (IPOPT keeps these bounds exactly, so a stroke or joint "
                "limit that cannot be met shows up as a violated pose or closure equation above):",
                *_listing(limits, "diagnostics.last_iterate_at_limits"),
            )
    if o.final_error:
        add("final_unanalysed", f"- **The final design could not be analysed**: {o.final_error}")
    before = "Before the solve" if result.optimized else "Before the analysis"
    for line in d.before_solve or []:  # the checks before the solve (printed on stderr then)
        add("before_solve", f"- **{before}**: {line}")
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
        add(
            "note",
            f"- The 'initial' design in this report is {what} ({search.final}), "
            "not the file's design; search.md lists every start and the optima they reached.",
        )
    elif getattr(result, "pareto", None) is not None:  # the main point of a Pareto front
        pf: Any = result.pareto  # a ParetoFront (output/pareto_report.py)
        add(
            "note",
            f"- This is one point of a Pareto front {pf.kinds[0]} / {pf.kinds[1]}: {pf.main}; its objective is "
            f"{pf.kinds[0]} under the bound on {pf.kinds[1]} (pareto.md lists every point).",
        )
    elif d.worse_than_start:
        line = f"- **The result is worse than the start**: objective {o.initial:.6g} -> {_num(o.final)}."
        if d.initial_violations:  # an infeasible start is no fair comparison: the constraints cost precision
            line += " The start violates constraints (below), so the optimum may be worse than it."
        add("worse_than_start", line)
    for tag, hits in d.on_bounds.items():
        if hits:
            names = ", ".join(
                f"{h.name} = {design_value(result, h.name, h.value)} (on its {h.bound} bound "
                f"{design_value(result, h.name, h.limit)})"
                for h in hits
            )
            if tag == "final":
                feasible = (s is None or s.success) and not d.final_violations
                add(
                    "on_bounds",
                    f"- Design variables that ended on their bounds (final design): {names}. "
                    + (
                        "The bound is active: widening it may improve the objective."
                        if feasible
                        else "The final design is not a feasible optimum (see above): resolve that first."
                    ),
                )
            else:
                add("on_bounds", f"- Design variables that start on their bounds (initial design): {names}.")
    near = _near_bounds(result)
    if near:
        add(
            "near_bounds",
            f"- Design variables that ended near a bound (within {NEAR_BOUND_SHARE:.0%} of their range, not on it): "
            + ", ".join(near)
            + ". Likely held by that bound: widening it may improve the objective.",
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
        add("infeasible_start", head + ":", *_listing(d.initial_violations, "diagnostics.initial_violations"))
    if d.final_violations:
        add(
            "final_violations",
            "- **The final design violates constraints**:",
            *_listing(d.final_violations, "diagnostics.final_violations"),
        )
    for line in d.precision_warnings or ():
        add("error_budget", f"- **Error budget:** {line}.")
    recorded = [(k, result.poses[k - 1].initial) for k in d.singular_poses]
    singular = [(k, rec) for k, rec in recorded if isinstance(rec, SingularPose)]
    if singular:
        lines = [
            f"- **{len(singular)} singular pose(s), not analysed** (dF/dtheta near-singular: no platform "
            f"Jacobian there); the other poses are analysed; optimising from this design is refused until "
            f"they are moved or removed:"
        ]
        lines += [
            f"  - pose {k} at P = {point_text(rec.point, result.units)}, {euler_text(rec.euler)}: "
            f"condition {rec.condition:.3g}"
            for k, rec in singular[:SHOWN_VIOLATIONS]
        ]
        if len(singular) > SHOWN_VIOLATIONS:
            lines.append(
                f"  - ... and {len(singular) - SHOWN_VIOLATIONS} more in result.json (diagnostics.singular_poses)"
            )
        add("singular_poses", *lines)
    serial = _serial_singular(result)
    if serial:
        which = "final" if result.optimized else "analysed"
        shown = ", ".join(f"pose {k} (cond(dX/dq) {c:.3g})" for k, c in serial[:SHOWN_VIOLATIONS])
        more = f" and {len(serial) - SHOWN_VIOLATIONS} more" if len(serial) > SHOWN_VIOLATIONS else ""
        add(
            "serial_singularity",
            f"- **The {which} design is at a serial singularity** at {shown}{more}: the platform Jacobian "
            "dX/dq has lost rank there (an actuator no longer moves the platform in some direction: an arm "
            "stretched or folded, a rod square to its rail), so the platform is at the edge of its reach. The "
            "precision objective max |dX/dq| rewards such a pose; the design may not reach it once rounded. Keep "
            "a margin from it with constraints.joint_limits on the passive joints or narrower design bounds.",
        )
    return out


def plain(lines) -> str:
    """Markdown bullet lines as plain text: the first without its dash, the sub-bullets indented."""
    text = [line[2:] if line.startswith("- ") else line for line in lines]
    return "\n".join(text).replace("**", "")
