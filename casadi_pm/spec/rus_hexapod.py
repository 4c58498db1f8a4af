"""The ``rus_hexapod`` family: a 6-RUS rotary hexapod written as DH loops.

A template, not a front end: :func:`expand` turns the ``rus_hexapod`` section into the
``joints``, ``actuators``, ``matrices``, ``loops``, ``platform`` and ``legs`` of the DH-loop
front end, which builds and solves it like any other closure.

Geometry (the semi-regular layout of the hexapod front end, :data:`.hexapod.SEMI_REGULAR`):
leg k's motor sits at B_k = base_radius (cos g_k, sin g_k, 0), g_k = c_k + side_k
base_half_angle, in pairs about c = 0, 120, 240 deg; its spherical joint at P_k =
platform_radius (cos h_k, sin h_k, 0) in the platform frame, in pairs about 60, 180, 300
deg at +- platform_half_angle, leg k joined to the platform pair next to it (the zig-zag).
The crank's zero direction is horizontal, u_k = cos d_k r_k + sin d_k t_k (r_k radial, t_k
the tangent, d_k = side_k (90 deg - crank_beta)): ``crank_beta = 0`` puts the cranks along
the tangent, the two of a pair pointing away from each other; ``crank_beta`` turns them
outwards.  The motor axis is a_k = u_k x z (horizontal, perpendicular to the crank) and the
crank angle q_k (the actuator) lifts the crank tip:

    C_k = B_k + crank (cos q_k u_k + sin q_k z),   |t + R P_k - C_k| = rod.

The rod carries a universal joint at C_k (its first axis along a_k, its second
perpendicular to a_k and to the rod) and a spherical joint at the platform (three
intersecting revolute axes; the first parallel to the universal joint's second axis, the
third along the platform's z axis, so that the middle angle is near +-90 deg on a working
machine, far from the parametrisation's own singularity at 0).

Units: lengths in the file's unit.  The angle keys (``base_half_angle``,
``platform_half_angle``, ``crank_beta``) and the crank angles of ``poses[].q`` and
``constraints.stroke`` are in the file's angle unit: with ``units: {angle: deg}`` they are
degrees, turned into radians here (inside the crank angles are radians, as every DH
joint value is; result.json writes them in the file's unit, results/written_units.py).
In a degree file an angle key may not be a design variable or a parameter (the report
would label it rad: the DH fields it enters are radians); write the file in radians to
optimise an angle.

Loops: leg 1 out to the platform, then leg k (k = 2..6) back to the base: five loops of
six equations for the 30 passive joints (5 a leg: 2 at the universal joint, 3 at the
spherical one).  ``platform.dof`` is not set: the platform has all six degrees of freedom.

Poses: crank angles (``poses[].q``) or platform poses and a ``workspace`` like a
hexapod's, each solved by inverse kinematics from the closed form of
:mod:`casadi_pm.model.rus_ik` (the home configuration's branch).  What the hexapod front
end offers and the template does not: ``hexapod.signs`` and ``offsets`` (the crank angle is
read from the horizontal).  Joint cones: the legs are
the rods (base joint centre C_k, platform joint centre P_k), so ``constraints.joint_cones.
platform`` (the spherical joints, their axis turning with the platform) applies as for a
hexapod; ``joint_cones.base`` is refused: the universal joint turns with the crank, and a
cone axis fixed in the base frame would not be its mounting axis.
"""

from __future__ import annotations

import math

from ..errors import ProblemError
from .checks import mapping
from .dh_template import (
    actuator_names,
    angle_in_radians,
    degree_file,
    dh_problem,
    platform_section,
    poses_in_radians,
    value,
)
from .hexapod import SEMI_REGULAR

REQUIRED = ("rus_hexapod",)
DEFAULT_ACTUATORS = [f"q_{k}" for k in range(1, 7)]
LENGTHS = ("base_radius", "platform_radius", "crank", "rod")
ANGLES = ("base_half_angle", "platform_half_angle")
OPTIONAL = ("crank_beta", "actuators")


