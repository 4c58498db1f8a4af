"""The 3-PRS's inverse kinematics, as the initial configuration of a platform pose.

A ``model: prs3`` problem (:mod:`casadi_pm.spec.prs3`) prescribes the platform's height and
tilts (``platform.dof: [Z, psi, theta]``); X, Y and the yaw phi are the parasitic motions
that follow (a pose giving them other than 0 is refused where it is read,
:mod:`casadi_pm.spec.workspace`).  At a pose (Z, psi, theta):

* the parasitic (X, Y, phi) from the three plane conditions (P_k - B_k) . a_k = 0 (each
  spherical joint stays in its leg's plane): Newton on three equations in three unknowns
  from (0, 0, 0), in NumPy;
* the slider travel from the rod-length sphere on the rail: |P_k - B_k - q_k d_k| = rod,
  q_k = w . d_k - sqrt((w . d_k)^2 - |w|^2 + rod^2), w = P_k - B_k (the slider below the
  spherical joint, the root tests/prs3_oracle.py and the shipped problem take);
* the revolute joint from the rod's direction, the spherical joint's three angles from the
  rotation left between the rod and the platform (Rz Rx(pi/2) Rz Rx(pi/2) Rz, sin s2 >= 0).

Legs 2 and 3 are written platform to base (:func:`~casadi_pm.spec.dh_template.reverse_chain`);
their base-to-platform matrices are read back from it (forward matrix i takes its theta and
s from reversed matrix n - i + 1, its a and alpha from reversed matrix n - i, negated).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AssemblyError
from .dh_chase import DHChain, dh_matrix, platform_frame
from .rotations import rotation_from_euler

SUFFIXES = ("B", "I", "S", "R", "S1", "S2", "S3", "O")  # spec/prs3.py's forward chain
N = len(SUFFIXES)


def _decompose(rot) -> tuple:
    """(s1, s2, s3) with rot = Rz(s1) Rx(pi/2) Rz(s2) Rx(pi/2) Rz(s3), sin s2 >= 0."""
    s2 = math.acos(max(-1.0, min(1.0, -rot[2, 2])))
    return math.atan2(rot[1, 2], rot[0, 2]), s2, math.atan2(-rot[2, 1], rot[2, 0])


class PRSGeometry(DHChain):
    """The 3-PRS template at one design, each leg as its base-to-platform DH matrices."""

    def value(self, name, key, values) -> float:
        env = dict(self.env)
        env.update(dict.fromkeys(self.variables, 0.0))
        env.update(values)
        return getattr(self.matrices[name], key).value(env)

    def forward(self, k, i, values) -> np.ndarray:
        """Leg k's i-th (1..N) base-to-platform DH matrix with the joints of ``values``."""
        if k == 1:
            return self.matrix(f"P1_{SUFFIXES[i - 1]}", values)
        rev = [f"Q{k}_x"] + [f"Q{k}_{s}" for s in reversed(SUFFIXES)]
        zi, xi = rev[N - i + 1], rev[N - i]
        v = self.value
        return dh_matrix(-v(zi, "theta", values), -v(zi, "s", values), -v(xi, "a", values), -v(xi, "alpha", values))

    def joint_of(self, k, i, key="theta") -> str:
        """The joint in leg k's forward matrix i (its theta, or s for the slider)."""
        name = (
            f"P1_{SUFFIXES[i - 1]}" if k == 1 else ([f"Q{k}_x"] + [f"Q{k}_{s}" for s in reversed(SUFFIXES)])[N - i + 1]
        )
        (joint,) = getattr(self.matrices[name], key).names & self.variables
        return joint

    def legs(self) -> list:
        """Per leg (B_k, a_k, d_k, p_k, rod): rail foot, revolute axis, rail direction, the
        platform point in the platform frame, rod length."""
        out = []
        for k in (1, 2, 3):
            t1 = self.forward(k, 1, {})
            t2 = t1 @ self.forward(k, 2, {})
            rod = self.forward(k, 4, {})[0, 3]  # Rot_z(0) Trans_x(rod)
            p = np.linalg.inv(self.forward(k, 7, {}) @ self.forward(k, 8, {}))[:3, 3]
            out.append((t1[:3, 3], t1[:3, 2], t2[:3, 2], p, float(rod)))
        return out

    def parasitic(self, z, psi, theta, legs) -> tuple:
        """(X, Y, phi) of the platform point keeping every spherical joint in its leg's plane."""
        pp = self.platform_point

        def plane(x):
            rot = rotation_from_euler((x[2], psi, theta), "zyx")
            t = np.array([x[0], x[1], z]) - rot @ pp
            return np.array([(t + rot @ p - b) @ a for b, a, _, p, _ in legs]), rot

        # the plane conditions' rounding is eps times the lengths in them
        scale = max(
            [1.0, abs(z), float(np.linalg.norm(pp))]
            + [float(np.linalg.norm(b) + np.linalg.norm(p)) for b, _, _, p, _ in legs]
        )
        x = np.zeros(3)
        for _ in range(50):
            f = plane(x)[0]
            if np.max(np.abs(f)) < 1e-12 * scale:
                break
            jac = np.zeros((3, 3))
            for i in range(3):
                h = np.zeros(3)
                h[i] = 1e-7
                jac[:, i] = (plane(x + h)[0] - plane(x - h)[0]) / 2e-7
            x = x - np.linalg.solve(jac, f)
        else:
            raise AssemblyError(f"prs3 inverse kinematics: no parasitic X, Y, phi found at Z = {z:.6g}")
        return float(x[0]), float(x[1]), float(x[2])

    def configuration(self, point, rot) -> tuple:
        """(theta, q) of the platform pose: its Z and tilts from (point, rot), the parasitic
        X, Y, phi solved; AssemblyError naming the leg whose rod cannot reach its rail."""
        legs = self.legs()
        phi0, psi, theta = _zyx(rot)
        x, y, phi = self.parasitic(float(point[2]), psi, theta, legs)
        rot_p = rotation_from_euler((phi, psi, theta), "zyx")
        tp = platform_frame((x, y, float(point[2])), rot_p, self.platform_point)
        values: dict = {}
        q = np.zeros(3)
        for k, (b, _, d, p, rod) in zip((1, 2, 3), legs):
            joint = tp[:3, :3] @ p + tp[:3, 3]
            w = joint - b
            wd = float(w @ d)
            disc = wd * wd - float(w @ w) + rod * rod
            if disc < 0:
                raise AssemblyError(
                    f"prs3 inverse kinematics: leg {k}'s rod ({rod:.6g}) cannot reach its platform joint at "
                    f"{np.array2string(joint, precision=6)} from its rail: the pose is beyond this design's reach"
                )
            q[k - 1] = wd - math.sqrt(disc)
            values[self.joint_of(k, 3, "s")] = q[k - 1]
            t3 = self.forward(k, 1, values) @ self.forward(k, 2, values) @ self.forward(k, 3, values)
            u = (joint - t3[:3, 3]) / rod
            values[self.joint_of(k, 4)] = math.atan2(u @ t3[:3, 1], u @ t3[:3, 0])
            t4 = t3 @ self.forward(k, 4, values)
            last = self.forward(k, 8, values)
            s = _decompose(t4[:3, :3].T @ tp[:3, :3] @ last[:3, :3].T)
            for i, sk in zip((5, 6, 7), s):
                values[self.joint_of(k, i)] = sk
        return self.theta(values), q


def _zyx(rot) -> tuple:
    r = np.asarray(rot, float).reshape(3, 3)
    return (
        math.atan2(r[1, 0], r[0, 0]),
        math.atan2(r[2, 1], r[2, 2]),
        math.atan2(-r[2, 0], math.hypot(r[2, 1], r[2, 2])),
    )


def initial_configuration(problem, point, rot, design) -> tuple:
    """(theta, q) at the platform pose (point, rot): its Z and tilts; X, Y, phi follow."""
    return PRSGeometry(problem, design).configuration(point, rot)
