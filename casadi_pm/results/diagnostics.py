"""The diagnostics a designer reads first (:class:`~.types.Diagnostics`): design variables
on their bounds, constraints the initial (and final) design violates, checked in NumPy on
the typed records (stroke of the actuator values, the paper's interference rule, joint
limits, and the joint cones and leg clearance of :mod:`.constraints`), the strokes and
joint limits a design sits on, the constraints still violated at IPOPT's last iterate when
it failed (closure, platform pose, stroke, interference, joint limits, joint cones, leg
clearance), and where the first-order error budget is not to be trusted."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import types as T
from .constraints import (
    CONE_TOL_DEG,
    GAP_TOL,
    angle_set,
    clearance_set,
    cone_set,
    interference_checks,
    interference_settings,
)
from .dynamics import dynamic_violations
from .loads import load_violations
from .precision import MC_FAILED_WARN, mc_lost_most
from .units import with_unit

BOUND_RTOL = 1e-6  # "on a bound": within 1e-6 of it, relative to max(|bound|, upper - lower), at least 1e-6
LIMIT_TOL = 1e-9  # stroke and joint limits of analysed configurations
LAST_ITERATE_TOL = 1e-8  # violations of IPOPT's last iterate worth naming
STROKE, JOINT = ("actuator", "stroke limit"), ("joint", "joint limit")


def bound_hits(problem, values) -> list:
    """The design variables of ``values`` (name -> value) on, or within BOUND_RTOL of, a bound."""
    out = []
    for d in problem.design:
        v = float(values[d.name])
        span = d.upper - d.lower if math.isfinite(d.upper - d.lower) else 0.0
        for side, b in (("lower", d.lower), ("upper", d.upper)):
            if math.isfinite(b) and abs(v - b) <= BOUND_RTOL * max(abs(b), span, 1.0):
                out.append(T.BoundHit(name=d.name, value=v, bound=side, limit=float(b)))
    return out


def _limit_violations(kind, pose, values, limits, tol, label) -> list:
    """values / limits: name -> value / (lo, hi); a Violation for each value outside.
    ``label``: (what the value is, what the limit is), e.g. ("actuator", "stroke limit")."""
    out = []
    for name, (lo, hi) in limits.items():
        v = float(values[name])
        if v < lo - tol:
            out.append(
                T.Violation(
                    kind,
                    pose,
                    name,
                    v,
                    float(lo),
                    f"pose {pose}: {label[0]} {name} = {v:.6g} < {lo:.6g} (lower {label[1]})",
                )
            )
        elif v > hi + tol:
            out.append(
                T.Violation(
                    kind,
                    pose,
                    name,
                    v,
                    float(hi),
                    f"pose {pose}: {label[0]} {name} = {v:.6g} > {hi:.6g} (upper {label[1]})",
                )
            )
    return out


def _at_limits(kind, pose, values, limits, label) -> list:
    """A record for each value on (within BOUND_RTOL of) one of its limits."""
    out = []
    for name, (lo, hi) in limits.items():
        v = float(values[name])
        for side, b in (("lower", lo), ("upper", hi)):
            if math.isfinite(b) and abs(v - b) <= BOUND_RTOL * max(abs(b), 1.0):
                out.append(
                    T.Violation(
                        kind,
                        pose,
                        name,
                        v,
                        float(b),
                        f"pose {pose}: {label[0]} {name} = {v:.6g} on its {side} {label[1]} {b:.6g}",
                    )
                )
    return out


def _stroke_limits(problem) -> dict:
    stroke = problem.constraints.stroke
    return dict(zip(problem.actuators, stroke)) if stroke else {}


def _joint_limits(problem) -> dict:
    return {j.name: (j.lower, j.upper) for j in problem.constraints.joint_limits}


def _interference_violations(pose, checks) -> list:
    return [
        T.Violation(
            "interference",
            pose,
            f"{c.pair[0]}-{c.pair[1]}",
            c.distance,
            c.d_min,
            f"pose {pose}: actuator axes {c.pair[0]}-{c.pair[1]} {c.distance:.6g} apart between the "
            f"joint centres < d_min {c.d_min:.6g} (the paper's interference rule)",
        )
        for c in checks
        if not c.satisfied
    ]


def design_violations(problem, records, checks, cones=None, clearance=None) -> list:
    """Constraints the configurations ``records`` (typed pose records of one design) violate:
    stroke of the actuator values, joint limits of the passive joints, the paper's
    interference rule (``checks``, per pose), joint cones and leg clearance (``cones``, a
    :class:`~.types.JointConeSet`, and ``clearance``, a :class:`~.types.ClearanceSet`, of the design)."""
    stroke, joints = _stroke_limits(problem), _joint_limits(problem)
    out = []
    for k, rec in enumerate(records):
        if isinstance(rec, T.PoseDesign):
            actuators, joint_values = rec.selected.actuators, rec.selected.joints
        elif isinstance(rec, T.SingularPose) and rec.actuators is not None:
            actuators, joint_values = rec.actuators, {}
        else:
            continue
        out += _limit_violations("stroke", k + 1, actuators, stroke, LIMIT_TOL, STROKE)
        out += _limit_violations(
            "joint_limit",
            k + 1,
            joint_values,
            {n: lim for n, lim in joints.items() if n in joint_values},
            LIMIT_TOL,
            JOINT,
        )
        out += _interference_violations(k + 1, checks[k] if k < len(checks) else [])
    out += _angle_violations(angle_set(problem, _record_joints(records)), CONE_TOL_DEG)
    return out + _cone_violations(cones, CONE_TOL_DEG) + _clearance_violations(problem, clearance, GAP_TOL)


def _record_joints(records) -> list:
    """Per typed pose record: its selected mode's joint values (name -> value), or None."""
    return [rec.selected.joints if isinstance(rec, T.PoseDesign) else None for rec in records]