def expand(data: dict) -> dict:
    """The DH-loop problem of a ``model: rus_hexapod`` mapping (the other sections copied)."""
    node = mapping(data["rus_hexapod"], "rus_hexapod", LENGTHS + ANGLES, OPTIONAL)
    degrees = degree_file(data)
    named = set(data.get("design") or {}) | set(data.get("parameters") or {}) if degrees else set()
    v = {k: value(node[k], f"rus_hexapod.{k}") for k in LENGTHS}
    v.update({k: angle_in_radians(node[k], f"rus_hexapod.{k}", degrees, named, "rus_hexapod") for k in ANGLES})
    beta = angle_in_radians(node.get("crank_beta", 0), "rus_hexapod.crank_beta", degrees, named, "rus_hexapod")
    acts = actuator_names(node, "rus_hexapod", DEFAULT_ACTUATORS, "the crank angles")
    platform = platform_section(data, "rus_hexapod")
    if "dof" in platform:
        raise ProblemError("platform.dof", "a 6-RUS platform has all six degrees of freedom; leave dof out")
    cones = (data.get("constraints") or {}).get("joint_cones") if isinstance(data.get("constraints"), dict) else None
    if isinstance(cones, dict) and cones.get("base") is not None:
        raise ProblemError(
            "constraints.joint_cones.base",
            "the universal joints of a 6-RUS turn with their cranks: a cone about an axis fixed in the base "
            "is not their range of motion (joint_cones.platform, the spherical joints, applies)",
        )
    platform["frame"] = {"loop": 1, "after": "L1_O"}

    def gamma(k):  # motor angle of leg k (0-based), rad
        (centre, side), _ = SEMI_REGULAR[k]
        return f"({math.radians(centre)!r} + {side}*{v['base_half_angle']})"

    def eta(k):  # platform joint angle of leg k in the platform frame, rad
        _, (centre, side) = SEMI_REGULAR[k]
        return f"({math.radians(centre)!r} + {side}*{v['platform_half_angle']})"

    def delta(k):  # crank zero direction from the radial, rad
        (_, side), _ = SEMI_REGULAR[k]
        return f"({side}*(pi/2 - {beta}))"

    # leg 1, base to platform: motor position, motor axis, crank, the universal joint (about
    # a_1, then across) and the rod, the spherical joint, back to the platform's centre
    matrices = {
        "L1_B": {"theta": gamma(0), "a": v["base_radius"]},
        "L1_M": {"theta": delta(0), "alpha": "pi/2"},
        "L1_C": {"theta": acts[0], "a": v["crank"]},
        "L1_U": {"theta": "u1_1", "alpha": "pi/2"},
        "L1_R": {"theta": "u2_1", "a": v["rod"]},
        "L1_S1": {"theta": "s1_1", "alpha": "pi/2"},
        "L1_S2": {"theta": "s2_1", "alpha": "pi/2"},
        "L1_S3": {"theta": "s3_1", "a": f"-{v['platform_radius']}"},
        "L1_O": {"theta": f"-{eta(0)}"},
    }
    leg1 = list(matrices)
    joints = ["u1_1", "u2_1", "s1_1", "s2_1", "s3_1"]
    loops: list = []
    legs = [{"base": {"loop": 1, "after": "L1_C"}, "platform": {"loop": 1, "after": "L1_R"}}]
    for k in range(2, 7):
        # leg k, platform to base: the spherical joint, the rod, the universal joint, the
        # crank back to the motor, the motor axis undone, the base centre
        own = {
            f"L{k}_P": {"theta": eta(k - 1), "a": v["platform_radius"]},
            f"L{k}_S1": {"theta": f"s1_{k}", "alpha": "pi/2"},
            f"L{k}_S2": {"theta": f"s2_{k}", "alpha": "pi/2"},
            f"L{k}_R": {"theta": f"s3_{k}", "a": v["rod"]},
            f"L{k}_U": {"theta": f"u2_{k}", "alpha": "pi/2"},
            f"L{k}_C": {"theta": f"u1_{k}", "a": f"-{v['crank']}"},
            f"L{k}_Q": {"theta": f"-{acts[k - 1]}", "alpha": "-pi/2"},
            f"L{k}_M": {"theta": f"-{delta(k - 1)}", "a": f"-{v['base_radius']}"},
            f"L{k}_Z": {"theta": f"-{gamma(k - 1)}"},
        }
        matrices.update(own)
        loops.append(leg1 + list(own))
        legs.append({"base": {"loop": k - 1, "after": f"L{k}_R"}, "platform": {"loop": k - 1, "after": f"L{k}_P"}})
        joints += [f"s1_{k}", f"s2_{k}", f"s3_{k}", f"u2_{k}", f"u1_{k}"]
    return dh_problem(
        poses_in_radians(data) if degrees else data,
        "rus_hexapod",
        joints=joints,
        actuators=acts,
        matrices=matrices,
        loops=loops,
        platform=platform,
        legs=legs,
    )
