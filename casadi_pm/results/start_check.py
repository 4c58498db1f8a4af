"""The start design's violations, before the solve: the same checks report.md makes of the
initial design (:func:`~.diagnostics.design_violations`: strokes, joint limits, the paper's
interference rule, joint cones, leg clearance; the deflection, leg-force and frequency limits
of results/loads.py, the dynamic leg forces of results/dynamics.py), said in a few lines while there is still
time to stop a run that starts outside its constraints."""

from __future__ import annotations

from collections import Counter

from ..precision.dynamics import uses_dynamic_forces
from . import build
from . import types as T
from .constraints import constraint_records
from .diagnostics import design_violations
from .dynamics import dynamic_violations, dynamics_of_modes
from .loads import load_violations, loads_of_modes

SHOWN = 6


def start_violations(problem, analyzer, poses, p) -> list:
    """Violations (typed records) of design ``p`` at its analysed ``poses``."""
    kin = analyzer.kin
    records = build.pose_designs(problem, kin, poses, p)
    constraints = constraint_records(problem, kin, [("initial", poses, p)])
    cones = constraints.joint_cones.initial if constraints.joint_cones is not None else None
    clearance = constraints.leg_clearance.initial if constraints.leg_clearance is not None else None
    found = design_violations(problem, records, constraints.interference.initial, cones, clearance)
    c = problem.constraints
    if any(v is not None for v in (c.max_deflection, c.max_leg_force, c.min_frequency)):
        modes = [(k + 1, rec.selected) for k, rec in enumerate(records) if isinstance(rec, T.PoseDesign)]
        found += load_violations(loads_of_modes(problem, modes))
    timed = uses_dynamic_forces(problem) and len(records) == len(problem.trajectory_times)
    if timed and all(isinstance(rec, T.PoseDesign) for rec in records):  # the differences need every sample
        found += dynamic_violations(dynamics_of_modes(problem, [rec.selected for rec in records]))
    return found


def start_violation_lines(problem, analyzer, poses, p) -> list:
    """The notice: counts per kind with their poses, then the first few violations."""
    found = start_violations(problem, analyzer, poses, p)
    if not found:
        return []
    kinds = Counter(v.kind for v in found)
    poses_of = {k: sorted({v.pose for v in found if v.kind == k}) for k in kinds}
    summary = "; ".join(f"{n} {k} at {len(poses_of[k])} pose(s)" for k, n in kinds.most_common())
    lines = [f"the start design violates {len(found)} constraint(s) before the solve: {summary}"]
    lines += [f"  {v.message}" for v in found[:SHOWN]]
    if len(found) > SHOWN:
        lines.append(f"  ... and {len(found) - SHOWN} more (report.md lists them after the run)")
    return lines


def _checked_kinds(problem) -> list:
    """The constraint kinds (Violation.kind) the problem sets, as start_violations checks them."""
    c = problem.constraints
    kinds = [
        ("stroke", c.stroke is not None),
        ("joint_limit", bool(c.joint_limits)),
        ("interference", c.interference is not None),
        ("joint_cone", bool(c.joint_cones)),
        ("joint_angle", bool(c.joint_angles)),
        ("clearance", c.leg_clearance is not None),
    ]
    return [k for k, present in kinds if present]


def suggested_design_line(problem, analyzer, design: dict) -> str:
    """What the stroke-feasible design of the reachability check (design/reachability.py, found
    for the strokes only) does to every other constraint at the poses: which it meets, which it
    violates and how often, in one sentence."""
    import numpy as np

    from ..errors import KinematicsError

    p = np.array([design[n] for n in problem.design_names], float)
    try:
        poses = analyzer.analyze_design(p, singular="record")
        found = start_violations(problem, analyzer, poses, p)
    except KinematicsError as exc:  # it does not assemble everywhere: said, not raised
        return f"checked against the other constraints, it does not assemble at every pose ({exc})"
    kinds = Counter(v.kind for v in found)
    names = {
        "joint_cone": "joint cones",
        "clearance": "leg clearance",
        "joint_limit": "joint limits",
        "joint_angle": "joint ranges",
    }
    meets = [names.get(k, k) for k in _checked_kinds(problem) if k not in kinds]
    fails = [f"{names.get(k, k)} ({n} violation(s))" for k, n in kinds.most_common()]
    return (
        "checked at the same poses against every constraint: it "
        + (f"meets {', '.join(meets)}" if meets else "")
        + ("; " if meets and fails else "")
        + (f"**violates** {', '.join(fails)}" if fails else "")
    )