def _angle_violations(angles, tol_deg, *, active=False) -> list:
    """The designer-named revolute joints beyond their ranges (``active``: on them) in a
    :class:`~.types.JointAngleSet` (None: the problem has none)."""
    out: list = []
    if angles is None:
        return out
    for k, row in enumerate(angles.angles_deg):
        for chk, a in zip(angles.joints, row or ()):
            for side, b, beyond in (
                ("lower", chk.lower_deg, a < chk.lower_deg),
                ("upper", chk.upper_deg, a > chk.upper_deg),
            ):
                if active and abs(a - b) <= tol_deg:
                    message = f"pose {k + 1}: joint {chk.joint} at {a:.6g} deg on its {side} limit {b:.6g} deg"
                elif not active and beyond and abs(a - b) > tol_deg:
                    message = (
                        f"pose {k + 1}: joint {chk.joint} at {a:.6g} deg is beyond its {side} limit {b:.6g} deg "
                        f"(range [{chk.lower_deg:.6g}, {chk.upper_deg:.6g}] deg)"
                    )
                else:
                    continue
                out.append(T.Violation("joint_angle", k + 1, chk.joint, a, b, message))
    return out


def design_at_limits(problem, records) -> list:
    """The strokes and joint limits the configurations ``records`` (one design's typed pose
    records) sit on, within BOUND_RTOL: the active ones."""
    stroke, joints = _stroke_limits(problem), _joint_limits(problem)
    out = []
    for k, rec in enumerate(records):
        if not isinstance(rec, T.PoseDesign):
            continue
        m = rec.selected
        out += _at_limits("stroke", k + 1, m.actuators, stroke, STROKE)
        out += _at_limits("joint_limit", k + 1, m.joints, {n: v for n, v in joints.items() if n in m.joints}, JOINT)
    return out + _angle_violations(angle_set(problem, _record_joints(records)), CONE_TOL_DEG, active=True)


def last_iterate_at_limits(problem, sol) -> list:
    """The strokes and joint limits IPOPT's last iterate sits on, per pose."""
    stroke, joints = _stroke_limits(problem), _joint_limits(problem)
    names = list(problem.joints)
    out = []
    for k, (theta, q) in enumerate(zip(sol.thetas, sol.qs)):
        theta, q = np.asarray(theta, float).ravel(), np.asarray(q, float).ravel()
        if problem.platform_poses:  # with actuator poses q is data (fixed), not a limit IPOPT hit
            out += _at_limits("stroke", k + 1, dict(zip(problem.actuators, q)), stroke, STROKE)
        out += _at_limits(
            "joint_limit", k + 1, dict(zip(names, theta)), {n: lim for n, lim in joints.items() if n in names}, JOINT
        )
    return out


