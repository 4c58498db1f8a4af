"""A planar 3-RRR (model: planar_3rrr) with platform poses and a workspace: a pose
prescribes X, Y and phi (platform.dof), the crank angles come from the closed form
(model/planar_3rrr_ik.py: each elbow where two circles meet, on the working mode's branch)
and are checked against tests/planar_3rrr_oracle.py: at random poses they are the
oracle's inverse kinematics on its branch 0 (the elbow left of A_k -> B_k), every loop
closes, the oracle's direct kinematics has the pose among its real solutions, and a small
workspace design solve converges with the oracle's crank angles at the final design."""

import math

import casadi as ca
import numpy as np
import pytest
from planar_3rrr_oracle import direct_kinematics, inverse_kinematics

import casadi_pm
from casadi_pm.errors import AssemblyError, ProblemError
from casadi_pm.model import build_model
from casadi_pm.model.frontends import initial_configuration
from casadi_pm.model.planar_3rrr_ik import RRRGeometry
from casadi_pm.model.rotations import rotation_from_euler

ANGLES = (math.pi / 2, 7 * math.pi / 6, 11 * math.pi / 6)
BASE = [[250 * math.cos(a), 250 * math.sin(a)] for a in ANGLES]  # mm, problems/planar_3rrr.yaml
PLATFORM = [[60 * math.cos(a), 60 * math.sin(a)] for a in ANGLES]
WORKING_MODE = (0, 0, 0)  # the oracle's branch of every leg: the elbow left of A_k -> B_k


def problem_data(poses=(), workspace=None, **extra):
    data = {
        "name": "rrr_poses",
        "model": "planar_3rrr",
        "units": {"length": "mm", "angle": "deg"},
        "design": {
            "proximal": {"initial": 170, "lower": 120, "upper": 260},
            "distal": {"initial": 150, "lower": 120, "upper": 260},
        },
        "planar_3rrr": {
            "base": [[f"250*cos({a})", f"250*sin({a})"] for a in ("pi/2", "7*pi/6", "11*pi/6")],
            "platform": [[f"60*cos({a})", f"60*sin({a})"] for a in ("pi/2", "7*pi/6", "11*pi/6")],
            "proximal": "proximal",
            "distal": "distal",
            "elbows": ["-", "-", "-"],  # the working mode, named (required with platform poses): left of A_k -> B_k
        },
        "poses": list(poses),
        "objective": {"kind": "precision", "rows": ["X", "Y", "phi"], "characteristic_length": 60},
    }
    if workspace is not None:
        data["workspace"] = workspace
    data.update(extra)
    return data


def random_poses(n, seed):
    """(x, y in mm, phi in deg) within +-25 mm and +-10 deg of the centre."""
    rng = np.random.default_rng(seed)
    return [tuple(float(v) for v in rng.uniform([-25, -25, -10], [25, 25, 10])) for _ in range(n)]


def wrapped(a):
    return np.angle(np.exp(1j * np.asarray(a, float)))


def test_the_initial_configuration_is_the_oracles_inverse_kinematics_and_closes_every_loop():
    poses = random_poses(12, seed=2)
    problem = casadi_pm.load_problem(problem_data([{"point": [x, y, 0], "euler": [phi, 0, 0]} for x, y, phi in poses]))
    design = problem.design_initial
    model = build_model(problem)
    loops = ca.Function("rrr_loops_check", [model.theta, model.q, model.p], [ca.vertcat(*model.loop_products)])
    for (x, y, phi), pose in zip(poses, problem.poses):
        theta, q = initial_configuration(problem, pose.point, rotation_from_euler(pose.euler, "zyx"), design)
        expected = inverse_kinematics(BASE, PLATFORM, 170, 150, (x, y, math.radians(phi)), WORKING_MODE)
        assert np.max(np.abs(wrapped(q - expected))) < 1e-10
        prods = np.asarray(loops(theta, q, design))
        assert np.max(np.abs(prods - np.tile(np.eye(4), (prods.shape[0] // 4, 1)))) < 1e-10
        real = direct_kinematics(BASE, PLATFORM, 170, 150, q)
        assert min(np.max(np.abs(np.array(s) - (x, y, math.radians(phi)))) for s in real) < 1e-6


def test_the_analysis_reaches_each_pose_with_the_oracles_crank_angles():
    poses = random_poses(5, seed=8)
    problem = casadi_pm.load_problem(problem_data([{"point": [x, y, 0], "euler": [phi, 0, 0]} for x, y, phi in poses]))
    analysed = casadi_pm.analyze(problem, plots=False, view=False)
    for (x, y, phi), pa in zip(poses, analysed.poses):
        sel = pa.initial.selected
        q = np.array(list(sel.actuators.values()))
        expected = inverse_kinematics(BASE, PLATFORM, 170, 150, (x, y, math.radians(phi)), WORKING_MODE)
        assert np.max(np.abs(wrapped(q - expected))) < 1e-9
        assert np.allclose(sel.platform_point[:2], [x, y], atol=1e-9)  # in the file's mm


def test_the_other_branch_is_the_oracles_other_elbow():
    problem = casadi_pm.load_problem(problem_data([{"point": [20, 10, 0]}]))
    _, q = RRRGeometry(problem, problem.design_initial).configuration(
        problem.poses[0].point, np.eye(3), elbows=(-1, -1, -1)
    )
    expected = inverse_kinematics(BASE, PLATFORM, 170, 150, (20, 10, 0), (1, 1, 1))
    assert np.max(np.abs(wrapped(q - expected))) < 1e-10


def test_a_pose_out_of_reach_names_the_leg():
    problem = casadi_pm.load_problem(problem_data([{"point": [0, 200, 0]}]))
    with pytest.raises(AssemblyError, match=r"leg 1's links \(170, 150\) cannot reach"):
        initial_configuration(problem, (0, 200, 0), np.eye(3), problem.design_initial)


def test_a_tilt_is_refused_at_its_key():
    with pytest.raises(ProblemError, match=r"poses\[0\]\.euler\[2\]: theta is not a task coordinate"):
        casadi_pm.load_problem(problem_data([{"point": [0, 0, 0], "euler": [0, 0, 5]}]))


def test_a_small_workspace_design_converges_with_the_oracles_crank_angles():
    workspace = {"grid": {"x": [-15, 15, 2], "y": [-15, 15, 2], "z": [0, 0, 1]}, "orientations": [[0, 0, 0], [6, 0, 0]]}
    problem = casadi_pm.load_problem(problem_data(workspace=workspace, solver={"print_level": 0}))
    result = casadi_pm.optimize(problem, plots=False, view=False)
    assert result.solver.success, result.solver.status
    assert result.objective.final < result.objective.initial
    final = result.design.final
    for pose, pa in zip(problem.poses, result.poses):
        q = np.array(list(pa.final.selected.actuators.values()))
        x, y = pose.point[:2]  # mm, as the file writes them
        expected = inverse_kinematics(
            BASE, PLATFORM, final["proximal"], final["distal"], (x, y, pose.euler[0]), WORKING_MODE
        )
        assert np.max(np.abs(wrapped(q - expected))) < 1e-8
