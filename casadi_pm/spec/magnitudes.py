"""Magnitude limits of the geometry: every length and angle of a problem is finite and in a
range where the numerics mean something, checked while the file is read.

The rule (:data:`RULE`, quoted in every message and in README.md): every length of the
geometry (DH ``s`` and ``a``, hexapod joint coordinates, layout radii, leg offsets, the
platform point, actuator lengths and platform positions of the poses and the workspace,
design values) is at most :data:`MAX_LENGTH` in magnitude, and every angle (DH ``theta``
and ``alpha``, layout spacings, Euler angles, revolute actuator values) at most
:data:`MAX_ANGLE` rad.  Expressions are evaluated with the joint variables at 0 at the
initial design and with each design variable at each of its finite bounds in turn (the
others at their initial values).  A tolerance may not exceed the machine's size
(:func:`machine_size`) for a length, nor :data:`MAX_ANGLE_TOLERANCE` for an angle.

Without it ``platform.point: [0, 0, 1e300]`` overflowed inside NumPy (RuntimeWarnings with
an installed file's path) and ``u_2: 1e300`` ended as "no assembly mode found" (cos of
1e300 is any number); 1e9 leaves a machine in metres or millimetres all the room it needs
and keeps squares and products far from the float range, 1e3 rad is 160 turns.
"""

from __future__ import annotations

import math

from ..errors import ExpressionError, ProblemError
from .expr import resolve_all
from .schema import CirclePoint
from .tolerances import classes_of
from .units import DEGREE_MODELS, MAX_RADIAN_EULER

MAX_LENGTH = 1e9
MAX_ANGLE = 1e3  # rad
MAX_ANGLE_TOLERANCE = math.pi  # rad: a deviation beyond half a turn is no tolerance
RULE = (
    f"every length of the geometry must be at most {MAX_LENGTH:g} and every angle at most {MAX_ANGLE:g} rad "
    f"in magnitude (expressions at the initial design and at each design bound, joint variables at 0)"
)
ANGLE_FIELDS = ("theta", "alpha")


def _refuse(path, kind, value, expression="", context=""):
    what = f"{expression} is {value:.3g}{context}, out of" if expression else f"{value:.3g} is out of"
    raise ProblemError(path, f"{what} any meaningful range for {kind}; {RULE}")


def length(value: float, path: str) -> float:
    if not abs(value) <= MAX_LENGTH:
        _refuse(path, "a length", value)
    return value


def angle(value: float, path: str) -> float:
    if not abs(value) <= MAX_ANGLE:
        _refuse(path, "an angle (rad)", value)
    return value


def lengths(values, path: str) -> tuple:
    return tuple(length(v, f"{path}[{i}]") for i, v in enumerate(values))


def angles(values, path: str) -> tuple:
    return tuple(angle(v, f"{path}[{i}]") for i, v in enumerate(values))


# ----------------------------------------------------------------------------- the evaluated geometry


def _design_points(problem):
    """(env of design variables, where) at the initial design and at each finite bound."""
    initial = dict(zip(problem.design_names, problem.design_initial))
    yield initial, ""
    for d in problem.design:
        for side, bound in (("lower", d.lower), ("upper", d.upper)):
            if math.isfinite(bound) and bound != d.initial:
                yield {**initial, d.name: bound}, f"design.{d.name}.{side} = {bound:g}"


def _fields(problem):
    """(key path, Expr, kind) of every expression of the geometry."""
    mech = problem.mechanism
    if mech.kind == "dh_loops":
        for name, m in mech.matrices.items():
            for f in ("theta", "s", "a", "alpha"):
                yield f"matrices.{name}.{f}", getattr(m, f), "angle" if f in ANGLE_FIELDS else "length"
        return
    for k, leg in enumerate(mech.legs):
        for side in ("base", "platform"):
            point = getattr(leg, side)
            if isinstance(point, CirclePoint):  # one layout for every leg: its keys once
                if k == 0 and side == "base":
                    yield from _layout(mech)
            else:
                for i, e in enumerate(point.coords):
                    yield f"hexapod.legs[{k}].{side}[{i}]", e, "length"


def _layout(mech):
    first = mech.legs[0]
    for side, point in (("base", first.base), ("platform", first.platform)):
        yield f"hexapod.layout.{side}_radius", point.radius, "length"
        yield f"hexapod.layout.{side}_spacing", point.spacing, "angle"


def _context(e, env, problem, where) -> str:
    """ " with u_2 = 1e+300 (parameters.u_2), at design.x.upper = 2", for a message."""
    parts = []
    for n in sorted(e.names):
        if n in problem.parameters:
            parts.append(f"{n} = {env[n]:.3g} (parameters.{n})")
        elif n in problem.design_names:
            parts.append(f"{n} = {env[n]:.3g}")
    text = f" with {', '.join(parts)}" if parts else ""
    return text + (f" at {where}" if where else "")