def last_iterate_violations(problem, kin, sol) -> list:
    """What IPOPT's last iterate (design, joints and actuators per pose) still violates,
    re-evaluated from the kinematics: closure, platform pose, stroke, interference, joint limits."""
    design = np.asarray(sol.design, float)
    stroke, joints = _stroke_limits(problem), _joint_limits(problem)
    d_min = interference_settings(problem)[0]
    m = kin.model
    out = []
    for k, (theta, q) in enumerate(zip(sol.thetas, sol.qs)):
        pose = k + 1
        theta, q = np.asarray(theta, float).ravel(), np.asarray(q, float).ravel()
        f = kin.closure_and_jacobian(theta, q, design)[0]
        res = float(np.max(np.abs(f)))
        if res > LAST_ITERATE_TOL:
            out.append(
                T.Violation(
                    "closure",
                    pose,
                    "closure residual",
                    res,
                    0.0,
                    f"pose {pose}: the loop closure is violated, max |F| = {res:.3g}",
                )
            )
        point, _, _, base, plat = kin.pose(theta, q, design)
        target = getattr(problem.poses[k], "point", None)
        if target is not None:
            # only the coordinates the pose prescribes: a lower-mobility platform's others
            # (a 3-PRS's parasitic X, Y) are the mechanism's, not a violation (trial 13)
            dof = problem.platform.dof
            axes = [i for i, n in enumerate(("X", "Y", "Z")) if dof is None or len(dof) == 6 or n in dof]
            gap = (point - np.asarray(target, float))[axes] if axes else np.zeros(1)
            off = float(np.max(np.abs(gap)))
            if off > LAST_ITERATE_TOL:
                out.append(
                    T.Violation(
                        "pose",
                        pose,
                        "platform point",
                        off,
                        0.0,
                        f"pose {pose}: the platform point is {with_unit(f'{off:.3g}', problem.units.length)} "
                        "off its target (largest coordinate)",
                    )
                )
        out += _limit_violations("stroke", pose, dict(zip(m.actuator_names, q)), stroke, LAST_ITERATE_TOL, STROKE)
        out += _limit_violations(
            "joint_limit",
            pose,
            dict(zip(m.unknown_names, theta)),
            {n: lim for n, lim in joints.items() if n in m.unknown_names},
            LAST_ITERATE_TOL,
            JOINT,
        )
        checks = interference_checks(problem, base, plat, d_min)
        out += [v for v in _interference_violations(pose, checks) if v.limit - v.value > LAST_ITERATE_TOL]
        angles = angle_set(problem, [dict(zip(m.unknown_names, theta))])
        out += [_as_pose(v, pose) for v in _angle_violations(angles, math.degrees(LAST_ITERATE_TOL))]
        rot = kin.pose(theta, q, design)[1]
        frames = [(np.asarray(rot, float), np.asarray(base, float), np.asarray(plat, float))]
        cones, clear = cone_set(problem, frames), clearance_set(problem, frames)
        tol_deg = math.degrees(LAST_ITERATE_TOL)
        # the one-frame sets number their pose 1: renumbered, in the message too (it said "pose 1" for every pose)
        one = _cone_violations(cones, tol_deg) + _clearance_violations(problem, clear, LAST_ITERATE_TOL)
        out += [_as_pose(v, pose) for v in one]
    return out


def _as_pose(v: T.Violation, pose: int) -> T.Violation:
    """A violation found on a one-pose set, renumbered as ``pose``."""
    message = f"pose {pose}:" + v.message[len("pose 1:") :] if v.message.startswith("pose 1:") else v.message
    return dataclasses.replace(v, pose=pose, message=message)


def result_diagnostics(problem, result) -> T.Diagnostics:
    """The :class:`~.types.Diagnostics` of ``result`` (its constraints, loads and precision already filled)."""
    inter = result.constraints.interference
    on_bounds = {"initial": bound_hits(problem, result.design.initial)}
    if result.design.final is not None:
        on_bounds["final"] = bound_hits(problem, result.design.final)
    diag = T.Diagnostics(
        on_bounds=on_bounds,
        initial_violations=design_violations(
            problem, [r.initial for r in result.poses], inter.initial, *_constraint_sets(result, "initial")
        ),
        singular_poses=[k + 1 for k, r in enumerate(result.poses) if isinstance(r.initial, T.SingularPose)],
    )
    loads, dyn = result.loads or {}, result.dynamics or {}
    diag.initial_violations += load_violations(loads.get("initial")) + dynamic_violations(dyn.get("initial"))
    if any(isinstance(r.final, T.PoseDesign) for r in result.poses):
        diag.final_violations = (
            design_violations(problem, [r.final for r in result.poses], inter.final, *_constraint_sets(result, "final"))
            + load_violations(loads.get("final"))
            + dynamic_violations(dyn.get("final"))
        )
    at_limits = {"initial": design_at_limits(problem, [r.initial for r in result.poses])}
    if any(isinstance(r.final, T.PoseDesign) for r in result.poses):
        at_limits["final"] = design_at_limits(problem, [r.final for r in result.poses])
    diag.at_limits = at_limits
    if result.precision:
        diag.precision_warnings = precision_warnings(result.precision)
    return diag


