"""What every family template (:mod:`.planar_3rpr`, :mod:`.delta`, :mod:`.rus_hexapod`,
:mod:`.prs3`, :mod:`.planar_3rrr`)
shares: its ``platform`` section checked, and the DH-loop problem it hands on.

A template writes the ``joints``, ``actuators``, ``matrices``, ``loops``, ``platform``
and ``legs`` of the DH-loop front end; the other sections of the file are copied as they
are (the loader reads them as for any DH problem).
"""

from __future__ import annotations

import math

from ..errors import ProblemError
from . import expr as _expr
from .checks import identifier, show
from .units import Units, refuse_pi_in_degrees


def actuator_names(node: dict, family: str, default: list, what: str) -> list:
    """``<family>.actuators``: ``len(default)`` identifiers (``what`` they are, for the message)."""
    acts = node.get("actuators", default)
    if not isinstance(acts, list) or len(acts) != len(default):
        raise ProblemError(f"{family}.actuators", f"expected {len(default)} names ({what}), found {show(acts)}")
    for i, a in enumerate(acts):
        identifier(a, f"{family}.actuators[{i}]")
    return list(acts)


def platform_section(data: dict, family: str) -> dict:
    """A copy of the file's ``platform`` mapping (empty if not given); ``frame`` is refused:
    the template places the platform frame itself."""
    node = data.get("platform")
    if node is not None and not isinstance(node, dict):
        raise ProblemError("platform", f"expected a mapping, found {show(node)}")
    platform = dict(node or {})
    if "frame" in platform:
        raise ProblemError("platform.frame", f"the {family} template places the platform frame itself")
    return platform


def planar_platform_section(data: dict, family: str, dof: list, after: str) -> dict:
    """:func:`platform_section` of a planar family: zyx Euler angles only (its angle is phi;
    zxz is singular there), ``dof`` by default, the frame after loop 1's matrix ``after``."""
    platform = platform_section(data, family)
    if platform.get("euler", "zyx") != "zyx":
        raise ProblemError(
            "platform.euler", "a planar platform turns about z only: its angle is phi of zyx (zxz is singular there)"
        )
    platform.setdefault("dof", dof)
    platform["frame"] = {"loop": 1, "after": after}
    return platform


def dh_problem(data: dict, family: str, *, joints, actuators, matrices, loops, platform, legs) -> dict:
    """The DH-loop problem: ``data`` without ``model``, the family's section and ``platform``,
    plus what the template wrote."""
    out = {k: v for k, v in data.items() if k not in ("model", family, "platform")}
    out.update(
        model="dh_loops",
        joints=list(joints),
        actuators=list(actuators),
        matrices=matrices,
        loops=loops,
        platform=platform,
        legs=legs,
    )
    return out


def value(v, path) -> str:
    """A length or angle key as DH expression text (a number or an expression string)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ProblemError(path, f"expected a number or an expression, found {show(v)}")
    return f"({v})"


def reverse_chain(chain: list) -> list:
    """The DH matrices (as field mappings) of ``chain`` walked backwards: the product of the
    result is the inverse of the product of ``chain``.

    The inverse of ``A_i = Z_i X_i`` (``Z_i = Rot_z(theta_i) Trans_z(s_i)``, ``X_i =
    Trans_x(a_i) Rot_x(alpha_i)``) is ``X_i^-1 Z_i^-1``, so the inverse of ``A_1 ... A_n`` is
    ``X_n^-1 (Z_n^-1 X_{n-1}^-1) ... (Z_2^-1 X_1^-1) Z_1^-1``: n + 1 DH matrices, the joint
    variables still in ``theta`` and ``s`` only.  The frame after the j-th of them
    (j = 1..n) has the origin of the frame after the (n - j)-th matrix of ``chain`` (the
    base for j = n) when the (n - j + 1)-th matrix of ``chain`` has no ``s``."""

    def neg(f, key):
        x = f.get(key, 0)
        return 0 if x == 0 else f"-({x})"

    out = [{"a": neg(chain[-1], "a"), "alpha": neg(chain[-1], "alpha")}]
    for i in range(len(chain) - 1, 0, -1):
        out.append(
            {
                "theta": neg(chain[i], "theta"),
                "s": neg(chain[i], "s"),
                "a": neg(chain[i - 1], "a"),
                "alpha": neg(chain[i - 1], "alpha"),
            }
        )
    out.append({"theta": neg(chain[0], "theta"), "s": neg(chain[0], "s")})
    return [{k: x for k, x in m.items() if x != 0} for m in out]


def degree_file(data) -> bool:
    """The file declares ``units: {angle: deg}``."""
    units = data.get("units")
    return isinstance(units, dict) and units.get("angle") == "deg"


def angle_in_radians(v, path, degrees, named, family) -> str:
    """An angle key as DH expression text in radians; in a degree file a number or an
    expression of no design variable or parameter (``named``): the report would label such
    a variable rad, the DH fields it enters being radians."""
    text = value(v, path)
    if not degrees:
        return text
    if isinstance(v, str):
        used = sorted(_expr.parse(v, path).names & named)
        if used:
            raise ProblemError(
                path,
                f"{show(v)} uses {', '.join(used)}: in a degree file (units.angle: deg) an angle of the "
                f"{family} section is a number; to optimise it, write the file in radians",
            )
        refuse_pi_in_degrees(v, path, Units(angle="deg"))
    return f"({text}*pi/180)"


def poses_in_radians(data: dict) -> dict:
    """``poses[].q``, ``constraints.stroke`` and ``accuracy.actuator_resolution`` of a degree
    file in radians, for a family whose actuators are angles (shapes and types are left to
    their readers, which name the key).  The resolution too: 0.1 in a degree file is a
    0.1 deg encoder step, and was read as 0.1 rad (a 57x too large error bound)."""
    out = dict(data)

    def rad(x):
        return math.radians(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x

    poses = data.get("poses")
    if isinstance(poses, list):
        out["poses"] = [
            {**p, "q": [rad(v) for v in p["q"]]} if isinstance(p, dict) and isinstance(p.get("q"), list) else p
            for p in poses
        ]
    cons = data.get("constraints")
    if isinstance(cons, dict) and isinstance(cons.get("stroke"), list):
        stroke = [[rad(v) for v in s] if isinstance(s, list) else s for s in cons["stroke"]]
        out["constraints"] = {**cons, "stroke": stroke}
    acc = data.get("accuracy")
    if isinstance(acc, dict) and "actuator_resolution" in acc:
        out["accuracy"] = {**acc, "actuator_resolution": rad(acc["actuator_resolution"])}
    return out
