"""A DH-loop mechanism as a MuJoCo model, joint by joint: the family templates (``model:
planar_3rpr``, ``planar_3rrr``, ``delta``, ``prs3``, ``rus_hexapod``) and any lower-mobility
DH problem (:func:`.urdf_loops.by_loops`).

The leg export of :mod:`.mjcf` writes each leg as a ball (or U) joint, a slide and a
spherical loop closure; a crank, a rail's slider or a parallelogram is no such leg.  Here
the tree is the one :mod:`.urdf_loops` exports to URDF (:class:`.urdf_loops.LoopTree`):

- one body per DH matrix ``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)``, a child of
  the body of the matrix before it in the tree (the world for the first matrices of the
  loops), its frame the joint's moving frame ``Rot_z(theta) Trans_z(s)`` after the frame
  before the matrix.  A ``theta`` holding a joint variable is a ``hinge`` about the body's z
  axis, an ``s`` a ``slide`` along it (both: both joints in one body, they commute); the axis
  is ``0 0 c`` for a field ``constant + c variable`` (c = +-1) and the joint's ``ref`` is
  the variable at the analysed pose, so a joint's value (``qpos``) *is* its DH variable
  (radians; lengths in the file's unit).  A joint is named after its variable (an
  actuator's name: the actuator); a variable met again (the Delta's parallelogram hinges)
  is a joint ``<variable>__<matrix>`` held equal to the first by an equality ``joint``
  (``polycoef="0 1 0 0 0"``).
- the loop closures: where the frame after a matrix was already reached (the tree's
  closures), an equality ``weld`` ``loop<n>`` between that matrix's body and the body of
  the frame reached first (the world for the base), at the relative pose of the analysed
  configuration (MuJoCo's default ``relpose``: the reference configuration, where every
  body is written and every loop is closed).  A weld holds all six rows; a planar loop's
  three out-of-plane rows are then redundant, which MuJoCo's soft constraints accept.
- ``platform``: a body fixed on the body of the platform frame, its origin the platform
  point P, with the site ``platform_point``.
- actuators: a ``position`` actuator per actuated joint (``ctrlrange`` the stroke if given,
  in the joint's units: radians for a crank), so ``data.ctrl`` takes actuator values.
- keyframe ``analysed``: the reference configuration and its ``ctrl``.

Inertia: no data in the problem, so every body is solid aluminium (:data:`.mjcf_dynamics.DENSITY`
per cubic length unit) in the shapes drawn: a capsule along its ``a`` and a sphere at its
origin, of radius :data:`.mjcf_dynamics.DEFAULT_RADIUS_FRACTION` of the machine's size (the
largest distance of a joint from the base frame's origin).  The actuated joints get the
armature :data:`.mjcf_dynamics.ARMATURE_RATIO` times an upper estimate of the inertia the
mechanism puts on one of them (the moving mass, times the size squared for a hinge), the
position gain and damping critically damped at :data:`.mjcf_dynamics.OMEGA_N` for that
inertia; timestep, integrator and equality softness as :mod:`.mjcf_dynamics` (gravity and
contacts off).  tests/oracles/test_mjcf_loops.py measures how close MuJoCo settles to our
forward kinematics at another pose's actuator values.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, List

import numpy as np

from ..errors import ProblemError
from . import mjcf_dynamics as D
from .mjcf import KEYFRAME, MARK, _num, _vec, analysed_mode, mjcf_text, model_head, quaternion, write_model_file
from .urdf_loops import LoopTree, _rx, _rz, _tx, _tz, check_loops


def _pose(t):
    return _vec(t[:3, 3]), _vec(quaternion(t[:3, :3]))


def _dh(th, s, a, al):
    return _rz(th) @ _tz(s) @ _tx(a) @ _rx(al)


def loops_mjcf_tree(problem, tree: LoopTree, mode, p, source: str) -> ET.Element:
    """The ``<mujoco>`` element of ``mode`` (a configuration of ``problem`` at design ``p``)."""
    mech = problem.mechanism
    f, moving, value = tree.at(mode, p)
    fields = {m: f[4 * i : 4 * i + 4] for i, m in enumerate(tree.order)}
    find = tree.find

    # the frame graph (classes of the frames before and after each matrix), placed breadth
    # first from the base: each class reached by one matrix, walked forwards or backwards
    edges: Dict = {}
    for m in tree.order:
        b, a = find(("before", m)), find(("after", m))
        edges.setdefault(b, []).append((m, True, a))
        edges.setdefault(a, []).append((m, False, b))
    base = find("base")
    world: Dict = {base: np.eye(4)}
    reached_by: Dict = {base: None}  # class -> (matrix, forward, parent class)
    order: List = []
    frontier = [base]
    while frontier:
        nxt = []
        for c in frontier:
            for m, fwd, other in edges.get(c, []):
                if other in world:
                    continue
                step = _dh(*fields[m])
                world[other] = world[c] @ (step if fwd else np.linalg.inv(step))
                reached_by[other] = (m, fwd, c)
                order.append(other)
                nxt.append(other)
        frontier = nxt
    used = {reached_by[c][0] for c in order}
    cut = [m for m in tree.order if m not in used]  # each closes a loop: a ghost body and a weld
    size = max(float(np.max([np.linalg.norm(t[:3, 3]) for t in world.values()])), 1e-12)
    radius = D.DEFAULT_RADIUS_FRACTION * size

    root = model_head(
        problem.name,
        f"{MARK[4:]}{source}; keyframe '{KEYFRAME}' is that pose; a joint's value is its DH variable ",
        " closed loops: one body per DH frame, reached from the base along the loops, each loop closed by a "
        f"weld at the analysed relative pose; masses: solid bodies of density {D.DENSITY:g} per cubic length "
        "unit (the problem has no inertia data); layout: casadi_pm/exports/mjcf_loops.py; gravity is off ",
        radius,
    )
    worldbody = ET.SubElement(root, "worldbody")
    ET.SubElement(worldbody, "site", name="base_origin", pos="0 0 0")

    bodies: Dict = {base: worldbody}
    names: Dict = {base: "world"}
    seen: Dict[str, str] = {}
    mimics: List[tuple] = []
    joints: Dict[str, ET.Element] = {}
    kinds: Dict[str, str] = {}
    sphere = D.DENSITY * 4.0 / 3.0 * np.pi * radius**3
    mass = [0.0]

    def body(parent, name, frame, m, fwd):
        """A body at the world ``frame`` under the body of class ``parent``, moved from it by
        matrix ``m``'s joints (walked forwards: about the parent frame's z axis; backwards:
        about its own)."""
        pos, quat = _pose(np.linalg.inv(world[parent]) @ frame)
        el = ET.SubElement(bodies[parent], "body", name=name, pos=pos, quat=quat)
        if fwd:  # the joint axis: z of the frame before m (the parent's), in this body's frame
            rel = np.linalg.inv(frame) @ world[parent]
            at, z = rel[:3, 3], rel[:3, 2]
        else:
            at, z = np.zeros(3), np.array([0.0, 0.0, 1.0])
        for fld, var, c in moving[m]:
            jname = var if var not in seen else f"{var}__{name}"
            kind = "hinge" if fld == "theta" else "slide"
            axis = (c if fwd else -c) * z
            joints[jname] = ET.SubElement(
                el, "joint", name=jname, type=kind, pos=_vec(at), axis=_vec(axis), ref=_num(value[var])
            )
            kinds[jname] = kind
            if var in seen:
                mimics.append((jname, seen[var]))
            else:
                seen[var] = jname
        ET.SubElement(el, "geom", name=f"{name}_joint", type="sphere", size=_num(radius))
        mass[0] += sphere
        th, s, a, _ = fields[m]
        if abs(a) > 1e-9 * size:  # the link Trans_x(a): from the corner Trans_z(s) to the frame after m
            ends = [-a, 0, 0, 0, 0, 0] if fwd else [0, 0, s, a * np.cos(th), a * np.sin(th), s]
            ET.SubElement(el, "geom", name=name, type="capsule", fromto=_vec(ends), size=_num(radius))
            mass[0] += D.capsule_mass(0.0, a, radius)
        return el

    for c in order:
        m, fwd, parent = reached_by[c]
        names[c] = m if fwd else f"{m}__before"
        bodies[c] = body(parent, names[c], world[c], m, fwd)
    welds = []
    for m in cut:  # the frame after m once more, from the frame before it: welded to the first
        b, a = find(("before", m)), find(("after", m))
        ghost = f"{m}__closure"
        bodies[ghost] = body(b, ghost, world[b] @ _dh(*fields[m]), m, True)
        welds.append((ghost, a))

    fp = mech.platform_frame
    pf = find(("after", mech.loops[fp.loop][fp.index - 1]))
    at_point = np.eye(4)
    at_point[:3, 3] = np.asarray(problem.platform.point, float)
    pos, quat = _pose(at_point)
    plat = ET.SubElement(bodies[pf], "body", name="platform", pos=pos, quat="1 0 0 0")
    ET.SubElement(plat, "geom", name="platform", type="sphere", size=_num(2 * radius), rgba="0.3 0.5 0.8 1")
    ET.SubElement(plat, "site", name="platform_point", pos="0 0 0")
    mass[0] += 8 * sphere

    stroke = problem.constraints.stroke
    jac = np.asarray(mode.jacobian, float)  # rows X Y Z phi psi theta: d(pose)/dq at the analysed pose
    gains = {}
    for k, name in enumerate(mech.actuators):
        if name not in joints:  # an actuator in no theta or s field: nothing for MuJoCo to drive
            raise ProblemError(
                "actuators", f"cannot export to MuJoCo: the actuator {name!r} is in no matrix's theta or s"
            )
        # an upper estimate of the inertia on the joint: the whole moving mass at the lever of
        # its own link (size) and at the platform's speed per unit of it (the Jacobian's column)
        lever2 = (size**2 if kinds[name] == "hinge" else 1.0) + float(jac[:3, k] @ jac[:3, k])
        lever2 += size**2 * float(jac[3:, k] @ jac[3:, k])
        heaviest = mass[0] * lever2
        armature = D.ARMATURE_RATIO * heaviest
        inertia = armature + heaviest
        kp = inertia * D.OMEGA_N**2
        gains[name] = kp
        joints[name].set("armature", _num(armature))
        joints[name].set("damping", _num(2.0 * np.sqrt(kp * inertia)))
        if stroke is not None:
            joints[name].set("range", _vec(sorted(stroke[k])))

    eq = ET.SubElement(root, "equality")
    for n, (ghost, other) in enumerate(welds, start=1):
        attrs = {"name": f"loop{n}", "body1": ghost}
        if other != base:
            attrs["body2"] = names[other]
        ET.SubElement(eq, "weld", attrs)
    for name, first in mimics:
        ET.SubElement(eq, "joint", name=f"mimic_{name}", joint1=name, joint2=first, polycoef="0 1 0 0 0")
    act = ET.SubElement(root, "actuator")
    for k, name in enumerate(mech.actuators):
        attrs = {"name": name, "joint": name, "kp": _num(gains[name])}
        if stroke is not None:
            attrs["ctrlrange"] = _vec(sorted(stroke[k]))
        ET.SubElement(act, "position", attrs)
    for kind in ("body", "joint"):
        taken = [e.get("name", "") for e in root.iter(kind)]
        clash = sorted({x for x in taken if taken.count(x) > 1} | ({"world"} & set(taken)))
        if clash:
            raise ProblemError(
                "matrices",
                f"cannot export to MuJoCo: the {kind} name {clash[0]!r} is used twice in the export (a matrix or "
                "joint name meets a name the export makes); rename it",
            )
    keys = ET.SubElement(root, "keyframe")
    ET.SubElement(keys, "key", name=KEYFRAME, ctrl=_vec([value[n] for n in mech.actuators]))
    return root


def write_loops_mjcf(path, problem, result, pose: int = 0) -> Path:
    """Write the MuJoCo model of ``result``'s design (:func:`.mjcf.analysed_mode`) at ``pose``
    to ``path``, atomically, joint by joint; returns the path."""
    mode, design, which = analysed_mode(result, pose)
    source = f"problem {problem.name}, {which} design, pose {pose + 1}"  # a validated identifier: safe in a comment
    root = loops_mjcf_tree(problem, check_loops(problem, "MuJoCo"), mode, problem.design_vector(design), source)
    return write_model_file(path, mjcf_text(root), "the MuJoCo model")
