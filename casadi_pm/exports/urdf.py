"""A design as URDF: ``pm-optimize --export-urdf FILE.urdf``.

URDF describes trees of links; a parallel manipulator's closed chains do not fit one.  The
form the ROS and Pinocchio communities use, and the one written here: the mechanism cut open
into a tree, plus named pairs of frames that the loop closure makes coincide.  URDF itself
has no loop joint (``<mimic>`` couples joint values, not frames), so a simulator or solver
reading the file must close the loops itself; in Pinocchio, one rigid constraint per pair
(``pinocchio.RigidConstraintModel(pinocchio.ContactType.CONTACT_6D, model, joint1, placement1,
joint2, placement2)`` between the two frames of a pair, as in Pinocchio's closed-loop examples
``examples/simulation-closed-kinematic-chains.py`` and the Cassie model of
``example-robot-data``), given to ``constraintDynamics`` or a constrained inverse-kinematics
solver.  The file is written, for the selected assembly mode of one analysed pose (the first
by default), as:

- ``base``: the root link (fixed frame); lengths in metres (the problem's lengths times its
  ``units.length`` in metres), angles in radians, as URDF requires.
- per leg ``k`` = 1..6 (its actuator ``<q>``): revolute joints ``leg<k>_base_x`` and
  ``leg<k>_base_y`` (a U joint; an S joint at the base adds ``leg<k>_base_z``, the spin about
  the leg) at the base joint centre, whose frame is the leg frame of the analysed pose (local
  z along the leg, towards the platform joint centre), so all revolutes are zero there; the
  link ``leg<k>_cylinder`` after them; the prismatic joint named ``<q>`` (the actuator) along
  ``sign * z`` from ``offset`` on the leg axis, so that the leg length is ``sign * q + offset``
  and the joint's value is our q in metres (q times the length unit); the link ``leg<k>_rod``,
  whose origin is the platform joint centre; revolute joints ``leg<k>_platform_x``,
  ``_y``, ``_z`` (the S joint, intrinsic x-y-z angles) and the link ``leg<k>_end``.  A U joint
  on the platform side is written as an S joint, as our position kinematics models it (the
  distance of the joint centres).
- ``platform``: a child of ``leg1_end`` (fixed joint ``platform_on_leg1``), its frame the
  platform frame (origin the platform point P, axes those of the platform).
- loop closure of legs 2..6: a link ``leg<k>_closure`` fixed at the origin of ``leg<k>_end``
  and a link ``platform_closure<k>`` fixed on the platform at the same place and orientation
  at the analysed pose (fixed joints ``leg<k>_closure_joint``, ``platform_closure<k>_joint``:
  every name is used once, so a Pinocchio frame is found by its name alone).  With the
  prismatic joints at the actuator values of a pose and the revolutes at the angles that
  point each leg at its platform joint centre, the platform sits at that pose and every pair
  coincides (position and orientation: a 6D constraint, which the three S revolutes of each
  leg make exactly the spherical joint).  In Pinocchio, the 5 constraints of a UPS hexapod
  have rank 30 over its 36 joint velocities (6 dof) and 36 with the actuators locked
  (measured at a second pose; an S-P-S leg adds its idle spin about the leg axis).  The pairs are named in
  ``<casadi_pm:loop_closure name="loop<k>" frame1="leg<k>_closure"
  frame2="platform_closure<k>" type="6D"/>`` elements (namespace ``casadi_pm``; URDF readers
  ignore them) and in a comment.
- limits: the prismatic ``limit`` is ``constraints.stroke`` (in metres); without a stroke the
  joint is ``[-1e3, 1e3]`` m, i.e. unlimited (URDF needs a range).  A joint cone
  (``constraints.joint_cones``) bounds the angle between the leg axis and a mounting axis; two
  revolutes cannot hold a cone, so the x and y revolutes of that joint get the box
  ``[-(a + b), a + b]`` (a: the cone's half-angle, b: the angle of the analysed leg axis from
  the mounting axis) that contains every direction of the cone (a relaxation: the box's
  corners are outside the cone); the cone itself is written as a ``<casadi_pm:joint_cone>``
  element.  A revolute without a cone is ``[-pi, pi]``.  ``effort`` is
  ``constraints.max_leg_force`` (N) on the prismatic joints when given, else 0, and
  ``velocity`` 0: URDF requires the attributes, the problem does not give them (0: unknown).
- inertia: the platform carries ``payload`` (mass, centre of mass, inertia about it) when the
  problem gives one; ``payload.leg_mass`` is put on ``leg<k>_cylinder`` at the analysed leg
  midpoint; written as cylinder and piston bodies (precision/leg_bodies.py) the cylinder's mass
  is on ``leg<k>_cylinder`` at its centre of mass (c_1 from the base joint along the leg) and the
  piston's on ``leg<k>_rod`` (c_2 from the platform joint), each with its transverse inertia and
  the default one about the leg axis (whose spin the model neglects).  Every other link (and
  those without payload data) gets the small default
  :data:`.urdf_elements.DEFAULT_MASS` kg with :data:`.urdf_elements.DEFAULT_INERTIA` kg m^2
  on the diagonal, so that tools that reject massless links load the file; the kinematics do not depend on them.

Which mechanisms: 6-dof ones whose legs are lines from a base joint centre to a platform joint
centre driven along their axis, checked as :func:`.mjcf.leg_model` checks the MuJoCo export:
the hexapod front end (legs UPS, SPS, SPU, UPU) and DH loops such as the paper's example,
whose legs are written S-P-S (the loops do not name the joints; the position kinematics is
the distance of the joint centres, as in the MuJoCo export's ball joints).  A lower-mobility
DH mechanism (``platform.dof``) and every family template (``model: planar_3rpr``,
``planar_3rrr``, ``delta``, ``prs3``, ``rus_hexapod``), whose legs are revolute chains
(cranks, sliders, parallelograms) that this tree's U/S - prismatic - S legs cannot hold, are
written joint by joint instead, one link per DH matrix (:mod:`.urdf_loops`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, Tuple

import numpy as np

from ..errors import ProblemError
from ..results import types as T
from ..spec.units import LENGTH_UNITS
from .mjcf import Pose, analysed_mode, frame_along, leg_model, write_model_file
from .urdf_elements import DEFAULT_INERTIA, MARK, NS, _joint, _link, _num
from .urdf_loops import by_loops

UNLIMITED_STROKE = 1e3  # m: a prismatic joint without constraints.stroke


def _angle(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


def cone_limits(problem, pose: Pose) -> Dict[Tuple[str, int], Tuple[float, float]]:
    """(side, leg index) -> (half-width of the x/y revolute box, the cone's half-angle) for
    every joint cone of the problem; a half-width of pi/2 or more is left at [-pi, pi]."""
    out = {}
    for cone in getattr(problem.constraints, "joint_cones", ()):
        leg = pose.legs[cone.leg]
        u0 = leg.tip - leg.base
        axis = np.asarray(cone.axis, float)
        if cone.side == "platform":
            axis = pose.rotation @ axis
        width = cone.max_angle + _angle(u0, axis)
        if width < math.pi / 2:
            out[(cone.side, cone.leg)] = (width, cone.max_angle)
    return out


def urdf_tree(problem, pose: Pose, source: str) -> ET.Element:
    """The ``<robot>`` element (layout in the module docstring)."""
    s = LENGTH_UNITS[problem.units.length]
    legs = pose.legs
    types = leg_types(problem)
    cons = problem.constraints
    stroke = cons.stroke
    force = getattr(cons, "max_leg_force", None) or 0.0
    payload = getattr(problem, "payload", None)
    cones = cone_limits(problem, pose)
    robot = ET.Element("robot", name=problem.name)
    robot.append(ET.Comment(f"{MARK[4:]}{source}; every joint is zero at that pose but the prismatic ones (q) "))
    robot.append(
        ET.Comment(
            f" closed loops: the tree base -> legs, the platform on leg 1; legs 2..{len(legs)} close on the "
            "platform by the frame pairs of the casadi_pm:loop_closure elements (a 6D rigid constraint each, e.g. "
            "pinocchio.RigidConstraintModel CONTACT_6D); layout: casadi_pm/exports/urdf.py "
        )
    )
    _link(robot, "base", mass=None)
    half = math.pi
    for k, leg in enumerate(legs, start=1):
        frame = frame_along(leg.tip - leg.base)
        prev = "base"
        base_axes = "xy" if types[k - 1].startswith("U") else "xyz"
        for i, ax in enumerate(base_axes):
            last = i == len(base_axes) - 1
            child = f"leg{k}_cylinder" if last else f"leg{k}_base_{ax}_link"
            width = cones.get(("base", k - 1), (half, 0.0))[0] if ax != "z" else half
            bodies = payload.leg_bodies if payload is not None else None
            if last and payload is not None and payload.leg_mass is not None:
                _link(robot, child, mass=payload.leg_mass[k - 1], com=(0.0, 0.0, 0.5 * leg.length * s))
            elif last and bodies is not None and bodies.cylinder_mass[k - 1] > 0:
                c, i = bodies.cylinder_com[k - 1], bodies.cylinder_inertia[k - 1]
                _link(robot, child, mass=bodies.cylinder_mass[k - 1], com=(0.0, 0.0, c * s), inertia=_rod(i * s * s))
            else:
                _link(robot, child)
            _joint(
                robot,
                f"leg{k}_base_{ax}",
                "revolute",
                prev,
                child,
                xyz=leg.base * s if i == 0 else (0.0, 0.0, 0.0),
                rot=frame if i == 0 else None,
                axis=np.eye(3)["xyz".index(ax)],
                limit=(-width, width),
            )
            prev = child
        bodies = payload.leg_bodies if payload is not None else None
        if bodies is not None and bodies.piston_mass[k - 1] > 0:  # the rod's frame is at the platform joint
            c, i = bodies.piston_com[k - 1], bodies.piston_inertia[k - 1]
            _link(robot, f"leg{k}_rod", mass=bodies.piston_mass[k - 1], com=(0.0, 0.0, -c * s), inertia=_rod(i * s * s))
        else:
            _link(robot, f"leg{k}_rod")
        limit = (
            (min(stroke[k - 1]) * s, max(stroke[k - 1]) * s)
            if stroke is not None
            else (-UNLIMITED_STROKE, UNLIMITED_STROKE)
        )
        _joint(
            robot,
            leg.name,
            "prismatic",
            prev,
            f"leg{k}_rod",
            xyz=(0.0, 0.0, leg.offset * s),
            axis=(0.0, 0.0, leg.sign),
            limit=limit,
            effort=force,
        )
        prev = f"leg{k}_rod"
        for ax in "xyz":
            child = f"leg{k}_end" if ax == "z" else f"leg{k}_platform_{ax}_link"
            width = cones.get(("platform", k - 1), (half, 0.0))[0] if ax != "z" else half
            _link(robot, child)
            axis = np.eye(3)["xyz".index(ax)]
            _joint(robot, f"leg{k}_platform_{ax}", "revolute", prev, child, axis=axis, limit=(-width, width))
            prev = child
    # the platform on leg 1's end: its frame seen from leg 1's end frame at the analysed pose
    f1 = frame_along(legs[0].tip - legs[0].base)
    if payload is not None:
        inertia = np.asarray(payload.inertia, float) * s * s
        _link(robot, "platform", mass=payload.mass, com=np.asarray(payload.center_of_mass) * s, inertia=inertia)
    else:
        _link(robot, "platform")
    _joint(
        robot,
        "platform_on_leg1",
        "fixed",
        "leg1_end",
        "platform",
        xyz=f1.T @ (pose.point - legs[0].tip) * s,
        rot=f1.T @ pose.rotation,
    )
    for k, leg in enumerate(legs[1:], start=2):
        fk = frame_along(leg.tip - leg.base)
        _link(robot, f"leg{k}_closure", mass=None)
        _joint(robot, f"leg{k}_closure_joint", "fixed", f"leg{k}_end", f"leg{k}_closure")
        _link(robot, f"platform_closure{k}", mass=None)
        _joint(
            robot,
            f"platform_closure{k}_joint",
            "fixed",
            "platform",
            f"platform_closure{k}",
            xyz=leg.platform_local * s,
            rot=pose.rotation.T @ fk,
        )
    names = [e.get("name", "") for e in robot if e.tag in ("link", "joint")]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:  # one name for two elements: Pinocchio and ROS cannot tell them apart
        raise ProblemError(
            "actuators",
            f"cannot export to URDF: the name {clash[0]!r} of an actuator is also a link or joint name of the "
            "export; rename the actuator",
        )
    pairs = ", ".join(f"leg{k}_closure = platform_closure{k}" for k in range(2, len(legs) + 1))
    robot.append(ET.Comment(f" loop closures: {pairs} "))
    for k in range(2, len(legs) + 1):
        ET.SubElement(
            robot,
            f"{{{NS}}}loop_closure",
            name=f"loop{k}",
            frame1=f"leg{k}_closure",
            frame2=f"platform_closure{k}",
            type="6D",
        )
    for (side, leg_index), (width, angle) in sorted(cones.items()):
        ET.SubElement(
            robot,
            f"{{{NS}}}joint_cone",
            joints=f"leg{leg_index + 1}_{side}_x leg{leg_index + 1}_{side}_y",
            max_angle=_num(angle),
            box=_num(width),
        )
    return robot


def is_ours(head: bytes) -> bool:
    """True if a file beginning with ``head`` is a URDF this module wrote (its first comment)."""
    first = head.split(b"\n", 2)
    return head.startswith(b"<robot ") and len(first) > 1 and first[1].strip().startswith(MARK.encode())


def urdf_text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def check_model(problem) -> None:
    """Refuse (ProblemError), before any work, a mechanism the URDF export does not take:
    for the joint-by-joint export a DH field that is not a constant plus or minus one joint
    variable (:func:`.urdf_loops.check_loops`); a lower-mobility hexapod."""
    if by_loops(problem):
        from .urdf_loops import check_loops

        check_loops(problem)
    elif problem.platform.dof is not None:
        raise ProblemError(
            "--export-urdf",
            f"cannot export a lower-mobility hexapod (platform.dof: {', '.join(problem.platform.dof)}) to URDF",
        )


def leg_types(problem) -> Tuple[str, ...]:
    """Each leg's type: the hexapod's; "SPS" for a DH-loop leg (the loops do not name its
    joints; the position kinematics, the distance of its joint centres, is an S-P-S leg's)."""
    if problem.model == "hexapod":
        return tuple(leg.type for leg in problem.mechanism.legs)
    return ("SPS",) * len(problem.actuators)


def write_urdf(path, problem, functions, result: T.Result, pose: int = 0) -> Path:
    """Write the URDF of ``result``'s design (see :func:`.mjcf.analysed_mode`) at ``pose`` to
    ``path``, atomically; returns the path."""
    check_model(problem)
    mode, design, which = analysed_mode(result, pose)
    source = f"problem {problem.name}, {which} design, pose {pose + 1}"  # a validated identifier: safe in a comment
    if by_loops(problem):
        from .urdf_loops import check_loops, loops_tree

        root = loops_tree(problem, check_loops(problem), mode, problem.design_vector(design), source)
    else:
        model = leg_model(problem, functions, mode, problem.design_vector(design), target="URDF")
        root = urdf_tree(problem, model, source)
    return write_model_file(path, urdf_text(root), "the URDF")


def _rod(transverse: float) -> np.ndarray:
    """A leg body's inertia in its link frame (z along the leg): the transverse moment (kg m^2)
    about x and y, the default about z (precision/leg_bodies.py neglects the spin)."""
    return np.diag([transverse, transverse, DEFAULT_INERTIA])
