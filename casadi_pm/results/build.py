"""The one place where the typed :class:`~.types.Result` is assembled from the analysis
(:mod:`casadi_pm.numeric.analysis`) and the design outcome (:mod:`casadi_pm.design.optimize`).

Also the diagnostics a designer reads first (:class:`~.types.Diagnostics`): design
variables on their bounds, constraints the initial (and final) design violates, checked
in NumPy on the typed records (stroke of the actuator values, the paper's interference
rule, joint limits, joint cones, leg clearance), the constraints still violated at IPOPT's
last iterate when it failed (closure, platform pose, stroke, interference, joint limits,
joint cones, leg clearance), and whether the result is worse than the start.  Joint cones
and leg clearance are checked by their independent NumPy references
(:func:`casadi_pm.design.joint_cones.cone_angles`,
:func:`casadi_pm.design.clearance.segment_distance`), vectorised over the poses.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from ..design import clearance as _clearance
from ..design import joint_cones as _cones
from ..design.interference import paper_rule_batch
from ..design.objectives import objective_entries, pose_state
from ..spec.schema import default_pairs
from . import types as T
from .accuracy import accuracy_section
from .dynamics import dynamic_violations, dynamics_section
from .loads import load_violations, loads_section
from .precision import MC_FAILED_WARN, apply_robust_objective, mc_lost_most, precision_section
from .units import actuator_unit, design_units

INTERFERENCE_FORMULATION = "C2: d^2 - d_min^2 (2W - 1) >= 0, W = w(s)w(1-s)w(u)w(1-u), w = smootherstep((x+eps)/eps)"


def mode_record(problem, kin, conf, p) -> T.Mode:
    point, rot, eul, base, plat = kin.pose(conf.theta, conf.q, p)
    jac = kin.jacobian(conf.theta, conf.q, p)
    entries = objective_entries(jac, problem.objective, problem.load, pose_state(problem, conf.q, rot, eul))
    m = kin.model
    return T.Mode(
        joints={n: float(v) for n, v in zip(m.unknown_names, conf.theta)},
        actuators={n: float(v) for n, v in zip(m.actuator_names, conf.q)},
        platform_point=point,
        orientation=rot,
        euler=T.EulerAngles(m.euler, float(eul[0]), float(eul[1]), float(eul[2])),
        jacobian=jac,
        objective=float(np.max(np.abs(entries))),
        driving_forces=kin.driving_forces(jac, problem.load.force, problem.load.moment),
        closure_residual=conf.residual,
        loop_product_error=conf.loop_error,
        closure_condition=conf.condition,
        closure_sigma_min=conf.sigma_min,
        joint_centres=T.JointCentres(base, plat),
        **dict(zip(("assembly_sign", "inverse_jacobian_condition"), assembly_class(base, plat, point))),
    )


def assembly_class(base, plat, point) -> tuple:
    """(sign of det(dq/dx), cond(dq/dx)) from the joint centres: the leg-length velocity map
    dq_k = u_k . (dP + w x (c_k - P)), whose determinant changes sign only through a
    singularity (invariant under the choice of P)."""
    u = np.asarray(plat, float) - np.asarray(base, float)
    length = np.linalg.norm(u, axis=1, keepdims=True)
    if u.shape[0] != 6 or not np.all(length > 0):  # not six legs, or a leg of zero length: no such class
        return None, None
    u /= length
    c = np.asarray(plat, float) - np.asarray(point, float)
    # c x u written out: np.cross costs ~50 us a call, and this runs for every pose
    moment = np.column_stack(
        (
            c[:, 1] * u[:, 2] - c[:, 2] * u[:, 1],
            c[:, 2] * u[:, 0] - c[:, 0] * u[:, 2],
            c[:, 0] * u[:, 1] - c[:, 1] * u[:, 0],
        )
    )
    rows = np.hstack([u, moment])
    if not np.all(np.isfinite(rows)):
        return None, None
    sv = np.linalg.svd(rows, compute_uv=False)
    return int(np.sign(np.linalg.det(rows))), float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")


def pose_design(problem, kin, pa, p):
    """The typed record of one pose: a :class:`~.types.PoseDesign`, or a
    :class:`~.types.SingularPose` for a pose the analysis recorded as singular."""
    if getattr(pa, "singular", None) is not None:
        return singular_record(problem, kin, pa, p)
    return T.PoseDesign(pa.selected, pa.enumeration, [mode_record(problem, kin, c, p) for c in pa.modes])


def singular_record(problem, kin, pa, p) -> T.SingularPose:
    info, m = pa.singular, kin.model
    conf = info.configuration
    actuators, centres = None, None
    if conf is not None:
        actuators = {n: float(v) for n, v in zip(m.actuator_names, conf.q)}
        _, _, _, base, plat = kin.pose(conf.theta, conf.q, p)
        centres = T.JointCentres(base, plat)
    return T.SingularPose(
        error=info.message,
        point=info.point,
        euler=T.EulerAngles(m.euler, *(float(v) for v in info.euler)),
        condition=info.condition,
        sigma_min=info.sigma_min,
        actuators=actuators,
        joint_centres=centres,
    )


def _worst_pose(records):
    """The pose whose selected mode sets the objective (regular poses only), with its orientation."""
    regular = [(k, r.selected) for k, r in enumerate(records) if isinstance(r, T.PoseDesign)]
    if not regular:
        return None
    k, m = max(regular, key=lambda item: item[1].objective)
    return T.WorstPose(pose=k + 1, value=m.objective, point=m.platform_point, euler=m.euler)


def _orient_accuracy(result) -> None:
    """Give each worst pose of the accuracy section the orientation of its mode record."""
    for tag, acc in (result.accuracy or {}).items():
        for w in acc.worst_error_bound.values():
            rec = getattr(result.poses[w.pose - 1], tag, None)
            if isinstance(rec, T.PoseDesign):
                w.euler = rec.selected.euler


def _units(problem) -> dict:
    """The Result's unit fields from the problem's ``units:`` (spec/units.py)."""
    u = problem.units
    return {
        "units": u.length,
        "angle_units": u.angle,
        # angle_units is the unit of the design values and layout angles as the file writes them;
        # the platform's Euler angles and joint values in result.json stay radians (the trial read
        # angle_units: deg over Euler angles of 0.01745)
        "units_note": u.describe() + "; Euler angles and joint values in result.json are in rad",
        "actuator_units": actuator_unit(problem),
    }


def _interference_settings(problem):
    inter = problem.constraints.interference
    return (inter.d_min if inter else None), (inter.smoothing if inter else None)


def _centres(kin, pa, p):
    """Joint centres (base, platform) of a pose analysis, or None (a singular pose IK did not reach)."""
    frames = _frames(kin, pa, p)
    return None if frames is None else frames[1:]


def constraint_records(problem, kin, per_design) -> T.Constraints:
    """The constraint checks of each analysed design in ``per_design`` ((tag, poses, p),
    initial first): the paper's interference rule, the strokes, joint cones and clearance."""
    d_min, smoothing = _interference_settings(problem)
    checks = {tag: _checks(problem, kin, poses, p) for tag, poses, p in per_design}
    records = T.Constraints(
        interference=T.Interference(
            d_min=d_min,
            formulation=INTERFERENCE_FORMULATION,
            smoothing=smoothing,
            initial=checks["initial"],
            final=checks.get("final", []),
        ),
        stroke=[list(s) for s in problem.constraints.stroke] if problem.constraints.stroke else None,
    )
    add_cone_and_clearance(problem, kin, records, per_design)
    return records


