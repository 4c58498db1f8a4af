"""The one place where the typed :class:`~.types.Result` is assembled from the analysis
(:mod:`casadi_pm.numeric.analysis`) and the design outcome (:mod:`casadi_pm.design.optimize`):
the records of each pose and mode, the objective, the solver, and the sections computed
elsewhere (accuracy, precision, loads, dynamics; the constraint re-checks of
:mod:`.constraints`, the diagnostics of :mod:`.diagnostics`).  ``build.design_violations``,
``build.constraint_records`` and ``build.last_iterate_violations`` stay importable from
here."""

from __future__ import annotations

from typing import Dict, Optional

import casadi as ca
import numpy as np

from ..design.objectives import objective_entries, pose_state
from ..precision.dynamics import with_sample_wrenches
from . import types as T
from .accuracy import accuracy_section
from .constraints import constraint_records
from .diagnostics import design_violations, last_iterate_at_limits, last_iterate_violations, result_diagnostics
from .dynamics import dynamics_section
from .loads import loads_section
from .precision import apply_robust_objective, precision_section
from .units import actuator_unit, design_units, value_units

__all__ = [
    "analysis_result",
    "assembly_class",
    "constraint_records",
    "design_violations",
    "last_iterate_violations",
    "mode_record",
    "optimization_result",
    "pose_design",
    "pose_designs",
    "sample_poses",
    "singular_record",
]


def mode_record(problem, kin, conf, p, pose=None) -> T.Mode:
    """The typed record of one assembly mode at design ``p``; ``pose``: the problem's pose of it
    (a timed sample's wrench for the dynamic-force objective, :func:`sample_poses`)."""
    point, rot, eul, base, plat = kin.pose(conf.theta, conf.q, p)
    jac = kin.jacobian(conf.theta, conf.q, p)
    state = pose_state(problem, conf.q, rot, eul, pose, plat, point, base)
    entries = objective_entries(jac, problem.objective, problem.load, state)
    m = kin.model
    return T.Mode(
        joints={n: float(v) for n, v in zip(m.unknown_names, conf.theta)},
        actuators={n: float(v) for n, v in zip(m.actuator_names, conf.q)},
        platform_point=point,
        orientation=rot,
        euler=T.EulerAngles(m.euler, float(eul[0]), float(eul[1]), float(eul[2]), _euler_unit(problem)),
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


def pose_design(problem, kin, pa, p, pose=None):
    """The typed record of one pose: a :class:`~.types.PoseDesign`, or a
    :class:`~.types.SingularPose` for a pose the analysis recorded as singular; ``pose`` as
    :func:`mode_record`'s."""
    if getattr(pa, "singular", None) is not None:
        return singular_record(problem, kin, pa, p)
    return T.PoseDesign(pa.selected, pa.enumeration, [mode_record(problem, kin, c, p, pose) for c in pa.modes])


def sample_poses(problem, n) -> list:
    """The problem's poses, each with its timed sample's wrench (precision/dynamics.py), for the
    dynamic-force objective's entries at ``n`` analysed poses (the problem's, in order); n Nones
    for any other objective."""
    if problem.objective.kind != "dynamic_force" or len(problem.poses) != n:
        return [None] * n
    return list(with_sample_wrenches(problem).poses)


def pose_designs(problem, kin, poses, p) -> list:
    """:func:`pose_design` of every analysed pose of ``problem`` at design ``p``."""
    return [pose_design(problem, kin, pa, p, pose) for pa, pose in zip(poses, sample_poses(problem, len(poses)))]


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
        euler=T.EulerAngles(
            m.euler, float(info.euler[0]), float(info.euler[1]), float(info.euler[2]), _euler_unit(problem)
        ),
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


def _euler_unit(problem) -> Optional[str]:
    """What an Euler angle record writes its angles in: "deg" in a degree file, None (radians) otherwise."""
    return "deg" if problem.units.degrees else None


def _units(problem) -> dict:
    """The Result's unit fields from the problem's ``units:`` (spec/units.py): result.json's
    angles follow the file's angle unit (results/written_units.py), its lengths its length unit."""
    u = problem.units
    written = (
        "in result.json Euler angles, rotary actuators and revolute joints are in deg (value_units); "
        "Jacobians and the objective are per rad"
        if u.degrees
        else "Euler angles and joint values in result.json are in rad"
    )
    return {
        "units": u.length,
        "angle_units": u.angle,
        "units_note": u.describe() + "; " + written,
        "actuator_units": actuator_unit(problem),
        "value_units": value_units(problem),
    }


def analysis_result(problem, analyzer, poses, design=None) -> T.Result:
    """The result of analysing ``design`` (the initial one if None) at every pose."""
    result = _analysis(problem, analyzer, poses, design)
    p = np.asarray(problem.design_initial if design is None else design, float)
    result.accuracy = accuracy_section(problem, analyzer.kin, [("initial", poses, p)])
    result.precision = precision_section(problem, analyzer.kin, [("initial", poses, p)])
    result.loads = _loads(problem, result)
    result.dynamics = dynamics_section(problem, result)
    apply_robust_objective(problem, result)
    _orient_accuracy(result)
    result.constraints = constraint_records(problem, analyzer.kin, [("initial", poses, p)])
    result.objective.worst_pose = {"initial": _worst_pose([r.initial for r in result.poses])}
    result.diagnostics = result_diagnostics(problem, result)
    return result


def _analysis(problem, analyzer, poses, design) -> T.Result:
    kin = analyzer.kin
    p = np.asarray(problem.design_initial if design is None else design, float)
    records = pose_designs(problem, kin, poses, p)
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
        evaluation=T.Evaluation(kinematics=kin.backend, kinematics_path=kin.evaluation.path),
        design=T.Design(
            initial=dict(zip(problem.design_names, p.tolist())),
            bounds={d.name: [d.lower, d.upper] for d in problem.design},
            units=design_units(problem),
        ),
        objective=objective,
        poses=[T.Pose(pa.q, rec) for pa, rec in zip(poses, records)],
        **_units(problem),
    )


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
        for rec, final in zip(result.poses, pose_designs(problem, kin, outcome.final_poses, design)):
            rec.final = final

    per_design = [("initial", initial_poses, p0)]
    if outcome.final_poses is not None:
        per_design.append(("final", outcome.final_poses, design))
    result.constraints = constraint_records(problem, kin, per_design)
    result.evaluation.nlp = outcome.nlp.backend
    result.evaluation.nlp_path = outcome.nlp.evaluation.path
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
        continuation=outcome.continuation,
    )
    o.worst_pose = {"initial": _worst_pose([r.initial for r in result.poses])}
    if outcome.final_poses is not None:
        o.worst_pose["final"] = _worst_pose([r.final for r in result.poses])
    result.accuracy = accuracy_section(problem, kin, per_design)
    result.precision = precision_section(problem, kin, per_design)
    result.loads = _loads(problem, result)
    result.dynamics = dynamics_section(problem, result)
    apply_robust_objective(problem, result)
    _orient_accuracy(result)
    diag = result_diagnostics(problem, result)
    if o.final is not None:
        diag.worse_than_start = bool(o.final > o.initial * (1 + 1e-9))
    if not sol.success:
        diag.last_iterate_violations = last_iterate_violations(problem, kin, sol)
        diag.last_iterate_at_limits = last_iterate_at_limits(problem, sol)
    result.diagnostics = diag
    return result


def _loads(problem, result) -> Optional[Dict[str, T.Record]]:
    """The loads section as the Result's field holds it (a Loads is a Record; Dict is invariant)."""
    section = loads_section(problem, result)
    return None if section is None else dict(section)
