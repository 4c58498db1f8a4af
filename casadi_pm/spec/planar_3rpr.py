"""The ``planar_3rpr`` family: a planar 3-RPR parallel manipulator written as DH loops.

A template, not a front end: :func:`expand` turns the ``planar_3rpr`` section (three base
points A_k, three platform points B_k in the platform frame, and the names of the three
leg lengths, the actuators) into the ``joints``, ``actuators``, ``matrices``, ``loops``,
``platform`` and ``legs`` of the DH-loop front end, which builds and solves it like any
other closure.  Leg k is a revolute joint at A_k (passive), a prismatic joint along the
leg (its length rho_k, actuated) and a revolute joint at B_k (passive); every axis is
vertical, the platform moves in the plane z = 0 of the base frame.

Two loops: leg 1 out to the platform, then leg k (k = 2, 3) back to the base.  A planar
loop closes by 3 of its 6 equations (x, y and the rotation about z): each loop is declared
``equations: planar`` (:data:`~casadi_pm.spec.schema.LOOP_EQUATIONS`), 6 equations for the
6 passive joints.  In the DH convention ``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)``
a translation (x, y) in a planar frame is ``{a: x}`` then ``{theta: pi/2, a: y}`` (the
quarter turn undone by the next matrix), and a prismatic joint along the in-plane leg is
``{theta: t, alpha: -pi/2}`` (z turned into the plane) then ``{s: rho, alpha: pi/2}`` (and
back).  The platform frame is the platform's origin with the orientation of its x axis:
``platform.point`` and the poses are written in it, and its rotation about z is the Euler
angle phi of the zyx convention: ``platform.dof`` is ``[X, Y, phi]``.
"""

from __future__ import annotations

from ..errors import ProblemError
from .checks import mapping, show
from .dh_template import actuator_names, dh_problem, planar_platform_section

REQUIRED = ("planar_3rpr",)
DOF = ["X", "Y", "phi"]
DEFAULT_ACTUATORS = ["rho_1", "rho_2", "rho_3"]


def _points(node, path) -> list:
    if not isinstance(node, list) or len(node) != 3:
        raise ProblemError(path, f"expected a list of 3 points [x, y], found {show(node)}")
    out = []
    for k, p in enumerate(node):
        if not isinstance(p, list) or len(p) != 2:
            raise ProblemError(f"{path}[{k}]", f"expected [x, y] (numbers or expressions), found {show(p)}")
        for i, v in enumerate(p):
            if isinstance(v, bool) or not isinstance(v, (int, float, str)):
                raise ProblemError(f"{path}[{k}][{i}]", f"expected a number or an expression, found {show(v)}")
        out.append(tuple(p))
    return out


def _neg(v) -> str:
    """``-(v)`` as expression text (the parser reads and checks it at ``matrices.*``)."""
    return f"-({v})"


def expand(data: dict) -> dict:
    """The DH-loop problem of a ``model: planar_3rpr`` mapping (the other sections copied)."""
    node = mapping(data["planar_3rpr"], "planar_3rpr", ("base", "platform"), ("actuators",))
    base = _points(node["base"], "planar_3rpr.base")
    plat = _points(node["platform"], "planar_3rpr.platform")
    acts = actuator_names(node, "planar_3rpr", DEFAULT_ACTUATORS, "the leg lengths")
    platform = planar_platform_section(data, "planar_3rpr", DOF, "M_1_P")

    (a1x, a1y), (b1x, b1y) = base[0], plat[0]
    matrices = {
        # leg 1, base to platform: A_1, the leg, B_1, back to the platform's origin
        "M_1_ax": {"a": a1x},
        "M_1_ay": {"theta": "pi/2", "a": a1y},
        "M_1_A": {"theta": "theta_A1", "alpha": "-pi/2"},
        "M_1_L": {"s": acts[0], "alpha": "pi/2"},
        "M_1_B": {"theta": "theta_B1 + pi/2", "a": _neg(b1y)},
        "M_1_P": {"theta": "-pi/2", "a": _neg(b1x)},
    }
    loops, legs = [], [{"base": {"loop": 1, "after": "M_1_ay"}, "platform": {"loop": 1, "after": "M_1_L"}}]
    joints = ["theta_A1", "theta_B1"]
    leg1 = list(matrices)
    for k in (2, 3):
        (ax, ay), (bx, by) = base[k - 1], plat[k - 1]
        own = {
            # leg k, platform to base: B_k, the leg, A_k, back to the base frame
            f"M_{k}_bx": {"a": bx},
            f"M_{k}_by": {"theta": "pi/2", "a": by},
            f"M_{k}_B": {"theta": f"theta_B{k}", "alpha": "-pi/2"},
            f"M_{k}_L": {"s": acts[k - 1], "alpha": "pi/2"},
            f"M_{k}_A": {"theta": f"theta_A{k}", "a": _neg(ax)},
            f"M_{k}_ay": {"theta": "pi/2", "a": _neg(ay)},
            f"M_{k}_z": {"theta": "-pi/2"},
        }
        matrices.update(own)
        loops.append({"matrices": leg1 + list(own), "equations": "planar"})
        legs.append({"base": {"loop": k - 1, "after": f"M_{k}_L"}, "platform": {"loop": k - 1, "after": f"M_{k}_by"}})
        joints += [f"theta_B{k}", f"theta_A{k}"]
    return dh_problem(
        data, "planar_3rpr", joints=joints, actuators=acts, matrices=matrices, loops=loops, platform=platform, legs=legs
    )
