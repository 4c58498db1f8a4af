"""report.md's "Active at the initial/final design" line: every constraint of the problem
and whether it is active (or violated) at a design."""

from __future__ import annotations

import math

from ..results.types import Result
from ..results.units import with_unit

ACTIVE_RTOL = 1e-6  # an interference distance within this of d_min (relative, at least absolute) is active


def actuator_unit(result: Result) -> str:
    """The actuators' unit; the length unit when not recorded (a result of an older build)."""
    return result.actuator_units if result.actuator_units is not None else result.units


def actuator_display(result: Result) -> tuple:
    """(factor, unit) to show actuator values as the file writes them: rotary actuators of a
    degree file in degrees (the Result holds radians), anything else as it is."""
    unit = actuator_unit(result)
    if unit == "rad" and result.angle_units == "deg":
        return 180.0 / math.pi, "deg"
    return 1.0, unit


def _grouped(records, unit) -> str:
    """``q3 at 140 mm (4 poses, first pose 54)`` for each (name, limit) of ``records``."""
    groups: dict = {}
    for v in records:
        groups.setdefault((v.what, v.limit), []).append(v.pose)
    return ", ".join(
        f"{what} at {with_unit(f'{limit:.6g}', unit)} ({len(poses)} pose(s), first pose {poses[0]})"
        for (what, limit), poses in groups.items()
    )


def _active_interference(inter, rows_per_pose) -> list:
    """Pairs whose axes are d_min apart (within ACTIVE_RTOL) where the paper's rule applies."""
    if inter.d_min is None:
        return []
    tol = ACTIVE_RTOL * max(abs(inter.d_min), 1.0)
    pairs: dict = {}
    for k, rows in enumerate(rows_per_pose):
        for r in rows:
            if r.rule_applies and abs(r.distance - inter.d_min) <= tol:
                pairs.setdefault(f"{r.pair[0]}-{r.pair[1]}", []).append(k + 1)
    return [f"{pair} ({len(poses)} pose(s), first pose {poses[0]})" for pair, poses in pairs.items()]


def active_summary(result: Result, tag: str) -> str:
    """One line: every constraint of the problem and whether it is active at the ``tag`` design."""
    c = result.constraints
    parts = []
    d = result.diagnostics
    hits = (d.on_bounds.get(tag) if d is not None else None) or []
    if result.design.bounds:
        parts.append("design bounds " + (", ".join(f"{h.name} {h.bound}" for h in hits) or "none"))
    at_limits = (d.at_limits or {}).get(tag) if d is not None else None
    if c is not None and c.stroke and at_limits is not None:
        strokes = [v for v in at_limits if v.kind == "stroke"]
        violated = (d.initial_violations if tag == "initial" else d.final_violations) or [] if d is not None else []
        outside: dict = {}
        for v in violated:
            if v.kind == "stroke":
                outside.setdefault(v.what, set()).add(v.pose)
        beyond = [f"{name} ({len(poses)} pose(s))" for name, poses in outside.items()]
        parts.append(
            "strokes "
            + (_grouped(strokes, actuator_unit(result)) or "none")
            + (f" (**beyond their stroke**: {', '.join(beyond)})" if beyond else "")
        )
    joints = [v for v in at_limits or () if v.kind == "joint_limit"]
    if joints:
        parts.append("joint limits " + _grouped(joints, ""))
    if c is None:
        return f"Active at the {tag} design: " + "; ".join(parts) + "." if parts else ""
    if c.interference.d_min is not None:
        rows = c.interference.initial if tag == "initial" else c.interference.final
        parts.append("interference " + (", ".join(_active_interference(c.interference, rows)) or "none"))
    if c.joint_cones is not None and getattr(c.joint_cones, tag) is not None:
        cone_rows = getattr(c.joint_cones, tag).joints
        at_cone = [j.joint for j in cone_rows if j.active_poses]
        beyond = [f"{j.joint} ({len(j.violated_poses)} pose(s))" for j in cone_rows if j.violated_poses]
        parts.append(
            "joint cones "
            + (", ".join(at_cone) if at_cone else "none")
            + (f" (**beyond their cone**: {', '.join(beyond)})" if beyond else "")
        )
    if c.leg_clearance is not None and getattr(c.leg_clearance, tag) is not None:
        pair_rows = getattr(c.leg_clearance, tag).pairs
        pairs = [f"{p.pair[0]}-{p.pair[1]}" for p in pair_rows if p.active_poses]
        closer = [f"{p.pair[0]}-{p.pair[1]} ({len(p.violated_poses)} pose(s))" for p in pair_rows if p.violated_poses]
        parts.append(
            "leg clearance "
            + (", ".join(pairs) if pairs else "none")
            + (f" (**closer than the clearance**: {', '.join(closer)})" if closer else "")
        )
    return f"Active at the {tag} design: " + "; ".join(parts) + "." if parts else ""
