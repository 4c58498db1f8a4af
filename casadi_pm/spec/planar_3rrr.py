"""The ``planar_3rrr`` family: a planar 3-RRR parallel manipulator written as DH loops.

A template, not a front end: :func:`expand` turns the ``planar_3rrr`` section into the
``joints``, ``actuators``, ``matrices``, ``loops``, ``platform`` and ``legs`` of the DH-loop
front end.  Leg k: an actuated revolute joint at the base point A_k turns the proximal link
(length ``proximal``) to the absolute angle q_k (from the base's x axis, counter-clockwise);
a passive revolute joint at its tip, the elbow C_k = A_k + proximal (cos q_k, sin q_k),
carries the distal link (length ``distal``) to a passive revolute joint at the platform
point B_k (``platform`` points, in the platform frame).  Every axis is vertical:

    |X + R(phi) b_k - C_k(q_k)| = distal   (k = 1, 2, 3),

so at fixed q the forward kinematics is the 3-RPR's with the elbows as base points (up to
6 assembly modes); each leg adds its two elbow branches to the inverse kinematics (the
circles about A_k and B_k meet twice).  ``platform.dof`` is ``[X, Y, phi]`` (phi, the zyx
Euler angle about z, is the platform's rotation, as for :mod:`.planar_3rpr`).

DH chain of leg k, base to platform: ``{a: A_x}``, ``{theta: pi/2, a: A_y}`` (the planar
translation, as in :mod:`.planar_3rpr`), ``{theta: q_k - pi/2, a: proximal}`` (the quarter turn
undone: q_k is the absolute angle), ``{theta: e_k, a: distal}``, ``{theta: p_k + pi/2, a:
-b_y}``, ``{theta: -pi/2, a: -b_x}`` (back to the platform's origin, the platform's axes).
Two planar loops, leg 1 out and leg k (k = 2, 3) back (:func:`.dh_template.reverse_chain`),
3 equations each: 6 equations for the 6 passive joints (e_k, p_k).

Working mode (``elbows``, optional): each leg's elbow sign, ``+`` or ``-``, the sign of the
cross product (crank x distal link) = sin e_k, e_k the elbow joint (the angle from the crank
to the distal link, counter-clockwise): the 3-RRR's 8 working modes.  ``+`` bends the elbow
right of the line A_k -> B_k (the distal link turned counter-clockwise from the crank), ``-``
left.  Given, the first pose's mode is chosen among those with these signs
(``assembly.platform_point`` then picks among them). Each later pose's mode, and the
optimiser's final design, must keep them: a change is an assembly error naming the pose
(numeric/working_mode.py), not a silent switch.  The design NLP keeps them too: each pose's
e_k is bounded to [0, pi] (``+``) or [-pi, 0] (``-``), wrapped at the start.  Left out, the
mode is chosen by point or condition alone, as before.

Units: lengths in the file's unit; the crank angles q_k of ``poses[].q`` and
``constraints.stroke`` in the file's angle unit (radians, or degrees with ``units: {angle:
deg}``, turned into radians here: inside they are radians; result.json writes them in the
file's unit, results/written_units.py).
"""

from __future__ import annotations

from ..errors import ProblemError
from .checks import mapping, show
from .dh_template import (
    actuator_names,
    degree_file,
    dh_problem,
    planar_platform_section,
    poses_in_radians,
    reverse_chain,
    value,
)
from .planar_3rpr import _points

REQUIRED = ("planar_3rrr",)
WORKING_MODE_KEY = "working mode"  # not an identifier: a problem file's own key can never be it
SIGNS = {"+": 1, "-": -1}


def elbow_signs(node) -> list:
    """``planar_3rrr.elbows``: three of ``+`` / ``-`` -> [+1 or -1, ...]."""
    if not isinstance(node, list) or len(node) != 3 or any(not isinstance(x, str) or x not in SIGNS for x in node):
        raise ProblemError(
            "planar_3rrr.elbows",
            f"expected three elbow signs, each + or - (the sign of crank x distal link, leg by leg), "
            f"found {show(node)}",
        )
    return [SIGNS[x] for x in node]


