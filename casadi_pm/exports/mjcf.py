"""A design as a MuJoCo model (MJCF XML): ``pm-optimize --export-mjcf FILE.xml``.

MuJoCo simulates trees of bodies; a parallel manipulator's closed chains become a tree
plus equality constraints.  The model written here, for the selected assembly mode of one
analysed pose of a design (the first pose by default):

- ``base``: a static body (its geom a disc through the base joint centres), with a
  site ``base_joint_<q>`` at each base joint centre.
- per leg ``<q>`` (the actuator's name): a body ``leg_<q>_cylinder`` at the base joint
  centre whose local z axis points along the leg (towards the platform joint centre),
  jointed to the base by a ball joint ``leg_<q>_ball``, or by two hinges
  ``leg_<q>_u1``, ``leg_<q>_u2`` (about the cylinder's local x and y axes) for a hexapod
  leg whose type starts with U; its child ``leg_<q>_rod`` moves along the leg on the slide
  joint ``<q>`` (the actuator).  The slide's value *is* the actuator value q of our model:
  its axis is ``sign * z`` and its ``ref`` the analysed q, so the leg length (distance of
  the joint centres) is ``sign * q + offset``, as the export checks (below).  Its
  ``range`` is ``constraints.stroke`` when the problem gives one; without a stroke the
  slide is left unlimited (no range is invented).  The rod carries a site ``leg_<q>_tip``
  at the platform joint centre.  Geoms ``leg_<q>_cylinder`` and ``leg_<q>_rod``: capsules
  of the declared leg bodies (``constraints.leg_clearance``; :mod:`.mjcf_dynamics`).
- ``platform``: a free body (``freejoint``) whose frame is the analysed platform point P
  with the platform's orientation R; sites ``platform_point`` (P) and
  ``platform_joint_<q>`` at ``R^T (c_k - P)``, the platform joint centres in that frame.
- loop closure: one equality ``connect`` ``loop_<q>`` per leg between the rod tip
  (``anchor`` in the rod's frame) and the platform: a spherical joint at the platform joint
  centre.  MuJoCo places body2's anchor from the model's reference configuration, which
  is the analysed pose (every body is written where it is there), so the constraints hold
  exactly at it.  A U joint on the platform side is modelled as spherical too: the
  position kinematics of every leg type here is the distance of its joint centres.
- actuators: a ``position`` actuator ``<q>`` per slide (``ctrlrange`` the stroke if
  given), so ``data.ctrl`` takes actuator values in the units of q.
- keyframe ``analysed``: ``qpos`` and ``ctrl`` of the analysed pose.

The problem has no inertia data: masses are those of solid aluminium bodies of the shapes
drawn, the servo gains, damping, timestep and equality solver settings are scaled to them
(:mod:`.mjcf_dynamics`), so that with the gravity off (``option gravity="0 0 0"``: the
problem does not say which way is down) setting ``ctrl`` to another pose's actuator values
brings the platform to the pose of our direct kinematics within 1e-6 of the machine's
size in 0.26-0.30 s of simulated time, with the loops closed to 6e-8 of the size
throughout, measured at every size from 0.09 m to 6 m legs (tests/oracles/test_mjcf.py).
Contacts are off (legs may cross the discs).

Which mechanisms: those whose legs are straight lines from a base joint centre to a
platform joint centre, with one actuator per leg equal to the leg length up to a sign
and an offset (the hexapod front end, the DH loops of the paper's example).  Checked at
the analysed configuration from the model's own Functions: by the implicit-function
theorem the base joint centres do not move with q, the platform joint centres are fixed in
the platform frame, and d(leg length k)/dq is ``+-1`` in column k and 0 elsewhere; any
other mechanism is refused with a :class:`~casadi_pm.errors.ProblemError`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Tuple

import casadi as ca
import numpy as np

from ..atomic import special_kind, write_atomic
from ..errors import KinematicsError, OutputError, ProblemError
from ..results import types as T
from . import mjcf_dynamics as D

KEYFRAME = "analysed"
CHECK_TOL = 1e-8  # the derivative checks of the leg model (exact in exact arithmetic)


@dataclass(frozen=True)
class Leg:
    """One leg of the export: a line from ``base`` (fixed frame) to ``platform_local``
    (platform frame), its actuator reading ``q = (length - offset) / sign``."""

    name: str
    base: np.ndarray
    tip: np.ndarray  # platform joint centre at the analysed pose, fixed frame
    platform_local: np.ndarray
    q: float
    sign: float
    offset: float
    universal: bool  # U joint at the base (two hinges), else spherical (ball)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.tip - self.base))


@dataclass(frozen=True)
class Pose:
    """The analysed pose the model is written at."""

    point: np.ndarray
    rotation: np.ndarray
    legs: Tuple[Leg, ...]


# ----------------------------------------------------------------------------- which design, which pose


def analysed_mode(result: T.Result, pose: int = 0) -> Tuple[T.Mode, dict, str]:
    """(selected mode, design values, "final" or "initial") of ``result`` at ``pose``: the
    final design of an optimisation whose final design was analysed (as ``--export-c``:
    else the initial one), the initial one of an analysis."""
    if not 0 <= pose < len(result.poses):
        raise ProblemError("pose", f"expected a pose index 0..{len(result.poses) - 1}, found {pose}")
    rec = result.poses[pose]
    if isinstance(rec.final, T.PoseDesign) and result.design.final is not None:
        return rec.final.selected, result.design.final, "final"
    if not isinstance(rec.initial, T.PoseDesign):
        raise KinematicsError(
            f"the design has no analysed configuration at pose {pose + 1} to export: {rec.initial.error}"
        )
    return rec.initial.selected, result.design.initial, "initial"


def leg_model(problem, functions, mode: T.Mode, p, target: str = "MuJoCo") -> Pose:
    """The legs of ``mode`` (a configuration of ``problem`` at design ``p``), checked to be
    base-point-to-platform-point lines whose length is its own actuator up to sign and offset
    (``target``: the export named in the refusals)."""
    m = functions.model
    n = m.n_actuators
    theta = np.array([mode.joints[k] for k in m.unknown_names], float)
    q = np.array([mode.actuators[k] for k in m.actuator_names], float)
    p = np.asarray(p, float)
    if m.base_centres.shape != (n, 3) or m.platform_centres.shape != (n, 3):
        raise ProblemError("legs", f"cannot export to {target}: {n} actuators but {m.base_centres.shape[0]} legs")
    base, plat = m.base_centres, m.platform_centres
    local = ca.mtimes(plat - ca.repmat(m.platform_point.T, n, 1), m.platform_rotation)  # rows R^T (c_k - P)
    length = ca.sqrt(ca.sum2((plat - base) ** 2))
    watched = ca.vertcat(ca.vec(base), ca.vec(local), length)
    f = ca.Function(
        "mjcf_leg_check",
        [m.theta, m.q, m.p],
        [watched, ca.jacobian(watched, m.theta), ca.jacobian(watched, m.q)],
    )
    values, d_theta, d_q = (np.array(v) for v in f(theta, q, p))
    dth_dq = np.array(functions.platform_jacobian(theta, q, p)[1])
    total = d_q + d_theta @ dth_dq  # d(watched)/dq along the closure (implicit-function theorem)
    values = values.ravel()
    scale = max(1.0, float(np.max(np.abs(values[: 6 * n]))))
    moving = np.max(np.abs(total[: 6 * n]), axis=1).reshape(2, 3, n).max(axis=1)
    for k, name in enumerate(m.actuator_names):
        if moving[0, k] > CHECK_TOL * scale or moving[1, k] > CHECK_TOL * scale:
            part = "base" if moving[0, k] > CHECK_TOL * scale else "platform"
            raise ProblemError(
                "legs",
                f"cannot export to {target}: the {part} joint centre of leg {k + 1} ({name}) is not fixed on the "
                f"{part} (it moves with the actuators by {moving[:, k].max():.3g} per unit of q); only legs that "
                f"are lines from a base point to a platform point can be exported",
            )
    dl = total[6 * n :]
    signs = np.sign(np.diag(dl))
    off = dl - np.diag(np.diag(dl))
    for k, name in enumerate(m.actuator_names):
        if abs(abs(dl[k, k]) - 1) > CHECK_TOL or np.max(np.abs(off[k])) > CHECK_TOL:
            raise ProblemError(
                "legs",
                f"cannot export to {target}: the length of leg {k + 1} (between its joint centres) is not its "
                f"actuator {name} up to a sign and an offset (d length/dq = "
                f"{np.array2string(dl[k], precision=4)}); only legs driven along their own axis can be exported",
            )
    point, rot = np.asarray(mode.platform_point, float), np.asarray(mode.orientation, float)
    b_all, c_all = np.asarray(mode.joint_centres.base, float), np.asarray(mode.joint_centres.platform, float)
    types = [getattr(leg, "type", "") for leg in getattr(problem.mechanism, "legs", ())]
    legs = []
    for k, name in enumerate(m.actuator_names):
        length_k = float(np.linalg.norm(c_all[k] - b_all[k]))
        if not length_k > 1e-9 * scale:
            raise KinematicsError(f"leg {k + 1} ({name}) has zero length at the analysed pose: no axis to export")
        legs.append(
            Leg(
                name=name,
                base=b_all[k],
                tip=c_all[k],
                platform_local=rot.T @ (c_all[k] - point),
                q=float(q[k]),
                sign=float(signs[k]),
                offset=length_k - float(signs[k]) * float(q[k]),
                universal=k < len(types) and types[k].startswith("U"),
            )
        )
    return Pose(point, rot, tuple(legs))


# ----------------------------------------------------------------------------- geometry helpers


def quaternion(rot) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method), w >= 0."""
    r = np.asarray(rot, float)
    tr = np.trace(r)
    cands = [tr, r[0, 0], r[1, 1], r[2, 2]]
    i = int(np.argmax(cands))
    if i == 0:
        s = 2 * np.sqrt(1 + tr)
        qv = [s / 4, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif i == 1:
        s = 2 * np.sqrt(1 + r[0, 0] - r[1, 1] - r[2, 2])
        qv = [(r[2, 1] - r[1, 2]) / s, s / 4, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif i == 2:
        s = 2 * np.sqrt(1 - r[0, 0] + r[1, 1] - r[2, 2])
        qv = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, s / 4, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2 * np.sqrt(1 - r[0, 0] - r[1, 1] + r[2, 2])
        qv = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, s / 4]
    out = np.array(qv, float)
    out /= np.linalg.norm(out)
    return out if out[0] >= 0 else -out


def frame_along(axis) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector ``axis``."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    a = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = a - (a @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _num(x) -> str:
    """A number as MJCF text: the shortest decimal that reads back to the same double."""
    v = float(x)
    return "0" if v == 0 else repr(v)


def _vec(v) -> str:
    return " ".join(_num(x) for x in np.asarray(v, float).ravel())


def _disc_geom(parent: ET.Element, name: str, disc: D.Disc, **attrs) -> None:
    half = 0.5 * disc.thickness * disc.normal
    ends = np.r_[disc.centre - half, disc.centre + half]
    ET.SubElement(parent, "geom", name=name, type="cylinder", fromto=_vec(ends), size=_num(disc.radius), **attrs)


# ----------------------------------------------------------------------------- the XML tree


def model_head(name: str, head: str, about: str, site_radius: float) -> ET.Element:
    """The ``<mujoco>`` element of every export up to its worldbody: the two comments (what it
    is, what it is made of), the compiler, the solver options (gravity and contacts off) and
    the defaults (geoms, sites of ``site_radius``, the loop equalities' softness)."""
    root = ET.Element("mujoco", model=name)
    root.append(ET.Comment(head))
    root.append(ET.Comment(about))
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = ET.SubElement(
        root,
        "option",
        gravity="0 0 0",
        timestep=_num(D.TIMESTEP),
        integrator=D.INTEGRATOR,
        solver="Newton",
        iterations=str(D.SOLVER_ITERATIONS),
        tolerance=_num(D.SOLVER_TOLERANCE),
    )
    ET.SubElement(option, "flag", contact="disable")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", density=_num(D.DENSITY), rgba="0.6 0.6 0.7 1")
    ET.SubElement(default, "site", size=_num(site_radius), rgba="0.9 0.3 0.2 1")
    loop = _vec([D.LOOP_TIMECONST, 1.0])
    imp = _vec([D.LOOP_IMPEDANCE, D.LOOP_IMPEDANCE, 0.001, 0.5, 2])
    ET.SubElement(default, "equality", solref=loop, solimp=imp)
    return root


def mjcf_tree(name: str, pose: Pose, stroke=None, body: Optional[D.LegBody] = None, source: str = "") -> ET.Element:
    """The ``<mujoco>`` element of the model (layout in the module docstring; inertia, gains
    and solver settings in :mod:`.mjcf_dynamics`)."""
    legs = pose.legs
    size = float(np.mean([leg.length for leg in legs]))
    body = body or D.leg_body(None, size)
    r = body.largest_radius
    root = model_head(
        name,
        f"{MARK[4:]}{source or name}; keyframe '{KEYFRAME}' is that pose ",
        f" leg bodies: {body.source}; masses: solid bodies of density {D.DENSITY:g} per cubic length unit "
        "(the problem has no inertia data); servo gains scaled to them (casadi_pm/exports/mjcf_dynamics.py); "
        "gravity is off ",
        r,
    )
    world = ET.SubElement(root, "worldbody")

    platform_disc = D.fitted_disc([leg.platform_local for leg in legs], r)
    servo = D.servo(pose, body, platform_disc)
    root.insert(
        2,
        ET.Comment(
            f" servo: armature {_num(servo.armature)} = {D.ARMATURE_RATIO:g} x the largest inertia on one actuator "
            f"({_num(servo.heaviest)}), kp {_num(servo.kp)}, damping {_num(servo.damping)}: critically damped at "
            f"{D.OMEGA_N:g} rad/s "
        ),
    )

    base = ET.SubElement(world, "body", name="base")
    _disc_geom(base, "base", D.fitted_disc([leg.base for leg in legs], r))
    if stroke is None:
        base.append(ET.Comment(" no constraints.stroke in the problem: the slides are unlimited "))
    for k, leg in enumerate(legs):
        ET.SubElement(base, "site", name=f"base_joint_{leg.name}", pos=_vec(leg.base))
        frame = frame_along(leg.tip - leg.base)
        cyl = ET.SubElement(
            base, "body", name=f"leg_{leg.name}_cylinder", pos=_vec(leg.base), quat=_vec(quaternion(frame))
        )
        if leg.universal:
            ET.SubElement(cyl, "joint", name=f"leg_{leg.name}_u1", type="hinge", axis="1 0 0")
            ET.SubElement(cyl, "joint", name=f"leg_{leg.name}_u2", type="hinge", axis="0 1 0")
        else:
            ET.SubElement(cyl, "joint", name=f"leg_{leg.name}_ball", type="ball")
        d = leg.length
        cyl_part, rod_part = body.segments(d)
        ET.SubElement(
            cyl,
            "geom",
            name=f"leg_{leg.name}_cylinder",
            type="capsule",
            fromto=_vec([0, 0, cyl_part[0], 0, 0, cyl_part[1]]),
            size=_num(cyl_part[2]),
        )
        rod = ET.SubElement(cyl, "body", name=f"leg_{leg.name}_rod")
        slide = {
            "name": leg.name,
            "type": "slide",
            "axis": _vec([0, 0, leg.sign]),
            "ref": _num(leg.q),
            "armature": _num(servo.armature),
            "damping": _num(servo.damping),
        }
        if stroke is not None:
            slide["range"] = _vec(stroke[k])
        ET.SubElement(rod, "joint", slide)
        ET.SubElement(
            rod,
            "geom",
            name=f"leg_{leg.name}_rod",
            type="capsule",
            fromto=_vec([0, 0, rod_part[0], 0, 0, rod_part[1]]),
            size=_num(rod_part[2]),
            rgba="0.8 0.8 0.8 1",
        )
        ET.SubElement(rod, "site", name=f"leg_{leg.name}_tip", pos=_vec([0, 0, d]))

    rot = pose.rotation
    plat = ET.SubElement(world, "body", name="platform", pos=_vec(pose.point), quat=_vec(quaternion(rot)))
    ET.SubElement(plat, "freejoint", name="platform")
    _disc_geom(plat, "platform", platform_disc, rgba="0.3 0.5 0.8 1")
    ET.SubElement(plat, "site", name="platform_point", pos="0 0 0")
    for leg in legs:
        ET.SubElement(plat, "site", name=f"platform_joint_{leg.name}", pos=_vec(leg.platform_local))

    eq = ET.SubElement(root, "equality")
    for leg in legs:
        ET.SubElement(
            eq,
            "connect",
            name=f"loop_{leg.name}",
            body1=f"leg_{leg.name}_rod",
            body2="platform",
            anchor=_vec([0, 0, leg.length]),
        )
    act = ET.SubElement(root, "actuator")
    for k, leg in enumerate(legs):
        attrs = {"name": leg.name, "joint": leg.name, "kp": _num(servo.kp)}
        if stroke is not None:
            attrs["ctrlrange"] = _vec(stroke[k])
        ET.SubElement(act, "position", attrs)

    qpos: List[float] = []
    for leg in legs:
        qpos += [0.0, 0.0] if leg.universal else [1.0, 0.0, 0.0, 0.0]
        qpos.append(leg.q)
    qpos += list(pose.point) + list(quaternion(pose.rotation))
    keys = ET.SubElement(root, "keyframe")
    ET.SubElement(keys, "key", name=KEYFRAME, qpos=_vec(qpos), ctrl=_vec([leg.q for leg in legs]))
    return root


MARK = "<!-- generated by casadi_pm: "


def is_ours(head: bytes) -> bool:
    """True if a file beginning with ``head`` is a model this module wrote (its first
    comment), so replacing it loses nothing of the user's."""
    first = head.split(b"\n", 2)
    return head.startswith(b"<mujoco model=") and len(first) > 1 and first[1].strip().startswith(MARK.encode())


def mjcf_text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def check_model(problem) -> None:
    """Refuse (ProblemError), before any work, a joint-by-joint mechanism (a family template,
    a lower-mobility DH problem) whose DH fields :mod:`.mjcf_loops` cannot write as joints
    (:func:`.urdf_loops.check_loops`); the leg export's checks need the analysed pose."""
    from .urdf_loops import by_loops, check_loops

    if by_loops(problem):
        check_loops(problem, "MuJoCo")


def write_mjcf(path, problem, functions, result: T.Result, pose: int = 0) -> Path:
    """Write the MuJoCo model of ``result``'s design (see :func:`analysed_mode`) at ``pose``
    to ``path``, atomically; returns the path."""
    mode, design, which = analysed_mode(result, pose)
    p = problem.design_vector(design)
    model = leg_model(problem, functions, mode, p)
    body = D.leg_body(problem.constraints, float(np.mean([leg.length for leg in model.legs])))
    source = f"problem {problem.name}, {which} design, pose {pose + 1}"  # a validated identifier: safe in a comment
    root = mjcf_tree(problem.name, model, problem.constraints.stroke, body, source)
    return write_model_file(path, mjcf_text(root), "the MuJoCo model")


def write_model_file(path, text: str, what: str) -> Path:
    """``text`` written atomically to ``path`` (an export of ``what``), after checking the path
    again: it may have become a device, fifo or link during the analysis (OutputError)."""
    kind = special_kind(path)
    if kind is not None:
        raise OutputError(f"cannot write {what} to {str(path)!r}: it is {kind}, not a regular file")
    try:
        return write_atomic(path, text)
    except OSError as exc:
        raise OutputError(f"cannot write {what} to {str(path)!r}: {exc.strerror or exc}") from None
