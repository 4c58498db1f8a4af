"""The ``prs3`` family: a 3-PRS parallel manipulator written as DH loops.

A template, not a front end: :func:`expand` turns the ``prs3`` section into the ``joints``,
``actuators``, ``matrices``, ``loops``, ``platform`` and ``legs`` of the DH-loop front end.

Geometry: leg k (k = 1, 2, 3) stands at the angle g_k about the base's z axis (default 0,
120, 240 deg), in the plane spanned by the radial u_k = (cos g_k, sin g_k, 0) and z.  Its
rail starts at B_k = base_radius u_k and runs along d_k = sin(rail_angle) u_k +
cos(rail_angle) z (``rail_angle`` 0: vertical; positive: leaning outwards); the slider, at
S_k = B_k + q_k d_k (q_k the actuator, the slider's travel), carries a revolute joint about
the tangent a_k = (-sin g_k, cos g_k, 0); a rod of length ``rod`` joins it to a spherical
joint at P_k = t + R p_k, p_k = platform_radius u_k in the platform frame.  The revolute
keeps P_k in the leg's plane:

    (t + R p_k - B_k) . a_k = 0,   |t + R p_k - S_k| = rod   (k = 1, 2, 3).

The platform has three degrees of freedom, its height and its tilts: ``platform.dof`` is
``[Z, psi, theta]`` (zyx Euler angles: psi about x, theta about y); X, Y and the yaw phi
follow from them (the parasitic motions, in the poses' report).

DH chain of leg k, base to platform (``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)``):
``{theta: g_k, a: base_radius, alpha: -pi/2}`` (at B_k, z along a_k), ``{theta: rail_angle,
alpha: pi/2}`` (z along d_k), ``{s: q_k, alpha: -pi/2}`` (the slider, z along a_k), ``{theta:
r_k, a: rod}`` (the revolute and the rod), three revolutes of the spherical joint (the last
about the platform's z axis, so that the middle angle is near +-90 deg on a working machine,
far from the parametrisation's singularity at 0), ``a: -platform_radius`` to the platform's
centre and ``theta: -g_k`` to the platform frame.  Two loops: leg 1 out to the platform,
then leg k (k = 2, 3) back (:func:`.dh_template.reverse_chain`): 12 equations for the 12
passive joints (4 a leg).

Units: lengths (and q_k) in the file's unit.  ``rail_angle`` and ``arm_angles`` are in the
file's angle unit (radians, or degrees with ``units: {angle: deg}``, turned into radians
here; in a degree file they are numbers, not design variables).
"""

from __future__ import annotations

import math

from ..errors import ProblemError
from .checks import mapping, show
from .dh_template import (
    actuator_names,
    angle_in_radians,
    degree_file,
    dh_problem,
    platform_section,
    reverse_chain,
    value,
)

REQUIRED = ("prs3",)
DOF = ["Z", "psi", "theta"]
DEFAULT_ACTUATORS = ["q_1", "q_2", "q_3"]
DEFAULT_ANGLES_DEG = (0.0, 120.0, 240.0)
LENGTHS = ("base_radius", "platform_radius", "rod")
OPTIONAL = ("rail_angle", "arm_angles", "actuators")
# the forward chain's matrices, leg k's named P<k>_<suffix>; the reversed ones Q<k>_<suffix>
SUFFIXES = ("B", "I", "S", "R", "S1", "S2", "S3", "O")


def leg_chain(k: int, g: str, v: dict, rail: str, act: str) -> list:
    """Leg k's DH matrices from the base frame to the platform frame (module docstring)."""
    return [
        {"theta": g, "a": v["base_radius"], "alpha": "-pi/2"},
        {"theta": rail, "alpha": "pi/2"},
        {"s": act, "alpha": "-pi/2"},
        {"theta": f"r_{k}", "a": v["rod"]},
        {"theta": f"s1_{k}", "alpha": "pi/2"},
        {"theta": f"s2_{k}", "alpha": "pi/2"},
        {"theta": f"s3_{k}", "a": f"-{v['platform_radius']}"},
        {"theta": f"-{g}"},
    ]


def expand(data: dict) -> dict:
    """The DH-loop problem of a ``model: prs3`` mapping (the other sections copied)."""
    node = mapping(data["prs3"], "prs3", LENGTHS, OPTIONAL)
    degrees = degree_file(data)
    named = set(data.get("design") or {}) | set(data.get("parameters") or {}) if degrees else set()
    v = {k: value(node[k], f"prs3.{k}") for k in LENGTHS}
    rail = angle_in_radians(node.get("rail_angle", 0), "prs3.rail_angle", degrees, named, "prs3")
    default = list(DEFAULT_ANGLES_DEG) if degrees else [math.radians(a) for a in DEFAULT_ANGLES_DEG]
    angles = node.get("arm_angles", default)
    if not isinstance(angles, list) or len(angles) != 3:
        unit = "deg" if degrees else "rad"
        raise ProblemError("prs3.arm_angles", f"expected 3 angles ({unit}), found {show(angles)}")
    g = [angle_in_radians(a, f"prs3.arm_angles[{i}]", degrees, named, "prs3") for i, a in enumerate(angles)]
    acts = actuator_names(node, "prs3", DEFAULT_ACTUATORS, "the sliders' travels")
    platform = platform_section(data, "prs3")
    if platform.get("euler", "zyx") != "zyx":
        raise ProblemError("platform.euler", "the 3-PRS template's tilts are psi and theta of zyx; leave euler out")
    platform.setdefault("dof", DOF)
    platform["frame"] = {"loop": 1, "after": "P1_O"}

    first = leg_chain(1, g[0], v, rail, acts[0])
    matrices = {f"P1_{s}": m for s, m in zip(SUFFIXES, first)}
    leg1 = list(matrices)
    joints = ["r_1", "s1_1", "s2_1", "s3_1"]
    loops: list = []
    # leg frames: the base joint centre is the slider (after P<k>_S), the platform joint
    # centre the end of the rod (after P<k>_R); walked back, the matrix holding the angle of
    # forward matrix i ends at the origin of forward frame i - 2 (reverse_chain)
    legs = [{"base": {"loop": 1, "after": "P1_S"}, "platform": {"loop": 1, "after": "P1_R"}}]
    for k in (2, 3):
        back = reverse_chain(leg_chain(k, g[k - 1], v, rail, acts[k - 1]))
        names = [f"Q{k}_x"] + [f"Q{k}_{s}" for s in reversed(SUFFIXES)]
        matrices.update(zip(names, back))
        loops.append({"matrices": leg1 + names, "equations": "all"})
        legs.append({"base": {"loop": k - 1, "after": f"Q{k}_S1"}, "platform": {"loop": k - 1, "after": f"Q{k}_S2"}})
        joints += [f"r_{k}", f"s1_{k}", f"s2_{k}", f"s3_{k}"]
    return dh_problem(
        data, "prs3", joints=joints, actuators=acts, matrices=matrices, loops=loops, platform=platform, legs=legs
    )