def _checks(problem, kin, poses, p) -> list:
    d_min = _interference_settings(problem)[0]
    centres = [_centres(kin, pa, p) for pa in poses]
    reached = [k for k, c in enumerate(centres) if c is not None]
    found = interference_checks_for(problem, [centres[k][0] for k in reached], [centres[k][1] for k in reached], d_min)
    out: list = [[] for _ in poses]
    for k, checks in zip(reached, found):
        out[k] = checks
    return out


# ----------------------------------------------------------------------------- diagnostics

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
    return out + _cone_violations(cones, CONE_TOL_DEG) + _clearance_violations(problem, clearance, GAP_TOL)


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
    return out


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
    d_min = _interference_settings(problem)[0]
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
            off = float(np.max(np.abs(point - np.asarray(target, float))))
            if off > LAST_ITERATE_TOL:
                out.append(
                    T.Violation(
                        "pose",
                        pose,
                        "platform point",
                        off,
                        0.0,
                        f"pose {pose}: the platform point is {off:.3g} off its target",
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


def _diagnostics(problem, result) -> T.Diagnostics:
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
                worst = max(bad, key=bad.get) if bad else broken[0]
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


def analysis_result(problem, analyzer, poses, design=None) -> T.Result:
    """The result of analysing ``design`` (the initial one if None) at every pose."""
    result = _analysis(problem, analyzer, poses, design)
    p = np.asarray(problem.design_initial if design is None else design, float)
    result.accuracy = accuracy_section(problem, analyzer.kin, [("initial", poses, p)])
    result.precision = precision_section(problem, analyzer.kin, [("initial", poses, p)])
    result.loads = loads_section(problem, result)
    result.dynamics = dynamics_section(problem, result)
    apply_robust_objective(problem, result)
    _orient_accuracy(result)
    result.constraints = constraint_records(problem, analyzer.kin, [("initial", poses, p)])
    result.objective.worst_pose = {"initial": _worst_pose([r.initial for r in result.poses])}
    result.diagnostics = _diagnostics(problem, result)
    return result


def _analysis(problem, analyzer, poses, design) -> T.Result:
    kin = analyzer.kin
    p = np.asarray(problem.design_initial if design is None else design, float)
    records = [pose_design(problem, kin, pa, p) for pa in poses]
    o = problem.objective
    objective = T.Objective(
        kind=o.kind,
        rows=list(o.rows),
        characteristic_length=o.characteristic_length,
        load={"force": problem.load.force, "moment": problem.load.moment},
        initial=max(r.selected.objective for r in records if isinstance(r, T.PoseDesign)),
    )
    return T.Result(
        problem=problem.name,
        source=problem.source,
        casadi_version=ca.__version__,
        evaluation=T.Evaluation(kinematics=kin.backend),
        design=T.Design(
            initial=dict(zip(problem.design_names, p.tolist())),
            bounds={d.name: [d.lower, d.upper] for d in problem.design},
            units=design_units(problem),
        ),
        objective=objective,
        poses=[T.Pose(pa.q, rec) for pa, rec in zip(poses, records)],
        **_units(problem),
    )


def interference_checks(problem, base, plat, d_min) -> list:
    """Per pair: the paper's rule evaluated independently in NumPy (one pose)."""
    return interference_checks_for(problem, [base], [plat], d_min)[0]


def interference_checks_for(problem, bases, plats, d_min) -> list:
    """:func:`interference_checks` of many poses (joint centres ``bases[k]``, ``plats[k]``),
    each pair evaluated for all poses at once (:func:`~..design.interference.paper_rule_batch`)."""
    if not bases:
        return []
    base, plat = np.asarray(bases, float), np.asarray(plats, float)  # (poses, legs, 3)
    inter = problem.constraints.interference
    pairs = inter.pairs if inter else default_pairs(base.shape[1])  # never a leg with itself (issue 8)
    rules = [paper_rule_batch(base[:, a], plat[:, a], base[:, b], plat[:, b]) for a, b in pairs]
    out = []
    for k in range(base.shape[0]):
        checks = []
        for (a, b), (d, applies) in zip(pairs, rules):
            dk, ak = float(d[k]), bool(applies[k])
            checks.append(
                T.InterferenceCheck(
                    pair=[a + 1, b + 1],
                    distance=dk,
                    rule_applies=ak,
                    d_min=d_min,
                    satisfied=(not ak) or d_min is None or dk >= d_min - 1e-9,
                )
            )
        out.append(checks)
    return out


# ----------------------------------------------------------------------------- joint cones and leg clearance

CONE_TOL_DEG = 1e-6  # a cone angle within this of its limit is active, beyond it violated
GAP_TOL = 1e-9  # a leg-body gap below clearance - GAP_TOL is a violation


def _frames(kin, pa, p):
    """(rotation, base centres, platform centres) of a pose analysis, or None (no configuration)."""
    if getattr(pa, "singular", None) is not None:
        conf = pa.singular.configuration
        if conf is None:
            return None
    else:
        conf = pa.configuration
    _, rot, _, base, plat = kin.pose(conf.theta, conf.q, p)
    return np.asarray(rot, float), np.asarray(base, float), np.asarray(plat, float)


def _stacked(frames):
    """The poses that have a configuration, stacked: (indices, rot (K, 3, 3), base, plat (K, m, 3))."""
    idx = [k for k, f in enumerate(frames) if f is not None]
    if not idx:
        return idx, None, None, None
    rot, base, plat = (np.array([frames[k][i] for k in idx]) for i in range(3))
    return idx, rot, base, plat


def _per_pose(n, idx, values) -> list:
    out: list = [None] * n
    for k, row in zip(idx, values):
        out[k] = [float(v) for v in row]
    return out


def cone_set(problem, frames) -> T.JointConeSet | None:
    """Every joint cone at every pose of one design, by the NumPy reference; ``frames`` per pose
    (rotation, base, platform centres) or None."""
    cones = problem.constraints.joint_cones
    if not cones:
        return None
    idx, rot, base, plat = _stacked(frames)
    ang = np.degrees(_cones.cone_angles(cones, rot, base, plat)) if idx else np.zeros((0, len(cones)))
    checks = []
    for j, c in enumerate(cones):
        lim = math.degrees(c.max_angle)
        col = ang[:, j]
        w = int(np.argmax(col)) if col.size else 0
        checks.append(
            T.JointConeCheck(
                joint=c.label,
                max_angle_deg=lim,
                worst_angle_deg=float(col[w]) if col.size else float("nan"),
                worst_pose=idx[w] + 1 if idx else 0,
                active_poses=[idx[i] + 1 for i in np.flatnonzero(np.abs(col - lim) <= CONE_TOL_DEG)],
                violated_poses=[idx[i] + 1 for i in np.flatnonzero(col > lim + CONE_TOL_DEG)],
            )
        )
    return T.JointConeSet(joints=checks, angles_deg=_per_pose(len(frames), idx, ang))


def clearance_set(problem, frames) -> T.ClearanceSet | None:
    """The smallest body gap of every listed leg pair at every pose of one design (NumPy reference)."""
    lc = problem.constraints.leg_clearance
    if lc is None:
        return None
    idx, _, base, plat = _stacked(frames)
    per = 4 if lc.split else 1  # body pairs per leg pair, in the order of pair_gaps' columns
    gaps, labels = _clearance.pair_gaps(lc, base, plat) if idx else (np.zeros((0, per * len(lc.pairs))), [])
    band = 2 * _clearance.margin(lc)
    checks, per_pair = [], []
    for n, (k, l) in enumerate(lc.pairs):
        block = gaps[:, per * n : per * (n + 1)]
        names = labels[per * n : per * (n + 1)]
        gap = block.min(axis=1) if block.size else np.zeros(0)
        per_pair.append(gap)
        if gap.size:
            w = int(np.argmin(gap))
            which = names[int(np.argmin(block[w]))]
            smallest, worst, bodies = float(gap[w]), idx[w] + 1, [which[2], which[3]]
        else:
            smallest, worst, bodies = float("nan"), 0, []
        checks.append(
            T.ClearanceCheck(
                pair=[k + 1, l + 1],
                smallest_gap=smallest,
                worst_pose=worst,
                bodies=bodies,
                active_poses=[idx[i] + 1 for i in np.flatnonzero(gap <= lc.clearance + band + GAP_TOL)],
                violated_poses=[idx[i] + 1 for i in np.flatnonzero(gap < lc.clearance - GAP_TOL)],
            )
        )
    table = np.stack(per_pair, axis=1) if per_pair else np.zeros((len(idx), 0))
    return T.ClearanceSet(pairs=checks, gaps=_per_pose(len(frames), idx, table))


def add_cone_and_clearance(problem, kin, constraints, per_design) -> None:
    """Fill ``constraints.joint_cones`` and ``constraints.leg_clearance`` (typed records) for the
    designs ``per_design``: [(tag, pose analyses, design)], when the problem has them."""
    cons = problem.constraints
    if not cons.joint_cones and cons.leg_clearance is None:
        return
    frames = {tag: [_frames(kin, pa, np.asarray(p, float)) for pa in poses] for tag, poses, p in per_design}
    if cons.joint_cones:
        sets = {tag: cone_set(problem, f) for tag, f in frames.items()}
        constraints.joint_cones = T.JointCones(
            formulation=_cones.FORMULATION,
            axes={c.label: "normal" if c.normal else list(c.axis) for c in cons.joint_cones},
            tolerance_deg=CONE_TOL_DEG,
            initial=sets["initial"],
            final=sets.get("final"),
        )
    lc = cons.leg_clearance
    if lc is not None:
        sets = {tag: clearance_set(problem, f) for tag, f in frames.items()}
        if lc.split:
            bodies = {"cylinder_length": lc.cylinder_length, "cylinder_radius": lc.cylinder_radius}
            bodies["rod_radius"] = lc.rod_radius
        else:
            bodies = {"radius": lc.radius}
        constraints.leg_clearance = T.LegClearance(
            clearance=lc.clearance,
            bodies=bodies,
            smoothing=lc.smoothing,
            formulation=_clearance.FORMULATION,
            active_band=2 * _clearance.margin(lc),
            initial=sets["initial"],
            final=sets.get("final"),
        )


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


def optimization_result(problem, analyzer, initial_poses, outcome, total_wall_s) -> T.Result:
    """The analysis result of the initial design completed by the optimisation ``outcome``."""
    kin = analyzer.kin
    p0 = np.asarray(problem.design_initial, float)
    design = outcome.design
    sol = outcome.solution
    result = _analysis(problem, analyzer, initial_poses, None)
    result.design.final = dict(zip(problem.design_names, design.tolist()))
    o = result.objective
    o.final, o.final_epigraph_t, o.active_entries = outcome.objective, sol.t, outcome.active_entries
    if outcome.final_poses is None:
        o.final_error = outcome.final_error
        for rec in result.poses:
            rec.final = T.PoseFailure(outcome.final_error)
    else:
        for rec, pa in zip(result.poses, outcome.final_poses):
            rec.final = pose_design(problem, kin, pa, design)

    per_design = [("initial", initial_poses, p0)]
    if outcome.final_poses is not None:
        per_design.append(("final", outcome.final_poses, design))
    result.constraints = constraint_records(problem, kin, per_design)
    result.evaluation.nlp = outcome.nlp.backend + " (exact Hessian)"
    result.solver = T.Solver(
        name="ipopt",
        status=sol.status,
        success=sol.success,
        iterations=sol.iterations,
        wall_s=sol.wall_s,
        total_wall_s=total_wall_s,
        max_constraint_violation=sol.max_violation,
        kkt_stationarity=sol.kkt_stationarity,
        tol=problem.solver.tol,
        last_iterate={"design": design, "epigraph_t": sol.t},
        history=sol.history,
        exchange=[r.to_dict() for r in outcome.exchange] if outcome.exchange else None,
    )
    o.worst_pose = {"initial": _worst_pose([r.initial for r in result.poses])}
    if outcome.final_poses is not None:
        o.worst_pose["final"] = _worst_pose([r.final for r in result.poses])
    result.accuracy = accuracy_section(problem, kin, per_design)
    result.precision = precision_section(problem, kin, per_design)
    result.loads = loads_section(problem, result)
    result.dynamics = dynamics_section(problem, result)
    apply_robust_objective(problem, result)
    _orient_accuracy(result)
    diag = _diagnostics(problem, result)
    if o.final is not None:
        diag.worse_than_start = bool(o.final > o.initial * (1 + 1e-9))
    if not sol.success:
        diag.last_iterate_violations = last_iterate_violations(problem, kin, sol)
        diag.last_iterate_at_limits = last_iterate_at_limits(problem, sol)
    result.diagnostics = diag
    return result
