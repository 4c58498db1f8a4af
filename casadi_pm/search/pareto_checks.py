"""A Pareto point's design re-checked like a single solve's final design: every constraint of
the problem by the report's own independent checks, and the load numbers a designer reads.

The geometric constraints (strokes, joint limits, the interference rule, cones, clearance) by
:func:`casadi_pm.results.diagnostics.design_violations`; ``max_deflection``, ``max_leg_force``
(static) and ``min_frequency`` by :func:`casadi_pm.results.loads.load_violations` on the
design's :class:`~casadi_pm.results.loads.Loads` (NumPy eigensolver for the frequencies, not
the NLP's minors); ``max_leg_force`` on the dynamic leg forces of a timed trajectory by
:func:`casadi_pm.results.dynamics.dynamic_violations`.  Nothing is read off the NLP.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from ..results import types as T


@dataclass
class PointChecks:
    violations: List[T.Violation] = field(default_factory=list)
    first_frequency_hz: Optional[float] = None  # min over the poses (stiffness and payload given)
    worst_leg_force: Optional[float] = None  # N, largest |static leg force| over poses and legs
    worst_dynamic_leg_force: Optional[float] = None  # N, largest |dynamic leg force| (timed trajectory)
    worst_deflection: Optional[float] = None  # length unit, largest |dX|, |dY|, |dZ| of P (stiffness given)
    notes: List[str] = field(default_factory=list)


def excess(v: T.Violation) -> float:
    """How far a violation is beyond its limit, relative to the limit (the worst is the largest)."""
    value = abs(v.value) if v.kind in ("max_deflection", "max_leg_force") else v.value
    return abs(value - v.limit) / max(abs(v.limit), 1e-300)


def worst_violation(violations: List[T.Violation]) -> Optional[str]:
    """The message of the violation farthest beyond its limit (relative), with that excess; None if feasible."""
    if not violations:
        return None
    v = max(violations, key=excess)
    return f"{v.kind}: {v.message} ({100 * excess(v):.3g} % beyond)"


def point_checks(problem, kin, poses, design) -> PointChecks:
    """Every constraint of ``problem`` re-checked at ``design`` over its analysed ``poses``."""
    from ..results import build
    from ..results import diagnostics as _diagnostics
    from ..results.constraints import constraint_records
    from ..results.dynamics import dynamic_violations, dynamics_of_modes
    from ..results.loads import load_violations, loads_of_modes

    p = np.asarray(design, float)
    cons = constraint_records(problem, kin, [("initial", poses, p)])
    records = build.pose_designs(problem, kin, poses, p)
    cones = cons.joint_cones.initial if cons.joint_cones is not None else None
    clear = cons.leg_clearance.initial if cons.leg_clearance is not None else None
    out = PointChecks(_diagnostics.design_violations(problem, records, cons.interference.initial, cones, clear))
    if problem.stiffness is None and problem.payload is None:
        return out
    modes = [(k + 1, r.selected) for k, r in enumerate(records) if isinstance(r, T.PoseDesign)]
    loads = loads_of_modes(problem, modes)
    if loads is not None:
        out.violations += load_violations(loads)
        out.worst_leg_force = float(np.max(np.abs(loads.leg_forces)))
        if loads.stiffness_given is not None:
            out.worst_deflection = float(np.max(np.abs(loads.deflection[:, :3])))
            out.first_frequency_hz = loads.first_frequency_hz
    times = problem.trajectory_times
    if times is not None:
        if len(modes) == len(records) == len(times):
            dyn = dynamics_of_modes(problem, [m for _, m in modes])
            out.violations += dynamic_violations(dyn)
            out.worst_dynamic_leg_force = float(np.max(np.abs(dyn.leg_forces)))
        else:
            out.notes.append("dynamic leg forces not checked: a trajectory sample is not a regular pose")
    return out