# The first-order budget is reported as not to be trusted beyond this relative nonlinearity
# (rms of exact - linear over the linear sigma, Monte Carlo on the same samples): the README's
# and tests/oracles/test_precision.py's 5 %.
NONLINEARITY_WARN = 0.05


def precision_warnings(precision) -> list:
    """Where the error budget's first order does not hold, per design: Monte Carlo samples
    that did not assemble, a nonlinearity above :data:`NONLINEARITY_WARN`, no uncertain
    constant at all."""
    out = []
    for tag, pr in precision.items():
        if not pr.tolerances:
            out.append(
                f"{tag} design: no geometric constant has a non-zero tolerance; the budget is the actuators' only"
            )
        for mc in pr.monte_carlo:
            drawn = mc.samples + mc.failed  # mc.samples counts the machines that assembled
            lost = mc_lost_most(mc)
            if lost:
                out.append(
                    f"{tag} design, pose {mc.pose}: {mc.failed} of {drawn} Monte Carlo machines "
                    f"({100 * mc.failed / drawn:.3g} %, more than {100 * MC_FAILED_WARN:g} %) did not assemble near "
                    f"the nominal configuration: the Monte Carlo figures are over the {mc.samples} that did only and "
                    f"describe neither the built machines nor the budget; tighten the tolerances"
                )
            elif mc.failed:
                out.append(
                    f"{tag} design, pose {mc.pose}: {mc.failed} of {drawn} Monte Carlo machines did not assemble "
                    f"near the nominal configuration: the tolerances are too large for a first-order budget"
                )
            bad = {ax: v for ax, v in mc.nonlinearity.items() if np.isfinite(v) and v > NONLINEARITY_WARN}
            broken = [ax for ax, v in mc.nonlinearity.items() if not np.isfinite(v)]
            if bad or broken:
                worst = max(bad, key=lambda ax: bad[ax]) if bad else broken[0]
                size = f"{100 * bad[worst]:.3g} %" if bad else "not finite"
                advice = (
                    "tighten the tolerances (the Monte Carlo lost too many machines to be trusted either)"
                    if lost
                    else "trust the Monte Carlo figures, not the worst case and 3 sigma, or tighten the tolerances"
                )
                out.append(
                    f"{tag} design, pose {mc.pose}: the first-order budget is off by {size} on {worst} "
                    f"(nonlinearity above {100 * NONLINEARITY_WARN:g} %); {advice}"
                )
    return out


def _constraint_sets(result, tag) -> tuple:
    """(JointConeSet, ClearanceSet) of the ``tag`` design in ``result``, either None when absent."""
    c = result.constraints
    cones = getattr(c.joint_cones, tag, None) if c is not None and c.joint_cones is not None else None
    clear = getattr(c.leg_clearance, tag, None) if c is not None and c.leg_clearance is not None else None
    return cones, clear


def _cone_violations(cones, tol_deg) -> list:
    out: list = []
    if cones is None:
        return out
    for k, angles in enumerate(cones.angles_deg):
        for chk, a in zip(cones.joints, angles or ()):
            if a > chk.max_angle_deg + tol_deg:
                out.append(
                    T.Violation(
                        "joint_cone",
                        k + 1,
                        chk.joint,
                        a,
                        chk.max_angle_deg,
                        f"pose {k + 1}: joint {chk.joint} bends {a:.6g} deg > its cone {chk.max_angle_deg:.6g} deg",
                    )
                )
    return out


def _clearance_violations(problem, clear, tol) -> list:
    out: list = []
    if clear is None:
        return out
    need = problem.constraints.leg_clearance.clearance
    for k, gaps in enumerate(clear.gaps):
        for chk, g in zip(clear.pairs, gaps or ()):
            if g < need - tol:
                out.append(
                    T.Violation(
                        "clearance",
                        k + 1,
                        f"{chk.pair[0]}-{chk.pair[1]}",
                        g,
                        need,
                        f"pose {k + 1}: the bodies of legs {chk.pair[0]}-{chk.pair[1]} are {g:.6g} apart "
                        f"< clearance {need:.6g}" + (" (they overlap)" if g < 0 else ""),
                    )
                )
    return out
