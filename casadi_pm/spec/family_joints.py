"""The passive revolute joints of a family, by the names a designer gives them:
``constraints.joint_limits`` of a ``planar_3rrr`` or ``prs3`` file.

A template (:mod:`.planar_3rrr`, :mod:`.prs3`) writes DH joint variables (``e_1``, ``r_1``, ...)
whose zero is where the DH convention puts it; a designer sets the range of the joint's angle
in the mechanism's own terms, the same range for the three legs (``[min, max]``) or one a
leg (three ``[min, max]``), in the file's angle unit:

``planar_3rrr``
    ``elbow``: the signed angle (counter-clockwise, seen from +z) from the proximal link
    (motor -> elbow) to the distal link (elbow -> platform joint); 0 is the stretched leg and
    +-180 deg the folded one, so ``[20, 160]`` keeps every elbow on one side of its leg, away
    from both singular configurations.  It is the DH variable ``e_k`` itself.
    ``platform_joint``: the signed angle from the distal link (elbow -> platform joint) to the
    direction from the platform joint towards the platform's centre (the origin of the
    platform points): 0 when the link points at the centre.  It is ``p_k + atan2(-b_y, -b_x)``
    (b_k the platform point), so the platform points must be numbers here.

``prs3``
    ``revolute``: the rod's angle from its rail at the slider's revolute joint, in the leg's
    plane, positive leaning the rod towards the base's axis (0: the rod along the rail,
    perpendicular to the slider's travel otherwise).  It is ``-r_k - pi/2``.  The spherical
    joint at the platform is a cone: ``constraints.joint_cones.platform`` (the rod against the
    platform's normal, or an axis of the platform frame), as for a hexapod.

Each range is one NLP row a pose and joint, ``cos(angle - middle) - cos(half width) >= 0``,
which is the range exactly for any width below a full turn and does not depend on which turn
the joint variable is on (:mod:`casadi_pm.design.joint_angles`); the report re-checks it by the
angle itself (:func:`casadi_pm.design.joint_angles.joint_angles`).

What is refused, with the key: a name the family does not have, a range of zero or a full
turn or more, ``joint_cones`` of a planar 3-RRR (its joints are revolutes: their ranges are
these), ``joint_cones.base`` of a 3-PRS (the base joint is the slider's revolute: ``revolute``).
"""

from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

from ..errors import ProblemError
from . import expr as _expr
from .checks import interval, show
from .schema import JointAngleLimit

# family -> designer name -> (DH joint variable of leg k, sign, offset in rad; None: per leg,
# from the platform points, _platform_offsets)
NAMES: Dict[str, Dict[str, Tuple[str, float, Optional[float]]]] = {
    "planar_3rrr": {"elbow": ("e_{k}", 1.0, 0.0), "platform_joint": ("p_{k}", 1.0, None)},
    "prs3": {"revolute": ("r_{k}", -1.0, -math.pi / 2)},
}
# the DH joint variables the template writes (constraints.joint_limits may still bound them raw)
DH_JOINTS = {
    "planar_3rrr": ("e", "p"),
    "prs3": ("r", "s1", "s2", "s3"),
}
LEGS = 3


def _ranges(value, path, degrees) -> list:
    """[min, max] for every leg, or three of them -> three (lo, hi) in rad."""
    if isinstance(value, list) and len(value) == LEGS and all(isinstance(v, list) for v in value):
        pairs = [(v, f"{path}[{k}]") for k, v in enumerate(value)]
    else:
        pairs = [(value, path)] * LEGS
    out = []
    for v, p in pairs:
        lo, hi = interval(v, p)
        if degrees:
            lo, hi = math.radians(lo), math.radians(hi)
        if not 0 < hi - lo < 2 * math.pi:
            unit = "deg" if degrees else "rad"
            turn = "360" if degrees else "2 pi"
            raise ProblemError(p, f"expected [min, max] ({unit}) with 0 < max - min < {turn}, found {show(v)}")
        out.append((lo, hi))
    return out


def _platform_offsets(data) -> list:
    """atan2(-b_y, -b_x) of each platform point of a planar_3rrr (rad): the direction towards the
    platform's centre in the platform frame."""
    points = data["planar_3rrr"].get("platform")
    out = []
    for k in range(LEGS):
        path = f"planar_3rrr.platform[{k}]"
        try:
            xy = [_expr.parse(points[k][i], f"{path}[{i}]") for i in range(2)]
        except (TypeError, IndexError, KeyError):
            return [0.0] * LEGS  # malformed: the template's own check names the key
        if any(not e.is_constant for e in xy):
            used = sorted(set().union(*(e.names for e in xy)))
            raise ProblemError(
                "constraints.joint_limits.platform_joint",
                f"the platform joint's angle is measured towards the platform's centre, so {path} must be numbers; "
                f"it uses {', '.join(used)}",
            )
        bx, by = (e.value() for e in xy)
        if bx == 0 and by == 0:
            raise ProblemError(
                "constraints.joint_limits.platform_joint",
                f"{path} is the platform's centre: the direction towards the centre is not defined there",
            )
        out.append(math.atan2(-by, -bx))
    return out


def split(data: dict, family: str):
    """``(data without the family's joint names in constraints.joint_limits, the
    JointAngleLimit records)``; ``data`` itself unchanged.  Other families pass through."""
    names = NAMES.get(family)
    cons = data.get("constraints")
    if names is None or not isinstance(cons, dict):
        return data, ()
    cones = cons.get("joint_cones")
    if family == "planar_3rrr" and cones is not None:
        raise ProblemError(
            "constraints.joint_cones",
            "the joints of a planar 3-RRR are revolutes about vertical axes: set their ranges with "
            "constraints.joint_limits.elbow and platform_joint",
        )
    if family == "prs3" and isinstance(cones, dict) and cones.get("base") is not None:
        raise ProblemError(
            "constraints.joint_cones.base",
            "the base joint of a 3-PRS is the slider's revolute: set its range with constraints.joint_limits.revolute "
            "(joint_cones.platform, the spherical joints, applies)",
        )
    check_names(data, family)
    limits = cons.get("joint_limits")
    if not isinstance(limits, dict) or not any(n in limits for n in names):
        return data, ()
    degrees = isinstance(data.get("units"), dict) and data["units"].get("angle") == "deg"
    out = []
    for name, (pattern, sign, offset) in names.items():
        if name not in limits:
            continue
        path = f"constraints.joint_limits.{name}"
        offsets = _platform_offsets(data) if offset is None else [offset] * LEGS
        for k, (lo, hi) in enumerate(_ranges(limits[name], path, degrees)):
            out.append(JointAngleLimit(name, k, pattern.format(k=k + 1), sign, offsets[k], lo, hi))
    rest = {n: v for n, v in limits.items() if n not in names}
    return {**data, "constraints": {**cons, "joint_limits": rest}}, tuple(out)


def check_names(data: dict, family: str) -> None:
    """A ``constraints.joint_limits`` key of a family file that is neither a designer's name
    nor a DH joint variable of the template is refused with the family's names."""
    names = NAMES.get(family)
    cons = data.get("constraints")
    limits = cons.get("joint_limits") if isinstance(cons, dict) else None
    if names is None or not isinstance(limits, dict):
        return
    dh = {f"{j}_{k}" for j in DH_JOINTS[family] for k in range(1, LEGS + 1)}
    for n in limits:
        if n not in names and n not in dh:
            raise ProblemError(
                f"constraints.joint_limits.{n}",
                f"{show(n)} is not a joint of the {family}: expected {' or '.join(names)} "
                f"(or a DH joint variable of the template: {', '.join(sorted(dh))})",
            )
