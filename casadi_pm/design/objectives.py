"""What "precision", "driving force", "compliance" and "dynamic force" mean as a list of
scalars whose max |.| is minimised.

Shared by the analysis (numbers) and the NLP (CasADi expressions), so the objective an
optimum is judged by is the one it was optimised for.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.statics import driving_forces, wrench
from ..precision.leg_masses import split_motion
from ..precision.stiffness import LoadedPose, compliance_entries, dynamic_leg_forces, load_model
from ..spec.schema import OUTPUT_ROWS

# The kinds :func:`objective_entries` computes from the platform Jacobian and the load alone
# (robust design has variables and rows of its own, design/robust.py): the kinds a Pareto
# front (design/pareto.py) can trade against each other.
ENTRY_KINDS = ("precision", "force", "compliance", "dynamic_force")  # the kinds a Pareto front may pair
# the kinds whose entries need the pose's state (:func:`pose_state`), not only J and the load
STATE_KINDS = ("compliance", "dynamic_force")


def pose_state(problem, q, rotation, euler, pose=None, plat=None, point=None, base=None):
    """The :class:`~casadi_pm.precision.stiffness.LoadedPose` :func:`objective_entries` needs
    for the compliance and dynamic-force objectives (actuators, platform rotation and Euler
    angles of the pose; numbers or CasADi symbols); None for a problem without stiffness and
    payload.  ``pose``: the pose's :class:`~casadi_pm.spec.schema.PlatformPose`; when it carries a
    timed sample's wrench (precision/dynamics.py ``with_sample_wrenches``) the state carries it,
    plus the legs' share (precision/leg_masses.py) from ``plat`` (m x 3 platform joint centres)
    and ``point`` (P) when the pose carries its motion too (numbers only: the pose block adds
    its symbolic wrench itself); ``base`` the m x 3 base joint centres (legs as bodies,
    precision/leg_bodies.py)."""
    if problem.stiffness is None and problem.payload is None:
        return None
    state = LoadedPose(load_model(problem), q, rotation, euler, plat=plat, point=point, base=base)
    wrench = getattr(pose, "wrench", None)
    if wrench is None:
        return state
    w = np.asarray(wrench, float)
    if getattr(pose, "motion", None) is not None:
        from ..precision.dynamics import dynamics_model

        legs = dynamics_model(problem).legs
        if legs is None or plat is None or point is None:
            raise ValueError("a sample's leg masses need the model's leg masses, the platform joints and P")
        a_si, big = split_motion(pose.motion)
        w = w + np.asarray(legs(np.asarray(plat, float), np.asarray(point, float).ravel(), a_si, big)).ravel()
    return state._replace(wrench=w)


def pose_states(problem, kin, confs, design, poses=None) -> list:
    """:func:`pose_state` of each configuration at ``design`` (numbers), each with its pose of
    ``poses`` (default ``problem.poses`` when as many: the analysed poses in the problem's order)."""
    if poses is None:
        poses = problem.poses if len(problem.poses) == len(confs) else [None] * len(confs)
    out = []
    p = np.asarray(design, float)
    for c, pose in zip(confs, poses):
        point, rot, eul, base, plat = (np.asarray(v, float) for v in kin.pose(c.theta, c.q, p))
        out.append(pose_state(problem, np.asarray(c.q, float), rot, eul.ravel(), pose, plat, point, base))
    return out


def objective_entries(jac, objective, load, pose=None):
    """Entries e_k of a 6 x m platform Jacobian; the objective value is max_k |e_k|.

    precision: the chosen rows of J; orientation rows are multiplied by the
    characteristic length so that every entry is a length ratio.
    force: the driving forces F_i = -sum_r load_r J_ri (section 3, eq. 7).
    compliance: the chosen rows of the platform's deflection under the payload and the load
    (precision/stiffness.py; rotations times the characteristic length); needs ``pose``
    (:func:`pose_state`).
    dynamic_force: the leg forces f = J_t^T W - J^T load of a timed trajectory's sample
    (precision/dynamics.py: W the Newton-Euler wrench of the payload, plus the legs' share with
    leg masses); needs ``pose`` with its wrench (:func:`pose_state` with the sample's pose).
    """
    symbolic = isinstance(jac, (ca.SX, ca.MX))
    if objective.kind == "force":
        return driving_forces(jac, wrench(load))
    if objective.kind == "dynamic_force":
        if pose is None or pose.wrench is None:
            raise ValueError(
                "the dynamic_force objective needs the sample's wrench (objectives.pose_state with its pose)"
            )
        jt = pose.loads._call(jac, pose.q, pose.rotation, pose.euler, pose.plat, pose.point, pose.base)[3]
        if symbolic:
            return dynamic_leg_forces(jt, jac, pose.wrench, pose.loads.load)
        return dynamic_leg_forces(
            np.asarray(jt)[None], np.asarray(jac)[None], np.asarray(pose.wrench)[None], pose.loads.load
        )[0]
    if objective.kind == "compliance":
        if pose is None:
            raise ValueError("the compliance objective needs the pose's state (objectives.pose_state)")
        return compliance_entries(pose, jac, objective.rows, objective.characteristic_length)
    rows = [OUTPUT_ROWS.index(r) for r in objective.rows]
    scale = [1.0 if r < 3 else objective.characteristic_length for r in rows]
    if symbolic:
        return ca.vec(ca.vertcat(*(scale[i] * jac[r, :] for i, r in enumerate(rows))).T)
    sub = np.asarray(jac)[rows, :] * np.asarray(scale)[:, None]
    return sub.ravel()


def pose_entry_labels(objective, n_act, n_poses) -> list:
    """``pose k <entry>`` for every pose, in the order the NLP stacks the entries."""
    labels = entry_labels(objective, n_act)
    return [f"pose {k + 1} {lab}" for k in range(n_poses) for lab in labels]


def entry_labels(objective, n_act) -> list:
    """Names of the entries, in the order of :func:`objective_entries`."""
    if objective.kind == "force":
        return [f"F{i + 1}" for i in range(n_act)]
    if objective.kind == "robust":  # the worst-case bounds of design/robust.py
        return ["worst-case X", "worst-case Y", "worst-case Z"]
    if objective.kind == "dynamic_force":
        return [f"dynamic f{i + 1}" for i in range(n_act)]
    if objective.kind == "compliance":
        return [f"deflection {r}" for r in objective.rows]
    return [f"d{r}/dq{i + 1}" for r in objective.rows for i in range(n_act)]
