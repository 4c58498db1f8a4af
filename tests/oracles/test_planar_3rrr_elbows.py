"""The planar 3-RRR's working mode (planar_3rrr.elbows: each leg's elbow sign, the sign of
crank x distal link) against the circle intersections of tests/planar_3rrr_oracle.py: over a
workspace of platform poses the crank angles are the oracle's on the named branches and the
elbows have the named signs at every pose, before and after a design solve; at crank-angle
poses the first mode is chosen in the named working mode, and a working mode no assembly
mode has is refused with the signs found."""

import math

import numpy as np
import pytest
from planar_3rrr_oracle import direct_kinematics, elbows, inverse_kinematics, platform_points

import casadi_pm
from casadi_pm.errors import AssemblyError, ProblemError

ANGLES = np.radians([90, 210, 330])
BASE = 250 * np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])
PLAT = 60 * np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])
L1, L2 = 170.0, 150.0
BRANCH = {"-": 0, "+": 1}  # the oracle's branch 0 is left of A_k -> B_k: crank x distal < 0


def section(signs=None):
    out = {
        "base": BASE.tolist(),
        "platform": PLAT.tolist(),
        "proximal": "proximal",
        "distal": "distal",
    }
    if signs is not None:
        out["elbows"] = list(signs)
    return out


def problem_data(signs, poses=None, workspace=None, **extra):
    data = {
        "name": "rrr_modes",
        "model": "planar_3rrr",
        "units": {"length": "mm", "angle": "deg"},
        "design": {
            "proximal": {"initial": L1, "lower": 120, "upper": 260},
            "distal": {"initial": L2, "lower": 120, "upper": 260},
        },
        "planar_3rrr": section(signs),
        "poses": poses or [],
        "objective": {"kind": "precision", "rows": ["X", "Y", "phi"], "characteristic_length": 60},
        "assembly": {"seed": 1, "starts": 100},
    }
    if workspace is not None:
        data["workspace"] = workspace
    data.update(extra)
    return data


def oracle_signs(q, x, l1=L1):
    """sign(crank x distal link) per leg, from the oracle's elbows and platform points."""
    c, b = elbows(BASE, l1, q), platform_points(PLAT, x)
    crank, distal = c - BASE, b - c
    return [int(np.sign(crank[k, 0] * distal[k, 1] - crank[k, 1] * distal[k, 0])) for k in range(3)]


def pose_of(mode):
    return np.array([mode.platform_point[0], mode.platform_point[1], mode.euler.phi])


WORKSPACE = {"grid": {"x": [-10, 10, 2], "y": [-10, 10, 2], "z": [0, 0, 1]}, "orientations": [[0, 0, 0], [6, 0, 0]]}


@pytest.mark.parametrize("signs", [("-", "-", "-"), ("+", "-", "+")])
def test_a_workspace_is_solved_on_the_named_branches(signs):
    problem = casadi_pm.load_problem(problem_data(signs, workspace=WORKSPACE))
    result = casadi_pm.analyze(problem, plots=False, view=False)
    want = [1 if s == "+" else -1 for s in signs]
    for pose, rec in zip(problem.poses, result.poses):
        x = np.array([pose.point[0], pose.point[1], pose.euler[0]])
        mode = rec.initial.selected
        q = np.array(list(mode.actuators.values()))
        expected = inverse_kinematics(BASE, PLAT, L1, L2, x, [BRANCH[s] for s in signs])
        assert np.max(np.abs(np.angle(np.exp(1j * (q - expected))))) < 1e-9
        assert np.allclose(pose_of(mode), x, atol=1e-9)
        assert oracle_signs(q, x) == want


def test_a_design_solve_keeps_the_working_mode():
    """A design solve over the workspace converges; at the final design every pose's crank
    angles are the oracle's on the named branches, and the elbows keep their signs."""
    signs = ("+", "-", "+")
    problem = casadi_pm.load_problem(problem_data(signs, workspace=WORKSPACE, solver={"print_level": 0}))
    result = casadi_pm.optimize(problem, plots=False, view=False)
    assert result.solver.success, result.solver.status
    l1, l2 = result.design.final["proximal"], result.design.final["distal"]
    assert result.objective.final < result.objective.initial
    for pose, rec in zip(problem.poses, result.poses):
        x = np.array([pose.point[0], pose.point[1], pose.euler[0]])
        q = np.array(list(rec.final.selected.actuators.values()))
        expected = inverse_kinematics(BASE, PLAT, l1, l2, x, [BRANCH[s] for s in signs])
        assert np.max(np.abs(np.angle(np.exp(1j * (q - expected))))) < 1e-8
        assert oracle_signs(q, x, l1) == [1, -1, 1]


def test_crank_angle_poses_start_in_the_named_working_mode_or_say_none_has_it():
    """At crank angles from the oracle's branches (+, -, +) at the symmetric pose: every real
    pose of the oracle's polynomial there, with its signs; the analysis picks a mode of the
    named signs (the oracle's pose among them), and refuses a sign pattern none of them has."""
    x0 = np.array([0.0, 0.0, 0.0])
    q = inverse_kinematics(BASE, PLAT, L1, L2, x0, [1, 0, 1])
    roots = direct_kinematics(BASE, PLAT, L1, L2, q)
    found = {tuple(oracle_signs(q, r)) for r in roots}
    assert (1, -1, 1) in found
    poses = [{"q": [math.degrees(v) for v in q]}]
    result = casadi_pm.analyze(casadi_pm.load_problem(problem_data(("+", "-", "+"), poses)), plots=False, view=False)
    sel = result.poses[0].initial.selected
    assert oracle_signs(q, pose_of(sel)) == [1, -1, 1]
    absent = next(s for s in ((-1, -1, -1), (1, 1, 1), (-1, 1, -1), (1, -1, -1)) if s not in found)
    text = ["+" if v > 0 else "-" for v in absent]
    with pytest.raises(AssemblyError, match=r"no assembly mode at q = .* has the elbow signs"):
        casadi_pm.analyze(casadi_pm.load_problem(problem_data(text, poses)), plots=False, view=False)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"planar_3rrr": section(["+", "-"])}, "planar_3rrr.elbows: expected three elbow signs"),
        ({"planar_3rrr": section(["+", "x", "-"])}, "planar_3rrr.elbows: expected three elbow signs"),
        ({"planar_3rrr": section()}, "planar_3rrr.elbows: platform poses (a workspace) of a 3-RRR need"),
    ],
)
def test_bad_elbows_name_the_key(edit, message):
    data = problem_data(("-", "-", "-"), workspace=WORKSPACE)
    data.update(edit)
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert str(err.value).startswith(message)
