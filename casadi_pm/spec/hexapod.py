"""Reader of the hexapod front end: six legs by joint coordinates, explicit or by the
semi-regular 6-6 layout -> :class:`~casadi_pm.spec.schema.Hexapod`."""

from __future__ import annotations

from ..errors import ProblemError
from . import magnitudes
from .checks import expression, mapping, show, vector
from .schema import LEG_TYPES, CartesianPoint, CirclePoint, Hexapod, HexapodLeg
from .units import RADIAN_METRES, Units, angle_expression

REQUIRED = ("hexapod",)

# The semi-regular 6-6 layout, leg by leg: (centre deg, side) of the base joint and of the
# platform joint.  Base joints in pairs about 0, 120, 240 deg, platform joints in pairs about
# 60, 180, 300 deg; leg k joins the k-th base joint to the platform joint next to it (the
# usual zig-zag).
SEMI_REGULAR = (
    ((0, -1), (-60, 1)),
    ((0, 1), (60, -1)),
    ((120, -1), (60, 1)),
    ((120, 1), (180, -1)),
    ((240, -1), (180, 1)),
    ((240, 1), (300, -1)),
)


def mechanism(node, allowed_names, unit: Units = RADIAN_METRES) -> Hexapod:
    mapping(node, "hexapod", (), ("legs", "layout", "leg_type", "signs", "offsets"))
    if ("legs" in node) == ("layout" in node):
        raise ProblemError("hexapod", "give exactly one of legs (six explicit legs) or layout (semi_regular)")
    leg_type = node.get("leg_type", "UPS")
    if leg_type not in LEG_TYPES:
        raise ProblemError("hexapod.leg_type", f"expected one of {', '.join(LEG_TYPES)}, found {show(leg_type)}")
    signs = vector(node.get("signs", [1] * 6), "hexapod.signs", 6)
    for i, v in enumerate(signs):
        if v not in (1.0, -1.0):
            raise ProblemError(f"hexapod.signs[{i}]", f"expected 1 or -1, found {v}")
    # leg length = sign_k (q_k + offset_k): a built machine's actuator zero is seldom at zero
    # length (the convention of the leg_offset_<q> deviation; pm-calibrate writes them here)
    offsets = magnitudes.lengths(vector(node.get("offsets", [0] * 6), "hexapod.offsets", 6), "hexapod.offsets")

    def coords(x, path):
        if not isinstance(x, list) or len(x) != 3:
            raise ProblemError(path, f"expected [x, y, z] (numbers or expressions), found {show(x)}")
        return CartesianPoint(tuple(expression(v, f"{path}[{i}]", allowed_names) for i, v in enumerate(x)))

    legs = []
    if "legs" in node:
        lst = node["legs"]
        if not isinstance(lst, list) or len(lst) != 6:
            raise ProblemError("hexapod.legs", f"expected a list of 6 legs, found {show(lst)}")
        for i, leg in enumerate(lst):
            path = f"hexapod.legs[{i}]"
            mapping(leg, path, ("base", "platform"), ("type",))
            t = leg.get("type", leg_type)
            if t not in LEG_TYPES:
                raise ProblemError(f"{path}.type", f"expected one of {', '.join(LEG_TYPES)}, found {show(t)}")
            legs.append(
                HexapodLeg(
                    coords(leg["base"], f"{path}.base"),
                    coords(leg["platform"], f"{path}.platform"),
                    t,
                    signs[i],
                    offsets[i],
                )
            )
    else:
        keys = ("base_radius", "platform_radius", "base_spacing", "platform_spacing")
        lay = mapping(node["layout"], "hexapod.layout", ("kind",) + keys)
        if lay["kind"] != "semi_regular":
            raise ProblemError("hexapod.layout.kind", f"expected semi_regular, found {show(lay['kind'])}")
        angles = ("base_spacing", "platform_spacing")  # in radians inside; in the file's angle unit
        written = {k: angle_expression(lay[k], unit, f"hexapod.layout.{k}") if k in angles else lay[k] for k in keys}
        v = {k: expression(written[k], f"hexapod.layout.{k}", allowed_names) for k in keys}
        for i, ((b_deg, b_side), (c_deg, c_side)) in enumerate(SEMI_REGULAR):
            legs.append(
                HexapodLeg(
                    CirclePoint(v["base_radius"], v["base_spacing"], b_deg, b_side),
                    CirclePoint(v["platform_radius"], v["platform_spacing"], c_deg, c_side),
                    leg_type,
                    signs[i],
                    offsets[i],
                )
            )
    return Hexapod(tuple(legs))
