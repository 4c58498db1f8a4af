"""What "precision", "driving force" and "compliance" mean as a list of scalars whose max |.|
is minimised.

Shared by the analysis (numbers) and the NLP (CasADi expressions), so the objective an
optimum is judged by is the one it was optimised for.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.statics import driving_forces, wrench
from ..precision.stiffness import LoadedPose, compliance_entries, load_model
from ..spec.schema import OUTPUT_ROWS

# The kinds :func:`objective_entries` computes from the platform Jacobian and the load alone
# (robust design has variables and rows of its own, design/robust.py): the kinds a Pareto
# front (design/pareto.py) can trade against each other.
ENTRY_KINDS = ("precision", "force", "compliance")  # the kinds a Pareto front may pair


def pose_state(problem, q, rotation, euler):
    """The :class:`~casadi_pm.precision.stiffness.LoadedPose` :func:`objective_entries` needs
    for the compliance objective (actuators, platform rotation and Euler angles of the pose;
    numbers or CasADi symbols); None for a problem without stiffness and payload."""
    if problem.stiffness is None and problem.payload is None:
        return None
    return LoadedPose(load_model(problem), q, rotation, euler)


def objective_entries(jac, objective, load, pose=None):
    """Entries e_k of a 6 x m platform Jacobian; the objective value is max_k |e_k|.

    precision: the chosen rows of J; orientation rows are multiplied by the
    characteristic length so that every entry is a length ratio.
    force: the driving forces F_i = -sum_r load_r J_ri (section 3, eq. 7).
    compliance: the chosen rows of the platform's deflection under the payload and the load
    (precision/stiffness.py; rotations times the characteristic length); needs ``pose``
    (:func:`pose_state`).
    """
    symbolic = isinstance(jac, (ca.SX, ca.MX))
    if objective.kind == "force":
        return driving_forces(jac, wrench(load))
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
    if objective.kind == "compliance":
        return [f"deflection {r}" for r in objective.rows]
    return [f"d{r}/dq{i + 1}" for r in objective.rows for i in range(n_act)]
