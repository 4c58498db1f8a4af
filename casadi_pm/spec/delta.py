"""The ``delta`` family: a rotary Delta robot written as DH loops.

A template, not a front end: :func:`expand` turns the ``delta`` section into the ``joints``,
``actuators``, ``matrices``, ``loops``, ``platform`` and ``legs`` of the DH-loop front end.
Arm k (k = 1, 2, 3) sits at the angle gamma_k about the base's z axis (default 0, 120, 240
deg).  Its motor at B_k = base_radius (cos gamma_k, sin gamma_k, 0) turns the crank
(length ``crank``, the actuated angle q_k, zero horizontal and outwards, positive
downwards) about the tangent a_k = (-sin gamma_k, cos gamma_k, 0).  At the elbow E_k the
parallelogram hangs: its upper bar (length ``rod_spacing``, along a_k, centred on E_k) is
hinged to the crank about a_k; its two rods (length ``rod``) join it to the lower bar,
centred on the platform point P_k = t + platform_radius (cos gamma_k, sin gamma_k, 0),
which is hinged to the platform about a_k.  Each arm is R-R-Pa-R: the platform only
translates, and |E_k - P_k| = rod (the parallelogram keeps the rods parallel to E_k P_k).

Loops: each parallelogram is a planar four-bar loop (its four hinges about the normal of
its plane; declared ``equations: planar``, 3 equations for its 4 hinges); arm 1 out to the
platform and arm k (k = 2, 3) back to the base close two loops of 6 equations whose rotation rows are
redundant where the parallelograms are closed (:data:`ARM_LOOP_EQUATIONS`): 18 equations
for the 18 passive joints.  (At random joint values, where the rank check draws, the
parallelograms are open and all 21 rows are independent: this redundancy must be declared.)
``platform.dof`` is ``[X, Y, Z]``.  ``constraints.joint_cones`` and ``leg_clearance`` are
refused (:data:`BODY_CHECKS`): the arms' legs are motor-to-platform lines, not bodies.

DH conventions as in :mod:`.planar_3rpr`: ``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)``;
``{theta: g, a: r, alpha: -pi/2}`` from the base centre reaches the motor with z along a_k.
"""

from __future__ import annotations

from ..errors import ProblemError
from .checks import mapping, show
from .dh_template import actuator_names, dh_problem, platform_section

REQUIRED = ("delta",)
DOF = ["X", "Y", "Z"]
DEFAULT_ACTUATORS = ["q_1", "q_2", "q_3"]
DEFAULT_ANGLES = ["0", "2*pi/3", "4*pi/3"]
# Arm 1 + arm k close 6 equations each, but on the parallelograms' closed loops arm k's end
# only turns about a_k: the rotation rows of both loops hold 3 independent equations (the
# platform's three small rotations phi_1 a_1 - phi_2 a_2 = 0, phi_1 a_1 - phi_3 a_3 = 0,
# both in the xy-plane), and the rotation about z is implied.  Declared: every translation,
# g_x and g_y of arm 1 + arm 2 (phi_1, phi_2), g_x of arm 1 + arm 3 (phi_3: its coefficient
# -sin gamma_3, 0.87 at the default 240 deg).  The rank check confirms 18 independent rows.
ARM_LOOP_EQUATIONS = {2: ["t_x", "t_y", "t_z", "g_x", "g_y"], 3: ["t_x", "t_y", "t_z", "g_x"]}
LENGTHS = ("base_radius", "platform_radius", "crank", "rod", "rod_spacing")


def _value(v, path):
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ProblemError(path, f"expected a number or an expression, found {show(v)}")
    return f"({v})"


# What the body checks would measure on a Delta: its ``legs`` (the view's and the exports'
# arms) run from the motor to the platform hinge, a line through no body, and its passive
# joints are hinges: a cone about that line (a new user's 40 deg cone read 173 deg where the
# real rod was at 38 deg) or a clearance between such lines would be a wrong number.
BODY_CHECKS = {
    "joint_cones": "the joint cones would be measured on the motor-to-platform line of each arm, "
    "which is no body (the rods hang from the elbows), and the Delta's passive joints are hinges",
    "leg_clearance": "the clearance would be measured between the motor-to-platform lines of the arms, "
    "which are no bodies (the cranks and the parallelograms' rods are)",
}


def _refuse_body_checks(data: dict) -> None:
    cons = data.get("constraints")
    for key, why in BODY_CHECKS.items():
        if isinstance(cons, dict) and cons.get(key) is not None:
            raise ProblemError(f"constraints.{key}", f"not available for model: delta: {why}")


