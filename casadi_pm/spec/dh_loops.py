"""Reader of the DH-loop front end: ``joints``, ``actuators``, ``matrices``, ``loops``,
``platform.frame`` and ``legs`` -> :class:`~casadi_pm.spec.schema.DHLoops`."""

from __future__ import annotations

from ..errors import ProblemError
from . import expr as _expr
from .checks import identifier, mapping, names_list, number, show, type_name
from .schema import DH_FIELDS, LOOP_EQUATIONS, ROW_NAMES, DHLoops, DHMatrix, FramePoint, Leg

REQUIRED = ("joints", "actuators", "matrices", "loops", "platform", "legs")


def joint_names(data) -> tuple:
    """(joints, actuators) as declared."""
    return names_list(data["joints"], "joints"), names_list(data["actuators"], "actuators")


def mechanism(data, owners, joints, actuators) -> DHLoops:
    matrices = _matrices(data["matrices"], owners)
    loops, equations = _loops(data["loops"], matrices)
    used = set()
    for loop in loops:
        for m in loop:
            for f in DH_FIELDS:
                used |= getattr(matrices[m], f).names
    for section, names in (("joints", joints), ("actuators", actuators)):
        for i, n in enumerate(names):
            if n not in used:
                raise ProblemError(f"{section}[{i}]", f"joint variable {show(n)} appears in no matrix of any loop")
    frame = _frame_point(data["platform"]["frame"], "platform.frame", loops)  # platform checked by the loader
    legs = _legs(data["legs"], loops, len(actuators))
    return DHLoops(joints, actuators, matrices, loops, frame, legs, loop_equations=equations)


def _matrices(node, owners):
    if not isinstance(node, dict) or not node:
        raise ProblemError("matrices", f"expected a mapping of DH matrices, found {type_name(node)}")
    out = {}
    for name, spec in node.items():
        path = f"matrices.{name}"
        identifier(name, path)
        if name in owners:
            raise ProblemError(path, f"{show(name)} is already declared in {owners[name]}")
        mapping(spec, path, (), DH_FIELDS)
        fields = {}
        for f in DH_FIELDS:
            e = _expr.parse(spec.get(f, 0), f"{path}.{f}")
            for n in sorted(e.names):
                if n not in owners:
                    raise ProblemError(f"{path}.{f}", f"{show(e.text)} uses undefined name {show(n)}")
                if owners[n] in ("joints", "actuators") and f in ("a", "alpha"):
                    raise ProblemError(
                        f"{path}.{f}", f"joint variable {show(n)} may appear only in theta or s, not in {f}"
                    )
            fields[f] = e
        out[name] = DHMatrix(name, **fields)
    return out


def _loops(node, matrices):
    """(loops, equations): each loop a list of matrix names, or ``{matrices: [...],
    equations: planar | spherical | all | [row names]}`` (which of its six closure equations
    are independent, :data:`~casadi_pm.spec.schema.LOOP_EQUATIONS`, as row indices); a bare
    list is ``auto``:
    all six, or the independent ones a rank-revealing factorisation finds when the loops'
    equations are redundant (:mod:`casadi_pm.model.frontends`)."""
    if not isinstance(node, list) or not node:
        raise ProblemError("loops", f"expected a list of loops (each a list of matrix names), found {type_name(node)}")
    out, equations = [], []
    for i, loop in enumerate(node):
        path = f"loops[{i}]"
        kind: str | tuple = "auto"
        if isinstance(loop, dict):
            mapping(loop, path, ("matrices",), ("equations",))
            kind = _equations(loop.get("equations", "all"), f"{path}.equations")
            loop, path = loop["matrices"], f"{path}.matrices"
        if not isinstance(loop, list) or len(loop) < 2:
            raise ProblemError(path, f"expected a list of at least 2 matrix names, found {show(loop)}")
        for j, m in enumerate(loop):
            if not isinstance(m, str) or m not in matrices:
                raise ProblemError(f"{path}[{j}]", f"undefined matrix {show(m)}; declare it under matrices")
        out.append(tuple(loop))
        equations.append(kind)
    return tuple(out), tuple(equations)


def _equations(node, path) -> tuple:
    """A loop's declared equations as row indices: a name of LOOP_EQUATIONS or a list of
    the row names t_x, t_y, t_z, g_x, g_y, g_z."""
    if isinstance(node, str) and node in LOOP_EQUATIONS:
        return LOOP_EQUATIONS[node]
    if not isinstance(node, list) or not node:
        raise ProblemError(
            path, f"expected one of {', '.join(LOOP_EQUATIONS)} or a list of {', '.join(ROW_NAMES)}, found {show(node)}"
        )
    rows = []
    for i, r in enumerate(node):
        if r not in ROW_NAMES:
            raise ProblemError(f"{path}[{i}]", f"expected one of {', '.join(ROW_NAMES)}, found {show(r)}")
        if ROW_NAMES.index(r) in rows:
            raise ProblemError(f"{path}[{i}]", f"{show(r)} is listed twice")
        rows.append(ROW_NAMES.index(r))
    return tuple(sorted(rows))


def _frame_point(node, path, loops):
    mapping(node, path, ("loop", "after"))
    loop = number(node["loop"], f"{path}.loop", integer=True)
    if not 1 <= loop <= len(loops):
        raise ProblemError(f"{path}.loop", f"expected a loop number 1..{len(loops)}, found {loop}")
    names = loops[loop - 1]
    after = node["after"]
    if after not in names:
        raise ProblemError(f"{path}.after", f"matrix {show(after)} is not in loop {loop} ({', '.join(names)})")
    return FramePoint(loop - 1, names.index(after) + 1, f"loop {loop} after {after}")


def _legs(node, loops, n_act):
    if not isinstance(node, list) or len(node) != n_act:
        raise ProblemError(
            "legs",
            f"expected a list of {n_act} legs (one per actuator), found {type_name(node)} "
            f"of length {len(node) if isinstance(node, list) else '-'}",
        )
    out = []
    for i, leg in enumerate(node):
        mapping(leg, f"legs[{i}]", ("base", "platform"))
        out.append(
            Leg(
                _frame_point(leg["base"], f"legs[{i}].base", loops),
                _frame_point(leg["platform"], f"legs[{i}].platform", loops),
            )
        )
    return tuple(out)