def check(problem) -> None:
    """Every expression of the geometry, the poses' actuator values and the tolerances
    against :data:`RULE`; a ProblemError naming the key otherwise."""
    mech = problem.mechanism
    joint_vars = dict.fromkeys((*mech.joints, *mech.actuators), 0.0)
    variables = set(joint_vars)
    for env, where in _design_points(problem):
        try:
            env = resolve_all(problem.parameters, dict(env))
        except ExpressionError:
            if not where:
                raise  # undefined at the initial design: the model could not be built either
            continue  # undefined at a bound (1/d at d = 0) is the model's business: the optimiser stays inside
        for path, e, kind in _fields(problem):
            try:
                v = float(e.build({**env, **joint_vars}))
            except ExpressionError:
                if where or e.names & variables:
                    continue  # at a bound, or a value of the configuration (1/t1 at t1 = 0): not a constant
                raise
            limit = MAX_ANGLE if kind == "angle" else MAX_LENGTH
            if path.endswith("_spacing") and not problem.units.degrees and MAX_RADIAN_EULER < abs(v) <= 360:
                # a joint pair's spacing is below 2 pi/3 on a real layout: 50 "rad" is 50 deg;
                # beyond a full turn in degrees it is just out of range (below)
                raise ProblemError(
                    path,
                    f"{e.text!r} is {v:g} rad{_context(e, env, problem, where)}, beyond 2 pi; it looks like degrees: "
                    "write it in radians or declare units: {angle: deg}",
                )
            if not abs(v) <= limit:
                kind_ = "an angle (rad)" if kind == "angle" else "a length"
                _refuse(path, kind_, v, repr(e.text), _context(e, env, problem, where))
    _actuator_values(problem)
    _tolerances(problem)


def _actuator_values(problem) -> None:
    mech = problem.mechanism
    revolute = set()
    if mech.kind == "dh_loops":
        revolute = {n for m in mech.matrices.values() for n in m.theta.names} & set(mech.actuators)
    family = getattr(problem, "family", "")
    for k, pose in enumerate(problem.poses):
        for i, (name, v) in enumerate(zip(mech.actuators, getattr(pose, "q", ()))):
            if family and name in revolute and not problem.units.degrees and abs(v) > MAX_RADIAN_EULER:
                # a family's crank angle (delta, planar_3rrr, rus_hexapod) beyond a turn: 30 "rad" is 30 deg
                other = " or declare units: {angle: deg}" if family in DEGREE_MODELS else ""
                raise ProblemError(
                    f"poses[{k}].q[{i}]",
                    f"crank angle {v:g} rad is beyond 2 pi ({MAX_RADIAN_EULER:.4f}); it looks like degrees: "
                    f"write it in radians ({math.radians(v):.6g}){other}",
                )
            (angle if name in revolute else length)(v, f"poses[{k}].q[{i}]")
    stroke = problem.constraints.stroke if problem.constraints is not None else None
    for i, (name, bounds) in enumerate(zip(mech.actuators, stroke or ())):
        for j, v in enumerate(bounds):
            if family and name in revolute and not problem.units.degrees and abs(v) > MAX_RADIAN_EULER:
                # a crank's stroke of [-30, 90] "rad" is 19 turns: degrees written in a radian file
                other = " or declare units: {angle: deg}" if family in DEGREE_MODELS else ""
                raise ProblemError(
                    f"constraints.stroke[{i}][{j}]",
                    f"crank angle {v:g} rad is beyond 2 pi ({MAX_RADIAN_EULER:.4f}); it looks like degrees: "
                    f"write it in radians ({math.radians(v):.6g}){other}",
                )


# ----------------------------------------------------------------------------- the machine's size


def dh_chain_size(problem) -> float:
    """Sum of |s| + |a| over all matrices at the initial design (joint variables at 0,
    actuators at the largest |q| of the poses): an upper bound of the machine's extent."""
    mech = problem.mechanism
    env = dict(zip(problem.design_names, problem.design_initial))
    for n in mech.joints:
        env[n] = 0.0
    qmax = max((abs(v) for pose in problem.poses for v in getattr(pose, "q", ())), default=0.0)
    for n in mech.actuators:
        env[n] = qmax
    resolve_all(problem.parameters, env)
    return sum(abs(float(getattr(m, f).build(env))) for m in mech.matrices.values() for f in ("s", "a")) or 1.0


def machine_size(problem) -> float:
    """The machine's characteristic size at the initial design: the DH chain's length
    (:func:`dh_chain_size`), or for a hexapod the farthest joint centre from its frame's
    origin plus the longest leg (actuator poses) or farthest platform position."""
    mech = problem.mechanism
    if mech.kind == "dh_loops":
        return dh_chain_size(problem)
    env = resolve_all(problem.parameters, dict(zip(problem.design_names, problem.design_initial)))
    reach = 0.0
    for leg in mech.legs:
        for point in (leg.base, leg.platform):
            if isinstance(point, CirclePoint):
                reach = max(reach, abs(float(point.radius.build(env))))
            else:
                reach = max(reach, math.hypot(*(float(e.build(env)) for e in point.coords)))
    travel = 0.0
    for pose in problem.poses:
        if hasattr(pose, "q"):
            travel = max(travel, *(abs(leg.sign * (v + leg.offset)) for leg, v in zip(mech.legs, pose.q)))
        else:
            travel = max(travel, math.hypot(*pose.point))
    return (reach + travel) or 1.0


def _tolerances(problem) -> None:
    tol = problem.tolerances
    if tol is None:
        return
    size = None
    entries = [(f"tolerances.classes.{c}", c, v) for c, v in tol.classes.items()]
    entries += [(f"tolerances.parameters.{n}", classes_of(n)[0], v) for n, v in tol.parameters.items()]
    for path, cls, v in entries:
        if cls in ("dh_theta", "dh_alpha"):
            if v > MAX_ANGLE_TOLERANCE:
                raise ProblemError(
                    path, f"a tolerance of {v:.3g} rad is beyond half a turn (pi rad), the most an angle can be off"
                )
            continue
        size = machine_size(problem) if size is None else size
        if v > size:
            raise ProblemError(
                path,
                f"a tolerance of {v:.3g} is beyond the machine's size ({size:.3g}: "
                + ("the sum of its DH lengths" if problem.mechanism.kind == "dh_loops" else "joint reach plus travel")
                + " at the initial design)",
            )
