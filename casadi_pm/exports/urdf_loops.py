"""A DH-loop mechanism as URDF, joint by joint: the family templates (``model: planar_3rpr``,
``planar_3rrr``, ``delta``, ``prs3``, ``rus_hexapod``) and any lower-mobility DH problem.

The leg export of :mod:`.urdf` writes each leg as U/S - prismatic - S between two joint
centres; a crank, a rail's slider or a parallelogram is no such leg.  Here every DH matrix
``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)`` of the loops is written as it is:

- the frames: the frame before and after each matrix, identified along each loop (the frame
  after a loop's last matrix is the one before its first: the product is I) and where a
  matrix appears in two loops (one joint, one frame before it); the base is the frame before
  the first matrix of the loops the platform frame and the legs are read on.
- the tree: from ``base``, each matrix in the order of the loops becomes the link of its
  name, reached from the link of the frame before it by a joint: ``revolute`` (``continuous``
  without a stroke) about z where ``theta`` holds a joint variable, ``prismatic`` along z
  where ``s`` does (both: a revolute to the link ``<matrix>_theta``, then the prismatic),
  else ``fixed``.  A joint is named after its variable (an actuator's name: the actuator)
  and its value is that variable (radians; a length in metres: the file's length unit
  applied); a variable met again (the Delta's parallelogram hinges, in the arm's loop and in
  the four-bar loop) is a joint ``<variable>__<matrix>`` that ``<mimic>``s the first.  The
  link's frame is the joint's moving frame ``Rot_z(theta) Trans_z(s)`` after the frame before
  the matrix; its ``Trans_x(a) Rot_x(alpha)`` is the start of its children's ``origin``.
- the loop closures: where the frame after a matrix was already reached, the fixed links
  ``loop<n>_frame1`` (after that matrix) and ``loop<n>_frame2`` (the frame reached first)
  coincide on the closed mechanism: the pair of a ``<casadi_pm:loop_closure name="loop<n>"
  frame1=... frame2=... type="6D"/>`` element, as :mod:`.urdf` writes them (a rigid 6D
  constraint each, e.g. Pinocchio's ``RigidConstraintModel CONTACT_6D``; a planar loop's
  pair coincides too, its constraint then redundant in 3 of its 6 rows).
- ``platform``: fixed on the link of the platform frame, its origin the platform point P.
- inertia: :data:`.urdf_elements.DEFAULT_MASS` on every moving link, as in :mod:`.urdf`.

Refused (before any analysis, :func:`check_loops`): a ``theta`` or ``s`` field that is not
``constant + variable`` or ``constant - variable`` (a joint's URDF value must be the
variable), or that holds two variables.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import Dict, List, Optional, Tuple

import casadi as ca
import numpy as np

from ..errors import ProblemError
from ..model.chains import union_find
from ..spec.expr import resolve_all
from ..spec.units import LENGTH_UNITS
from .urdf_elements import MARK, NS, _joint, _link

LIMIT = 1e3  # m: a prismatic joint without a stroke


def by_loops(problem) -> bool:
    """The mechanism is exported joint by joint (:mod:`.urdf_loops`): a family template or
    any lower-mobility DH problem; else by legs (this module)."""
    return problem.mechanism.kind == "dh_loops" and (
        bool(getattr(problem, "family", "")) or problem.platform.dof is not None
    )


class LoopTree:
    """The frames, the tree and the loop closures of a DH-loop mechanism (module docstring),
    with the affine structure of each matrix's ``theta`` and ``s`` (built once: CasADi
    Function ``urdf_dh_fields``)."""

    def __init__(self, problem, target: str = "URDF"):
        mech = problem.mechanism
        self.target = target  # the export named in the refusals
        self.problem, self.mech = problem, mech
        find, union = union_find()
        for loop in mech.loops:
            for i, m in enumerate(loop):
                union(("before", m), ("after", loop[i - 1]))  # i = 0: the loop's closure
        starts = {mech.platform_frame.loop} | {fp.loop for leg in mech.legs for fp in (leg.base, leg.platform)}
        for li in sorted(starts):
            union(("before", mech.loops[li][0]), "base")
        self.find = find
        order: List[str] = []
        for loop in mech.loops:
            order += [m for m in loop if m not in order]
        # the tree: breadth first from the base; (matrix, parent matrix or None for the base)
        reached: Dict[object, Optional[str]] = {find("base"): None}
        self.parent: Dict[str, Optional[str]] = {}
        self.closures: List[Tuple[str, Optional[str]]] = []  # (matrix, the matrix whose frame it meets or None: base)
        frontier = [find("base")]
        placed: List[str] = []
        while frontier:
            nxt = []
            for c in frontier:
                for m in order:
                    if m in self.parent or find(("before", m)) != c:
                        continue
                    self.parent[m] = reached[c]
                    placed.append(m)
                    after = find(("after", m))
                    if after in reached:
                        self.closures.append((m, reached[after]))
                    else:
                        reached[after] = m
                        nxt.append(after)
            frontier = nxt
        missing = [m for m in order if m not in self.parent]
        if missing:
            raise ProblemError(
                "--export-urdf",
                f"cannot export to {target}: matrix {missing[0]!r} is not reached from the base by the loops",
            )
        self.order = placed  # parents before children
        self._fields()

    def _fields(self):
        mech, problem = self.mech, self.problem
        theta = ca.SX.sym("theta", len(mech.joints))
        q = ca.SX.sym("q", len(mech.actuators))
        p = ca.SX.sym("p", len(problem.design))
        env = {n: theta[i] for i, n in enumerate(mech.joints)}
        env.update({n: q[i] for i, n in enumerate(mech.actuators)})
        env.update({n: p[i] for i, n in enumerate(problem.design_names)})
        resolve_all(problem.parameters, env)
        names = list(mech.joints) + list(mech.actuators)
        unknowns = ca.vertcat(theta, q)
        fields = []
        for m in self.order:
            mat = mech.matrices[m]
            fields += [mat.theta.build(env), mat.s.build(env), mat.a.build(env), mat.alpha.build(env)]
        values = ca.vertcat(*fields)
        jac = ca.jacobian(values, unknowns)
        for i, m in enumerate(self.order):
            for f, row in (("theta", 4 * i), ("s", 4 * i + 1)):
                d = jac[row, :]
                if ca.depends_on(d, unknowns):
                    raise ProblemError(
                        f"matrices.{m}.{f}",
                        f"cannot export to {self.target}: the field is not a constant plus or minus one joint variable",
                    )
        self.names = names
        # the fields and their derivatives in the joint variables (constant: checked above)
        self.function = ca.Function("urdf_dh_fields", [theta, q, p], [values, jac], ["theta", "q", "p"], ["f", "df"])

    def at(self, mode, p) -> tuple:
        """(the matrices' DH fields, the moving fields per matrix, {variable: value}) of ``mode``
        (a configuration) at design ``p``: what the URDF and MJCF writers start from."""
        mech = self.problem.mechanism
        theta = np.array([mode.joints[n] for n in mech.joints], float)
        q = np.array([mode.actuators[n] for n in mech.actuators], float)
        f, df = self.function(theta, q, np.asarray(p, float))
        f, df = np.asarray(f).ravel(), np.asarray(df)
        return f, self.joints_of(df), dict(zip(self.names, np.concatenate([theta, q])))

    def joints_of(self, f_jac):
        """Per matrix: [(field, variable name, coefficient)] of its moving fields; refused
        where a field holds two variables or a coefficient other than +-1."""
        out = {}
        for i, m in enumerate(self.order):
            own = []
            for f, row in (("theta", 4 * i), ("s", 4 * i + 1)):
                nz = [(j, float(c)) for j, c in enumerate(f_jac[row]) if c != 0.0]
                if len(nz) > 1:
                    raise ProblemError(
                        f"matrices.{m}.{f}", f"cannot export to {self.target}: the field holds two joint variables"
                    )
                if nz and abs(abs(nz[0][1]) - 1.0) > 1e-12:
                    raise ProblemError(
                        f"matrices.{m}.{f}",
                        f"cannot export to {self.target}: the joint variable enters with the factor "
                        f"{nz[0][1]:g}, not +-1",
                    )
                if nz:
                    own.append((f, self.names[nz[0][0]], math.copysign(1.0, nz[0][1])))
            out[m] = own
        return out


def check_loops(problem, target: str = "URDF") -> LoopTree:
    """The tree of ``problem`` (the refusals of the module docstring, naming the export
    ``target``), before any analysis."""
    tree = LoopTree(problem, target)
    theta = np.zeros(len(problem.mechanism.joints))
    q = np.zeros(len(problem.mechanism.actuators))
    _, df = tree.function(theta, q, np.asarray(problem.design_initial, float))
    tree.joints_of(np.asarray(df))
    return tree


def _rz(t):
    c, s = math.cos(t), math.sin(t)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    return m


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    m = np.eye(4)
    m[1:3, 1:3] = [[c, -s], [s, c]]
    return m


def _tz(d):
    m = np.eye(4)
    m[2, 3] = d
    return m


def _tx(d):
    m = np.eye(4)
    m[0, 3] = d
    return m


def loops_tree(problem, tree: LoopTree, mode, p, source: str) -> ET.Element:
    """The ``<robot>`` element of ``mode`` (a configuration of ``problem`` at design ``p``)."""
    scale = LENGTH_UNITS[problem.units.length]
    mech = problem.mechanism
    f, moving, value = tree.at(mode, p)
    prismatic_vars = {v for own in moving.values() for (fld, v, _) in own if fld == "s"}
    stroke = problem.constraints.stroke
    limits = {}
    if stroke is not None:
        for i, n in enumerate(mech.actuators):
            k = scale if n in prismatic_vars else 1.0
            limits[n] = (min(stroke[i]) * k, max(stroke[i]) * k)

    robot = ET.Element("robot", name=problem.name)
    robot.append(ET.Comment(f"{MARK[4:]}{source}; every joint's value is its DH variable at that pose "))
    robot.append(
        ET.Comment(
            " closed loops: one link per DH matrix from the base; the frame pairs of the casadi_pm:loop_closure "
            "elements coincide on the closed mechanism (a 6D rigid constraint each); layout: "
            "casadi_pm/exports/urdf_loops.py "
        )
    )
    _link(robot, "base", mass=None)
    tail: Dict[Optional[str], np.ndarray] = {
        None: np.eye(4)
    }  # matrix -> Trans_x(a) Rot_x(alpha) after its link's frame
    seen: Dict[str, str] = {}

    def origin(t):
        return t[:3, 3], t[:3, :3]

    for i, m in enumerate(tree.order):
        th, s, a, al = f[4 * i : 4 * i + 4]
        parent = "base" if tree.parent[m] is None else tree.parent[m]
        head = tail[tree.parent[m]]
        own = {fld: (v, c) for fld, v, c in moving[m]}
        tail[m] = _tx(a * scale) @ _rx(al)
        rot = th - (own["theta"][1] * value[own["theta"][0]] if "theta" in own else 0.0)
        lin = s - (own["s"][1] * value[own["s"][0]] if "s" in own else 0.0)
        steps = []
        if "theta" in own:
            steps.append(("theta", head @ _tz(0.0 if "s" in own else lin * scale) @ _rz(rot)))
        if "s" in own:
            steps.append(("s", (head @ _rz(th) if "theta" not in own else np.eye(4)) @ _tz(lin * scale)))
        if not steps:
            _link(robot, m)
            _joint(robot, f"{m}_fixed", "fixed", parent, m, *origin(head @ _rz(th) @ _tz(s * scale)))
            continue
        for k, (fld, t) in enumerate(steps):
            child = m if k == len(steps) - 1 else f"{m}_theta"
            _link(robot, child)
            var, c = own[fld]
            name = var if var not in seen else f"{var}__{m}"
            kind = "prismatic" if fld == "s" else ("revolute" if var in limits else "continuous")
            lim = limits.get(var, (-LIMIT, LIMIT) if fld == "s" else None)
            xyz, r = origin(t)
            _joint(robot, name, kind, parent, child, xyz, r, axis=(0.0, 0.0, c), limit=lim)
            if var in seen:
                j = robot[-1]
                ET.SubElement(j, "mimic", joint=seen[var], multiplier="1", offset="0")
            else:
                seen[var] = name
            parent = child
    # the platform: on the link of the platform frame, at the platform point P
    fp = mech.platform_frame
    host = mech.loops[fp.loop][fp.index - 1]
    _link(robot, "platform")
    point = np.asarray(problem.platform.point, float) * scale
    xyz, r = origin(tail[host] @ np.block([[np.eye(3), point[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    _joint(robot, "platform_frame", "fixed", host, "platform", xyz, r)
    pairs = []
    for n, (m, other) in enumerate(tree.closures, start=1):
        a_name, b_name = f"loop{n}_frame1", f"loop{n}_frame2"
        _link(robot, a_name, mass=None)
        _joint(robot, f"{a_name}_joint", "fixed", m, a_name, *origin(tail[m]))
        _link(robot, b_name, mass=None)
        _joint(robot, f"{b_name}_joint", "fixed", "base" if other is None else other, b_name, *origin(tail[other]))
        pairs.append((f"loop{n}", a_name, b_name))
    names = [e.get("name", "") for e in robot if e.tag in ("link", "joint")]
    clash = sorted({x for x in names if names.count(x) > 1})
    if clash:
        raise ProblemError(
            "matrices",
            f"cannot export to URDF: the name {clash[0]!r} is used twice in the export (a matrix or joint name "
            "meets a name the export makes); rename it",
        )
    robot.append(ET.Comment(" loop closures: " + ", ".join(f"{a} = {b}" for _, a, b in pairs) + " "))
    for name, a_name, b_name in pairs:
        ET.SubElement(robot, f"{{{NS}}}loop_closure", name=name, frame1=a_name, frame2=b_name, type="6D")
    return robot
