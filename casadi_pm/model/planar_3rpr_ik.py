"""The planar 3-RPR's inverse kinematics in closed form, as the initial configuration of a
platform pose.

A ``model: planar_3rpr`` problem (:mod:`casadi_pm.spec.planar_3rpr`) moves its platform in
the plane: a platform pose prescribes X, Y and the rotation phi about z
(``platform.dof: [X, Y, phi]``; a pose with z or a tilt other than 0 is refused where it is
read, :mod:`casadi_pm.spec.workspace`).  At a pose the platform points are
B_k = t + R(phi) b_k and each leg length is rho_k = |B_k - A_k| directly; each revolute
joint follows from its link's direction (:class:`~casadi_pm.model.dh_chase.DHChain`):
the legs along A_k B_k, the platform's axes, the base's x axis where leg k (k = 2, 3)
returns to the base.  The result closes every loop exactly, so Newton on the closure and
the three task equations starts at the solution.  Base and platform points are read from
the template's DH matrices at the design (the file's expressions, evaluated).
"""

from __future__ import annotations

import numpy as np

from .dh_chase import DHChain, platform_frame, unit

EZ = np.array([0.0, 0.0, 1.0])
LEG_1 = ["M_1_ax", "M_1_ay", "M_1_A", "M_1_L", "M_1_B", "M_1_P"]


def _leg_k(k) -> list:
    return [f"M_{k}_{s}" for s in ("bx", "by", "B", "L", "A", "ay", "z")]


class RPRGeometry(DHChain):
    """The 3-RPR template at one design: its base and platform points and the
    configuration of a platform pose."""

    def points(self) -> tuple:
        """(A (3, 3), b (3, 3)): the base points in the base frame, the platform points in
        the platform frame (z = 0)."""
        f = self.field
        a = [(f("M_1_ax", "a"), f("M_1_ay", "a"))] + [(-f(f"M_{k}_A", "a"), -f(f"M_{k}_ay", "a")) for k in (2, 3)]
        b = [(-f("M_1_P", "a"), -f("M_1_B", "a"))] + [(f(f"M_{k}_bx", "a"), f(f"M_{k}_by", "a")) for k in (2, 3)]
        return np.array([[x, y, 0.0] for x, y in a]), np.array([[x, y, 0.0] for x, y in b])

    def actuator(self, k) -> str:
        """Leg k's length: the variable of its prismatic matrix."""
        (name,) = self.matrices[f"M_{k}_L"].s.names & self.variables
        return name

    def configuration(self, point, rot) -> tuple:
        """(theta, q): the revolute joints and leg lengths of the platform pose."""
        tp = platform_frame(point, rot, self.platform_point)
        base, plat = self.points()
        joints = (tp[:3, :3] @ plat.T).T + tp[:3, 3]  # B_k in the base frame
        q = np.linalg.norm(joints - base, axis=1)
        values = {self.actuator(k): float(q[k - 1]) for k in (1, 2, 3)}
        # a revolute joint before a leg turns the leg into y (the prismatic matrix's z): x = leg x z
        dirs = {"theta_A1": np.cross(unit(joints[0] - base[0]), EZ), "theta_B1": tp[:3, 1]}
        for k in (2, 3):
            dirs[f"theta_B{k}"] = np.cross(unit(base[k - 1] - joints[k - 1]), EZ)
            dirs[f"theta_A{k}"] = np.array([1.0, 0.0, 0.0])
        frames = self.walk(np.eye(4), LEG_1, dirs, values)
        for k in (2, 3):
            self.walk(frames[-1], _leg_k(k), dirs, values)
        return self.theta(values), q


def initial_configuration(problem, point, rot, design) -> tuple:
    """(theta, q) at the platform pose (point, rot)."""
    return RPRGeometry(problem, design).configuration(point, rot)
