"""The rotary Delta's closed-form inverse kinematics, as the initial configuration of a
platform pose.

A ``model: delta`` problem (:mod:`casadi_pm.spec.delta`) is a DH-loop problem whose
platform only translates (``platform.dof: [X, Y, Z]``): a platform pose prescribes the
platform point, its orientation is the one the parallelograms keep (zero; a pose asking
for another is refused where it is read, :mod:`casadi_pm.spec.workspace`).  Newton solves
the closure and the three task equations together
(:meth:`~casadi_pm.numeric.kinematics.Kinematics.solve_ik`) from the configuration
computed here, from the template's DH matrices at the design:

* arm k's motor frame F_k (origin the motor B_k, x the crank's zero direction u_k, y the
  crank's positive turn, z the motor axis a_k) and its lower-bar centre P_k (the platform
  frame's point where the arm's platform hinge sits);
* the crank angle from a cos q + b sin q = c, the crank tip E_k at ``rod`` from P_k
  (:func:`~casadi_pm.model.dh_chase.crank_angle`) on the working mode's branch
  :data:`ELBOW`;
* every hinge from its link's direction (:class:`~casadi_pm.model.dh_chase.DHChain`): the
  rods along w_k = (P_k - E_k) / rod, the bars along a_k, the elbow and platform hinges
  turning the parallelogram's plane (spanned by a_k and w_k) about a_k.

The working mode (:data:`ELBOW`) is the one the shipped ``problems/delta.yaml`` is
analysed in (its assembly.platform_point below the base), with the elbows outside the
rods: a_k . ((E_k - B_k) x (P_k - E_k)) > 0 on every arm (a_k the motor axis, the crank
turning from u_k towards its positive, downward, angle), elbow sign +1; its crank poses
(e.g. q = (0.5, 0.5, 0.5)) come back from their platform points by this root.  The other
root folds the crank up inside its rods (q = -3.03 rad there): another assembly of the
same platform point.
"""

from __future__ import annotations

import numpy as np

from .dh_chase import DHChain, across, crank_angle, platform_frame

ELBOW = 1  # every arm's elbow sign in the working mode (module docstring)
ARMS = 3


def _arm_k(k) -> list:
    return [f"E{k}_{s}" for s in ("O", "P", "U", "R", "L", "T", "H", "C", "B", "Z")]


ARM_1 = ["D1_B", "D1_C", "D1_H", "D1_U", "D1_R", "D1_L", "D1_T", "D1_P", "D1_O"]


class DeltaGeometry(DHChain):
    """The Delta template at one design: motors, lengths, and the configuration of a pose."""

    def motor_frame(self, k) -> np.ndarray:
        """F_k at q = 0: origin B_k, x u_k, y the crank's positive turn, z a_k."""
        if k == 1:
            return self.matrix("D1_B")
        return np.linalg.inv(self.matrix(f"E{k}_C") @ self.matrix(f"E{k}_B") @ self.matrix(f"E{k}_Z"))

    def lower_bar(self, k, tp) -> np.ndarray:
        """P_k, the centre of arm k's lower bar, with the platform frame at ``tp``."""
        if k == 1:
            return (tp @ np.linalg.inv(self.matrix("D1_P") @ self.matrix("D1_O")))[:3, 3]
        return (tp @ self.matrix(f"E{k}_O"))[:3, 3]

    def lengths(self) -> tuple:
        """(crank, rod)."""
        return self.field("D1_C", "a"), self.field("D1_R", "a")

    def configuration(self, point, rot, elbow=ELBOW) -> tuple:
        """(theta, q) placing the platform point at ``point`` (the rotation ``rot``: the
        parallelograms' own, identity); AssemblyError naming the arm that cannot reach."""
        tp = platform_frame(point, rot, self.platform_point)
        crank, rod = self.lengths()
        values: dict = {}
        q = np.zeros(ARMS)
        dirs: dict = {}
        for k in range(1, ARMS + 1):
            frame = self.motor_frame(k)
            joint = self.lower_bar(k, tp)
            q[k - 1] = crank_angle(frame, crank, rod, joint, elbow, f"delta inverse kinematics, arm {k}")
            c = np.cos(q[k - 1]) * frame[:3, 0] + np.sin(q[k - 1]) * frame[:3, 1]  # the crank's direction
            elbow_point = frame[:3, 3] + crank * c
            w = (joint - elbow_point) / rod  # the rods' direction, elbow to platform
            a = frame[:3, 2]
            if k == 1:  # out from the base: crank, elbow hinge, rod, bar, platform hinge
                dirs.update({"theta_e_1": across(w, a), "pa1_1": w, "pa2_1": a, "theta_p_1": tp[:3, 0]})
                dirs.update({"pa3_1": -w, "pa4_1": a})
            else:  # back from the platform: platform hinge, rod, bar, elbow hinge to the motor
                dirs.update({f"theta_p_{k}": across(-w, a), f"pa2_{k}": -w, f"pa1_{k}": a, f"theta_e_{k}": c})
                dirs.update({f"pa3_{k}": w, f"pa4_{k}": a})
            values[self.actuator_name(k)] = q[k - 1]
        frames = self.walk(np.eye(4), ARM_1, dirs, values)
        self.walk(frames[ARM_1.index("D1_R")], ["Q1_2", "Q1_3", "Q1_4"], dirs, values)
        for k in (2, 3):
            own = self.walk(frames[-1], _arm_k(k), dirs, values)
            self.walk(own[_arm_k(k).index(f"E{k}_R")], [f"Q{k}_2", f"Q{k}_3", f"Q{k}_4"], dirs, values)
        return self.theta(values), q

    def actuator_name(self, k) -> str:
        """Arm k's actuator: the joint in its crank's matrix."""
        name = "D1_C" if k == 1 else f"E{k}_C"
        (act,) = self.matrices[name].theta.names & self.variables
        return act


def initial_configuration(problem, point, rot, design) -> tuple:
    """(theta, q) of the working mode at the platform pose (point, rot)."""
    return DeltaGeometry(problem, design).configuration(point, rot)
