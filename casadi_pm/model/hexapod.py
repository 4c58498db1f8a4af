"""Front end: a hexapod by joint coordinates -> :class:`KinematicModel`.

Unknowns are the platform pose (x, y, z, yaw, pitch, roll with R = Rz Ry Rx); leg k joins
base centre b_k (fixed frame) and platform centre c_k (platform frame); its length is
sign_k (q_k + offset_k) (``hexapod.signs``, ``hexapod.offsets``: the actuator reading is
seldom zero at zero length), so the closure is the six equations
|t + R c_k - b_k| - sign_k (q_k + offset_k) = 0 (plus the ``leg_offset_<q>`` deviation
when built with errors: the same convention, so a calibrated offset moves into the file).
UPS, SPS, SPU and UPU legs all constrain exactly the distance between their two joint
centres, so the leg type does not enter the position kinematics (an SPS leg's free spin
about its axis is not a platform motion).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..spec.expr import resolve_all
from ..spec.schema import CirclePoint
from .geometric_errors import ErrorSymbols, error_names
from .kinematic_model import KinematicModel
from .rotations import euler_angles, rotation_zyx


def joint_point(point, env):
    """A joint centre of the spec (Cartesian or on the semi-regular circle) as a 3-vector."""
    if isinstance(point, CirclePoint):
        radius = point.radius.build(env)
        ang = point.centre_deg * np.pi / 180 + point.side * (point.spacing.build(env) / 2)
        return ca.vertcat(radius * ca.cos(ang), radius * ca.sin(ang), 0)
    return ca.vertcat(*(e.build(env) for e in point.coords))


def build(problem, with_errors: bool = False) -> KinematicModel:
    """The model; ``with_errors`` appends the geometric deviations to ``p``
    (:mod:`.geometric_errors`)."""
    mech = problem.mechanism
    theta = ca.SX.sym("pose", 6)
    q = ca.SX.sym("q", 6)
    p = ca.SX.sym("p", len(problem.design))
    err = ErrorSymbols(error_names(problem), with_errors)
    env = {n: p[i] for i, n in enumerate(problem.design_names)}
    resolve_all(problem.parameters, env)
    t = theta[:3]
    rot = rotation_zyx(theta[3], theta[4], theta[5])
    base, plat, closure = [], [], []
    for k, leg in enumerate(mech.legs):
        name = mech.actuators[k]
        b = joint_point(leg.base, env) + err.vector(f"base_joint_{name}")
        c = t + ca.mtimes(rot, joint_point(leg.platform, env) + err.vector(f"platform_joint_{name}"))
        base.append(b.T)
        plat.append(c.T)
        closure.append(ca.norm_2(c - b) - leg.sign * (q[k] + leg.offset + err.get(f"leg_offset_{name}")))
    point = t + ca.mtimes(rot, ca.DM(problem.platform.point) + err.vector("platform_point"))
    reach = _reach(problem)
    ranges = tuple([(-reach, reach)] * 3 + [(-np.pi, np.pi)] * 3)
    p_ext, names = err.extended(p, problem.design_names)
    return KinematicModel(
        name=problem.name,
        unknown_names=mech.joints,
        actuator_names=mech.actuators,
        design_names=names,
        theta=theta,
        q=q,
        p=p_ext,
        closure=ca.vertcat(*closure),
        loop_products=(),
        platform_point=point,
        platform_rotation=rot,
        base_centres=ca.vertcat(*base),
        platform_centres=ca.vertcat(*plat),
        euler=problem.platform.euler,
        sample_ranges=ranges,
        periodic=(False,) * 3 + (True,) * 3,
    )


def _reach(problem) -> float:
    """Largest distance of the platform origin from the base origin the legs allow."""
    env = dict(zip(problem.design_names, problem.design_initial))
    resolve_all(problem.parameters, env)
    size = 0.0
    for leg in problem.mechanism.legs:
        b = np.asarray(ca.DM(ca.evalf(joint_point(leg.base, env)))).ravel()
        c = np.asarray(ca.DM(ca.evalf(joint_point(leg.platform, env)))).ravel()
        size = max(size, float(np.linalg.norm(b) + np.linalg.norm(c)))
    if problem.platform_poses:
        return size + max(float(np.linalg.norm(pose.point)) for pose in problem.poses)
    legs = problem.mechanism.legs
    return size + max(abs(v + leg.offset) for pose in problem.poses for v, leg in zip(pose.q, legs))


def initial_guess(problem, point, rot):
    """Unknowns (platform origin, yaw, pitch, roll) placing point P at ``point`` with rotation ``rot``."""
    rot = np.asarray(rot, float)
    t = np.asarray(point, float) - rot @ np.asarray(problem.platform.point, float)
    yaw, roll, pitch = euler_angles(rot, "zyx")
    return np.array([*t, yaw, pitch, roll])
