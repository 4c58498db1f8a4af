"""The 6-RUS's closed-form inverse kinematics, as the initial configuration of a platform pose.

A ``model: rus_hexapod`` problem (:mod:`casadi_pm.spec.rus_hexapod`) is a DH-loop problem,
whose platform poses are solved by Newton on the closure and the pose together
(:meth:`~casadi_pm.numeric.kinematics.Kinematics.solve_ik`); Newton needs a start near
the configuration.  Here it is computed exactly, from the template's DH matrices evaluated
at the design (so the geometry is the one the model is built from, whatever expressions
the file wrote):

* leg k's motor frame F_k (origin the motor B_k; x the crank's zero direction u_k, y the
  vertical, z the motor axis a_k = x x y) and its platform joint P_k = t + R p_k;
* the crank angle from a cos q + b sin q = c (a = 2 crank d.u_k, b = 2 crank d.z,
  c = |d|^2 + crank^2 - rod^2, d = P_k - B_k): q = atan2(b, a) - e acos(c / |(a, b)|),
  where the elbow sign e = sign(a_k . ((C_k - B_k) x (P_k - C_k))) is the leg's working
  mode.  d|P_k - C_k|^2/dq = -2 a_k . ((C_k - B_k) x (P_k - C_k)), so the root
  atan2(b, a) - acos(..) is e = +1 and atan2(b, a) + acos(..) is e = -1;
* the universal joint (u1, u2) from the rod's direction in the crank tip's frame, the
  spherical joint (s1, s2, s3) from the rotation left between the rod and the platform
  (a z-x-z decomposition with both twists pi/2; the branch sin s2 > 0, cos u2 > 0).

The working mode is the home configuration's (:data:`HOME_ELBOW`): cranks horizontal
(q = 0), the rods rising from the crank tips to the platform above them, so that
(P_k - C_k) . z > 0 where d C_k / dq = crank z: e = +1 on every leg.  The same sign at
every pose keeps the design on the home configuration's branch; the other branch (the
crank folded under its rod) is another assembly of the same platform pose.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AssemblyError
from ..spec.expr import resolve_all

HOME_ELBOW = 1  # every leg's elbow sign in the home configuration (module docstring)
LEGS = 6


def _dh(theta, s, a, alpha) -> np.ndarray:
    """The 4x4 DH matrix Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha), [R t; 0 1]."""
    ct, st, ca_, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [[ct, -st * ca_, st * sa, a * ct], [st, ct * ca_, -ct * sa, a * st], [0.0, sa, ca_, s], [0.0, 0.0, 0.0, 1.0]]
    )


def _rz(angle) -> np.ndarray:
    return _dh(angle, 0.0, 0.0, 0.0)


def _decompose(rot) -> tuple:
    """(s1, s2, s3) with rot = Rz(s1) Rx(pi/2) Rz(s2) Rx(pi/2) Rz(s3), sin s2 >= 0."""
    s2 = math.acos(max(-1.0, min(1.0, -rot[2, 2])))
    return math.atan2(rot[1, 2], rot[0, 2]), s2, math.atan2(-rot[2, 1], rot[2, 0])


def numeric_env(problem, design) -> dict:
    """name -> value: the design, the parameters, and every joint and actuator zero."""
    mech = problem.mechanism
    env = {n: float(v) for n, v in zip(problem.design_names, np.asarray(design, float))}
    resolve_all(problem.parameters, env)
    env.update(dict.fromkeys((*mech.joints, *mech.actuators), 0.0))
    return env


def numeric_matrices(problem, design) -> dict:
    """Every DH matrix of the problem (4x4 NumPy) at ``design``, its joints and actuators zero:
    a matrix whose ``theta`` is a joint is then Rot_z(joint) times it."""
    mech = problem.mechanism
    env = numeric_env(problem, design)
    return {
        name: _dh(*(getattr(mat, f).value(env) for f in ("theta", "s", "a", "alpha")))
        for name, mat in mech.matrices.items()
    }


class RUSGeometry:
    """The template's DH matrices at one design (joint values zero), and what the inverse
    kinematics reads from them."""

    def __init__(self, problem, design):
        self.m = numeric_matrices(problem, design)
        self.joints = problem.mechanism.joints
        self.platform_point = np.asarray(problem.platform.point, float)

    def motor_frame(self, k) -> np.ndarray:
        """F_k (k = 1..6): origin B_k, x u_k, y the vertical, z the motor axis."""
        m = self.m
        if k == 1:
            return m["L1_B"] @ m["L1_M"]
        return np.linalg.inv(m[f"L{k}_Q"] @ m[f"L{k}_M"] @ m[f"L{k}_Z"])

    def lengths(self, k) -> tuple:
        """(crank, rod) of leg k."""
        m = self.m
        if k == 1:
            return float(m["L1_C"][0, 3]), float(m["L1_R"][0, 3])
        return -float(m[f"L{k}_C"][0, 3]), float(m[f"L{k}_R"][0, 3])

    def configuration(self, point, rot, elbows=(HOME_ELBOW,) * LEGS) -> tuple:
        """(theta, q): the passive joints (in the problem's joint order) and crank angles
        placing the platform point P at ``point`` with rotation ``rot``; AssemblyError
        naming the leg where a rod cannot reach."""
        rot = np.asarray(rot, float).reshape(3, 3)
        tp = np.eye(4)
        tp[:3, :3] = rot
        tp[:3, 3] = np.asarray(point, float) - rot @ self.platform_point
        m = self.m
        values: dict = {}
        q = np.zeros(LEGS)
        for k in range(1, LEGS + 1):
            frame = self.motor_frame(k)
            crank, rod = self.lengths(k)
            if k == 1:  # the spherical joint's frame before its last turn: the platform, L1_O and L1_S3 undone
                f3 = tp @ np.linalg.inv(m["L1_S3"] @ m["L1_O"])
            else:  # the platform frame, then L<k>_P
                f3 = tp @ m[f"L{k}_P"]
            joint = f3[:3, 3]
            d = joint - frame[:3, 3]
            a, b = 2 * crank * d @ frame[:3, 0], 2 * crank * d @ frame[:3, 1]
            c = d @ d + crank**2 - rod**2
            rho = math.hypot(a, b)
            if rho == 0 or abs(c) > rho:
                raise AssemblyError(
                    f"rus_hexapod inverse kinematics: leg {k}'s rod ({rod:.6g}) cannot reach its platform joint "
                    f"at {np.array2string(joint, precision=6)} from its crank ({crank:.6g}) at "
                    f"{np.array2string(frame[:3, 3], precision=6)}: the pose is beyond this design's reach"
                )
            qk = math.atan2(b, a) - elbows[k - 1] * math.acos(c / rho)
            q[k - 1] = math.remainder(qk, 2 * math.pi)
            after_crank = frame @ _rz(q[k - 1])  # origin B_k, x along the crank
            tip = after_crank[:3, 3] + crank * after_crank[:3, 0]
            if k == 1:
                local = after_crank[:3, :3].T @ (joint - tip) / rod
                u2 = math.asin(max(-1.0, min(1.0, local[2])))
                u1 = math.atan2(local[1], local[0])
                rod_frame = after_crank @ m["L1_C"] @ _rz(u1) @ m["L1_U"] @ _rz(u2) @ m["L1_R"]
                s = _decompose(rod_frame[:3, :3].T @ f3[:3, :3])
            else:
                local = after_crank[:3, :3].T @ (tip - joint) / rod
                u2 = math.asin(max(-1.0, min(1.0, local[2])))
                u1 = math.atan2(-local[1], local[0])
                rod_frame = after_crank @ np.linalg.inv(m[f"L{k}_U"] @ _rz(u1) @ m[f"L{k}_C"]) @ _rz(-u2)
                s = _decompose(f3[:3, :3].T @ rod_frame[:3, :3])
            values.update({f"u1_{k}": u1, f"u2_{k}": u2, f"s1_{k}": s[0], f"s2_{k}": s[1], f"s3_{k}": s[2]})
        return np.array([values[j] for j in self.joints]), q


def elbow_signs(geometry: RUSGeometry, q, platform_joints) -> np.ndarray:
    """Each leg's elbow sign a_k . ((C_k - B_k) x (P_k - C_k)) (its sign: +1, -1; 0 on the
    serial singularity) at crank angles ``q`` with the platform joints ``platform_joints`` (6, 3)."""
    out = np.zeros(LEGS)
    for k in range(1, LEGS + 1):
        frame = geometry.motor_frame(k)
        crank, _ = geometry.lengths(k)
        after = frame @ _rz(float(q[k - 1]))
        arm = crank * after[:3, 0]
        out[k - 1] = np.sign(
            frame[:3, 2] @ np.cross(arm, np.asarray(platform_joints[k - 1], float) - (frame[:3, 3] + arm))
        )
    return out


def initial_configuration(problem, point, rot, design) -> tuple:
    """(theta, q) of the home configuration's working mode at the platform pose (point, rot)."""
    return RUSGeometry(problem, design).configuration(point, rot)