def expand(data: dict) -> dict:
    """The DH-loop problem of a ``model: delta`` mapping (the other sections copied)."""
    node = mapping(data["delta"], "delta", LENGTHS, ("arm_angles", "actuators"))
    _refuse_body_checks(data)
    v = {k: _value(node[k], f"delta.{k}") for k in LENGTHS}
    angles = node.get("arm_angles", DEFAULT_ANGLES)
    if not isinstance(angles, list) or len(angles) != 3:
        raise ProblemError("delta.arm_angles", f"expected 3 angles (rad), found {show(angles)}")
    g = [_value(a, f"delta.arm_angles[{i}]") for i, a in enumerate(angles)]
    acts = actuator_names(node, "delta", DEFAULT_ACTUATORS, "the crank angles")
    platform = platform_section(data, "delta")
    platform.setdefault("dof", DOF)
    half = f"{v['rod_spacing']}/2"

    matrices, joints, loops, legs = {}, [], [], []

    def parallelogram(k, first, down):
        """The four-bar loop of arm k from the frame before ``first`` (a rod's end, x along
        the bar): the rod (``first``), the other bar, the other rod, back along the bar."""
        matrices[f"Q{k}_2"] = {"theta": f"{'pa2' if down else 'pa1'}_{k} + pi/2", "a": f"-{v['rod_spacing']}"}
        matrices[f"Q{k}_3"] = {"theta": f"pa3_{k}", "a": v["rod"]}
        matrices[f"Q{k}_4"] = {"theta": f"pa4_{k}", "a": v["rod_spacing"]}
        loops.append({"matrices": [first, f"Q{k}_2", f"Q{k}_3", f"Q{k}_4"], "equations": "planar"})

    # arm 1, base to platform: motor, crank, elbow hinge, half the upper bar, a rod, half
    # the lower bar, back to a_1, platform hinge and the platform's centre, the platform frame
    matrices.update(
        {
            "D1_B": {"theta": g[0], "a": v["base_radius"], "alpha": "-pi/2"},
            "D1_C": {"theta": acts[0], "a": v["crank"]},
            "D1_H": {"theta": "theta_e_1", "alpha": "pi/2"},
            "D1_U": {"theta": "pi/2", "a": half},
            "D1_R": {"theta": "pa1_1 - pi/2", "a": v["rod"]},
            "D1_L": {"theta": "pa2_1 + pi/2", "a": f"-{half}"},
            "D1_T": {"theta": "-pi/2", "alpha": "-pi/2"},
            "D1_P": {"theta": "theta_p_1", "a": f"-{v['platform_radius']}", "alpha": "pi/2"},
            "D1_O": {"theta": f"-{g[0]}"},
        }
    )
    arm1 = list(matrices)
    parallelogram(1, "D1_R", down=True)
    legs.append({"base": {"loop": 4, "after": "D1_B"}, "platform": {"loop": 4, "after": "D1_L"}})
    for k in (2, 3):
        # arm k, platform to base: the platform point, platform hinge, half the lower bar, a
        # rod, half the upper bar, back to a_k, elbow hinge along the crank, the motor, the base
        own = {
            f"E{k}_O": {"theta": g[k - 1], "a": v["platform_radius"], "alpha": "-pi/2"},
            f"E{k}_P": {"theta": f"theta_p_{k}", "alpha": "pi/2"},
            f"E{k}_U": {"theta": "pi/2", "a": half},
            f"E{k}_R": {"theta": f"pa2_{k} - pi/2", "a": v["rod"]},
            f"E{k}_L": {"theta": f"pa1_{k} + pi/2", "a": f"-{half}"},
            f"E{k}_T": {"theta": "-pi/2", "alpha": "-pi/2"},
            f"E{k}_H": {"theta": f"theta_e_{k}", "a": f"-{v['crank']}"},
            f"E{k}_C": {"theta": f"-{acts[k - 1]}", "alpha": "pi/2"},
            f"E{k}_B": {"a": f"-{v['base_radius']}"},
            f"E{k}_Z": {"theta": f"-{g[k - 1]}"},
        }
        matrices.update(own)
        parallelogram(k, f"E{k}_R", down=False)
        loops.append({"matrices": arm1 + list(own), "equations": ARM_LOOP_EQUATIONS[k]})
    for k in (1, 2, 3):
        joints += [f"theta_e_{k}", f"theta_p_{k}", f"pa1_{k}", f"pa2_{k}", f"pa3_{k}", f"pa4_{k}"]
    # loops: the three parallelograms (1..3), then arm 1 + arm 2 (4) and arm 1 + arm 3 (5)
    loops = loops[:1] + loops[1::2] + loops[2::2]
    for k in (2, 3):
        n = 2 + k  # loop number of arm 1 + arm k
        legs.append({"base": {"loop": n, "after": f"E{k}_C"}, "platform": {"loop": n, "after": f"E{k}_O"}})
    platform["frame"] = {"loop": 4, "after": "D1_O"}
    return dh_problem(
        data, "delta", joints=joints, actuators=acts, matrices=matrices, loops=loops, platform=platform, legs=legs
    )