DOF = ["X", "Y", "phi"]
DEFAULT_ACTUATORS = ["q_1", "q_2", "q_3"]
SUFFIXES = ("ax", "ay", "A", "E", "B", "P")


def leg_chain(k: int, a: tuple, b: tuple, proximal: str, distal: str, act: str) -> list:
    """Leg k's DH matrices from the base frame to the platform frame (module docstring)."""
    return [
        {"a": value(a[0], f"planar_3rrr.base[{k - 1}][0]")},
        {"theta": "pi/2", "a": value(a[1], f"planar_3rrr.base[{k - 1}][1]")},
        {"theta": f"{act} - pi/2", "a": proximal},
        {"theta": f"e_{k}", "a": distal},
        {"theta": f"p_{k} + pi/2", "a": f"-{value(b[1], f'planar_3rrr.platform[{k - 1}][1]')}"},
        {"theta": "-pi/2", "a": f"-{value(b[0], f'planar_3rrr.platform[{k - 1}][0]')}"},
    ]


def expand(data: dict) -> dict:
    """The DH-loop problem of a ``model: planar_3rrr`` mapping (the other sections copied)."""
    node = mapping(
        data["planar_3rrr"], "planar_3rrr", ("base", "platform", "proximal", "distal"), ("actuators", "elbows")
    )
    base = _points(node["base"], "planar_3rrr.base")
    plat = _points(node["platform"], "planar_3rrr.platform")
    proximal = value(node["proximal"], "planar_3rrr.proximal")
    distal = value(node["distal"], "planar_3rrr.distal")
    acts = actuator_names(node, "planar_3rrr", DEFAULT_ACTUATORS, "the base crank angles")
    platform = planar_platform_section(data, "planar_3rrr", DOF, "R1_P")

    first = leg_chain(1, base[0], plat[0], proximal, distal, acts[0])
    matrices = {f"R1_{s}": m for s, m in zip(SUFFIXES, first)}
    leg1 = list(matrices)
    joints = ["e_1", "p_1"]
    loops: list = []
    # leg frames: the base joint centre A_k (after R<k>_ay), the platform joint centre B_k
    # (after R<k>_E); walked back, the matrix holding the angle of forward matrix i ends at
    # the origin of forward frame i - 2 (reverse_chain): W<k>_E at A_k, W<k>_P at B_k
    legs = [{"base": {"loop": 1, "after": "R1_ay"}, "platform": {"loop": 1, "after": "R1_E"}}]
    for k in (2, 3):
        back = reverse_chain(leg_chain(k, base[k - 1], plat[k - 1], proximal, distal, acts[k - 1]))
        names = [f"W{k}_x"] + [f"W{k}_{s}" for s in reversed(SUFFIXES)]
        matrices.update(zip(names, back))
        loops.append({"matrices": leg1 + names, "equations": "planar"})
        legs.append({"base": {"loop": k - 1, "after": f"W{k}_E"}, "platform": {"loop": k - 1, "after": f"W{k}_P"}})
        joints += [f"e_{k}", f"p_{k}"]
    out = dh_problem(
        data, "planar_3rrr", joints=joints, actuators=acts, matrices=matrices, loops=loops, platform=platform, legs=legs
    )
    given = data.get("poses")
    poses = given if isinstance(given, list) else []
    if "elbows" not in node and (
        data.get("workspace") is not None or any(isinstance(p, dict) and "point" in p for p in poses)
    ):
        raise ProblemError(
            "planar_3rrr.elbows",
            "platform poses (a workspace) of a 3-RRR need its working mode: give elbows, e.g. [-, -, -] "
            "(each leg's elbow sign picks its crank angle among the two the pose allows)",
        )
    if "elbows" in node:  # read by spec/load.py into Problem.working_mode (a key no file may write itself)
        out[WORKING_MODE_KEY] = [[f"e_{k + 1}", s] for k, s in enumerate(elbow_signs(node["elbows"]))]
    return poses_in_radians(out) if degree_file(data) else out
