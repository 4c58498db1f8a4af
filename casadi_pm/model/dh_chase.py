"""Joint values of a DH-loop template from the directions of its links.

A family template (:mod:`casadi_pm.spec.delta`, ...) writes its mechanism as DH matrices
``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)`` whose ``theta`` is a revolute
joint plus a constant (``pa1_1 - pi/2``, ``-q_2``).  Once the closed-form inverse
kinematics of the family has placed every link (the elbows, the rods, the platform), each
revolute joint follows from one direction: the x axis after its ``Rot_z(theta)`` is the
link it turns, so ``theta = atan2(d . y, d . x)`` in the frame before the matrix, with d
that link's direction in the fixed frame.  :class:`DHChain` walks a chain of the
template's matrices, evaluated at the design, and fills in the joints it meets from such
directions; the family's module says which direction each joint turns.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AssemblyError
from ..spec.expr import resolve_all


def dh_matrix(theta, s, a, alpha) -> np.ndarray:
    """The 4x4 DH matrix Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha), [R t; 0 1]."""
    ct, st, ca_, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [[ct, -st * ca_, st * sa, a * ct], [st, ct * ca_, -ct * sa, a * st], [0.0, sa, ca_, s], [0.0, 0.0, 0.0, 1.0]]
    )


class DHChain:
    """The template's DH matrices at one design, and its joints filled in from directions."""

    def __init__(self, problem, design):
        mech = problem.mechanism
        env = {n: float(v) for n, v in zip(problem.design_names, np.asarray(design, float))}
        resolve_all(problem.parameters, env)
        self.env = env
        self.matrices = mech.matrices
        self.variables = frozenset((*mech.joints, *mech.actuators))
        self.joints = tuple(mech.joints)
        self.platform_point = np.asarray(problem.platform.point, float)

    def matrix(self, name, values=None) -> np.ndarray:
        """Matrix ``name`` with the joints of ``values`` (the others 0)."""
        env = dict(self.env)
        env.update(dict.fromkeys(self.variables, 0.0))
        env.update(values or {})
        mat = self.matrices[name]
        return dh_matrix(*(getattr(mat, f).value(env) for f in ("theta", "s", "a", "alpha")))

    def field(self, name, key) -> float:
        """Field ``key`` (theta, s, a, alpha) of matrix ``name`` with every joint at 0."""
        env = dict(self.env)
        env.update(dict.fromkeys(self.variables, 0.0))
        return getattr(self.matrices[name], key).value(env)

    def walk(self, frame, chain, directions, values) -> list:
        """The frames after each matrix of ``chain`` from ``frame``: a joint in a matrix's
        theta that ``values`` does not hold yet is set (into ``values``) so that the x axis
        after its Rot_z is along ``directions[joint]`` (fixed frame)."""
        out = []
        for name in chain:
            theta = self.matrices[name].theta
            for joint in sorted((theta.names & self.variables) - set(values)):
                d = np.asarray(directions[joint], float)
                # the direction's part in the plane the joint turns in; a direction along the
                # joint axis leaves the joint undetermined: the configuration is singular there
                x, y = d @ frame[:3, 0], d @ frame[:3, 1]
                if math.hypot(x, y) < 1e-9 * max(float(np.linalg.norm(d)), 1.0):
                    raise AssemblyError(f"{name}: joint {joint} is undetermined (its link along its axis)")
                env = dict(self.env)
                env.update(dict.fromkeys(self.variables, 0.0))
                env.update(values)
                offset = theta.value(env)
                env[joint] = 1.0
                slope = theta.value(env) - offset  # +1 or -1 in the templates
                values[joint] = math.remainder((math.atan2(y, x) - offset) / slope, 2 * math.pi)
            frame = frame @ self.matrix(name, values)
            out.append(frame)
        return out

    def theta(self, values) -> np.ndarray:
        """The passive joints in the problem's order."""
        return np.array([values[j] for j in self.joints])


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def across(d, axis) -> np.ndarray:
    """The unit part of ``d`` perpendicular to the unit ``axis``."""
    d = np.asarray(d, float)
    return unit(d - (d @ axis) * axis)


def platform_frame(point, rot, platform_point) -> np.ndarray:
    """The platform frame [R t; 0 1] placing the platform point at ``point`` with rotation ``rot``."""
    rot = np.asarray(rot, float).reshape(3, 3)
    tp = np.eye(4)
    tp[:3, :3] = rot
    tp[:3, 3] = np.asarray(point, float) - rot @ platform_point
    return tp


def crank_angle(frame, crank, rod, joint, elbow, what) -> float:
    """The crank angle q (about ``frame``'s z, 0 along its x) putting the crank tip
    C = B + crank (cos q x + sin q y) at ``rod`` from ``joint``: a cos q + b sin q = c with
    a = 2 crank d.x, b = 2 crank d.y, c = |d|^2 + crank^2 - rod^2, d = joint - B;
    q = atan2(b, a) - elbow acos(c / |(a, b)|), the elbow sign
    sign(z . ((C - B) x (joint - C))) (d|joint - C|^2/dq = -2 z . ((C - B) x (joint - C)))."""
    d = np.asarray(joint, float) - frame[:3, 3]
    a, b = 2 * crank * d @ frame[:3, 0], 2 * crank * d @ frame[:3, 1]
    c = d @ d + crank**2 - rod**2
    rho = math.hypot(a, b)
    if rho == 0 or abs(c) > rho:
        raise AssemblyError(
            f"{what}: the rod ({rod:.6g}) cannot reach its platform joint at {np.array2string(joint, precision=6)} "
            f"from its crank ({crank:.6g}) at {np.array2string(frame[:3, 3], precision=6)}: the joint is "
            + ("too far from the motor" if c > 0 else "too close to the motor")
            + " for this design's crank and rod (the pose is out of its reach)"
        )
    return math.remainder(math.atan2(b, a) - elbow * math.acos(c / rho), 2 * math.pi)
