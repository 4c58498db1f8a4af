"""The unit each design variable and the actuators are written in, for every label.

Read from where a name enters the mechanism (:func:`casadi_pm.design.scaling.dimensions`):
a length is in the file's length unit (``units.length``); an angle is in the file's angle
unit where the file's ``units.angle`` applies to it (a hexapod layout spacing:
spec/units.py converts those), in radians elsewhere (inside ``sin``/``cos``/``tan`` and the
DH ``theta``/``alpha`` fields, which stay radians); a name the mechanism reads in no angle
field (an exponent, or not read at all) is a pure number, written ``""``.  A problem whose
names mix lengths and angles (it is solved unscaled) gives no unit for any name: ``None``.
"""

from __future__ import annotations

from typing import Dict, Optional

from ..design.scaling import LENGTH, TRIG, MixedDimension, dimensions
from ..spec.schema import CirclePoint, DHLoops

DIMENSIONLESS = ""


def _read(tree, angle: bool, out: Dict[str, bool]) -> None:
    """name -> read in an angle context, for every name of ``tree`` (``angle``: the field's)."""
    kind = tree[0]
    if kind == "name":
        out[tree[1]] = out.get(tree[1], False) or angle
    elif kind == "call":
        _read(tree[2], angle or tree[1] in TRIG, out)
    elif kind == "un":
        _read(tree[2], angle, out)
    elif kind == "bin":
        _read(tree[2], angle, out)
        _read(tree[3], angle and tree[1] != "**", out)  # an exponent is a pure number


def _angle_fields(problem):
    """(Expr, in the file's angle unit) of every angle field of the mechanism: hexapod
    spacings follow ``units.angle``; DH ``theta``/``alpha`` stay radians."""
    mech = problem.mechanism
    if isinstance(mech, DHLoops):
        for m in mech.matrices.values():
            yield m.theta, False
            yield m.alpha, False
        return
    for leg in mech.legs:
        for point in (leg.base, leg.platform):
            if isinstance(point, CirclePoint):
                yield point.spacing, True


def _trig_names(problem) -> set:
    """Names read inside a trigonometric call anywhere (those are radians whatever the file says)."""
    out: Dict[str, bool] = {}
    mech = problem.mechanism
    exprs = []
    if isinstance(mech, DHLoops):
        for m in mech.matrices.values():
            exprs += [m.s, m.a]
    else:
        for leg in mech.legs:
            for point in (leg.base, leg.platform):
                exprs += [point.radius] if isinstance(point, CirclePoint) else list(point.coords)
    for e in exprs:
        _read(e.tree, False, out)
    return {n for n, angle in out.items() if angle}


def _through_parameters(problem, names: set) -> set:
    """``names`` and every name the parameters among them are written in."""
    out, pending = set(), list(names)
    while pending:
        n = pending.pop()
        if n in out:
            continue
        out.add(n)
        if n in problem.parameters:
            pending += list(problem.parameters[n].names)
    return out


def variable_units(problem) -> Optional[Dict[str, str]]:
    """Unit of every design variable, actuator and parameter (``""``: a pure number); None
    when a name is read both as a length and as an angle."""
    try:
        dims = dimensions(problem)
    except MixedDimension:
        return None
    in_file_unit: set = set()
    in_radians = _trig_names(problem)
    for expr, follows_file in _angle_fields(problem):
        names: Dict[str, bool] = {}
        _read(expr.tree, True, names)
        (in_file_unit if follows_file else in_radians).update(n for n, angle in names.items() if angle)
    in_file_unit = _through_parameters(problem, in_file_unit)
    in_radians = _through_parameters(problem, in_radians)
    out = {}
    for name, exponent in dims.items():
        if exponent == LENGTH:
            out[name] = problem.units.length
        elif name in in_file_unit:
            out[name] = problem.units.angle
        elif name in in_radians or name in problem.actuators:
            out[name] = "rad"  # an actuator not a length is a rotary joint
        else:
            out[name] = DIMENSIONLESS
    return out


def design_units(problem) -> Optional[Dict[str, str]]:
    """Unit of each design variable as the file writes it (None: mixed dimensions)."""
    units = variable_units(problem)
    return None if units is None else {n: units[n] for n in problem.design_names}


def actuator_unit(problem) -> Optional[str]:
    """The one unit of every actuator (None when they differ or cannot be told)."""
    units = variable_units(problem)
    if units is None:
        return None
    found = {units[a] for a in problem.actuators}
    return found.pop() if len(found) == 1 else None


def with_unit(value_text: str, unit: Optional[str]) -> str:
    """``60 mm``, ``32.5 deg``; a pure number or an unknown unit: the value alone."""
    return f"{value_text} {unit}" if unit else value_text


PER_RADIAN = (
    "the Jacobians and the objective (per radian of a rotary actuator; orientation rows in rad), "
    "the orientation rows of error bounds and budgets, and the loads' rotations"
)


def value_units(problem) -> dict:
    """The ``value_units`` section of result.json: the unit each actuator and each passive
    joint is written in there (an angle in the file's angle unit, a length in its length
    unit), the Euler angles' unit, and what stays per radian (:data:`PER_RADIAN`).

    An actuator or a joint is a length where the mechanism reads it as one: a hexapod's
    actuators and its platform position (x, y, z), a DH name in an ``s`` field; every other
    one is a revolute joint's angle."""
    length, angle = problem.units.length, problem.units.angle
    mech = problem.mechanism
    if isinstance(mech, DHLoops):
        in_s = {n for m in mech.matrices.values() for n in m.s.names}
        acts = {a: length if a in in_s else angle for a in mech.actuators}
        joints = {j: length if j in in_s else angle for j in mech.joints}
    else:  # a hexapod: leg lengths, the platform's position then its three angles
        acts = dict.fromkeys(mech.actuators, length)
        joints = {j: length if i < 3 else angle for i, j in enumerate(mech.joints)}
    return {"euler": angle, "actuators": acts, "joints": joints, "per_radian": PER_RADIAN}
