"""A planar 3-RPR (model: planar_3rpr) with platform poses and a workspace: a pose
prescribes X, Y and phi (platform.dof), the leg lengths come from the closed form
(model/planar_3rpr_ik.py) and are checked against tests/planar_3rpr_oracle.py: ALIAS's two
real assembly modes give back its squared leg lengths 50, 26, 25; at random poses the
lengths are the oracle's |A_k B_k| and the oracle's degree-6 direct kinematics has the pose
among its real solutions; every loop closes; a small workspace design solve converges with
the oracle's leg lengths at the final design."""

import casadi as ca
import numpy as np
import pytest
from planar_3rpr_oracle import ALIAS_SOLUTIONS, BASE, PLATFORM, SQUARED_LENGTHS, numpy_direct_kinematics, numpy_legs

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model import build_model
from casadi_pm.model.frontends import initial_configuration
from casadi_pm.model.rotations import rotation_from_euler

SHIPPED_LAYOUT = {  # problems/planar_3rpr.yaml's points, with its design variables
    "base": [
        ["base_radius*cos(pi/2)", "base_radius*sin(pi/2)"],
        ["base_radius*cos(pi/2 + 2*pi/3)", "base_radius*sin(pi/2 + 2*pi/3)"],
        ["base_radius*cos(pi/2 + 4*pi/3)", "base_radius*sin(pi/2 + 4*pi/3)"],
    ],
    "platform": [
        ["platform_radius*cos(pi/2 + 0.5)", "platform_radius*sin(pi/2 + 0.5)"],
        ["platform_radius*cos(pi/2 + 2*pi/3 + 0.5)", "platform_radius*sin(pi/2 + 2*pi/3 + 0.5)"],
        ["platform_radius*cos(pi/2 + 4*pi/3 + 0.5)", "platform_radius*sin(pi/2 + 4*pi/3 + 0.5)"],
    ],
}


def alias_problem(poses):
    data = {"name": "rpr_poses", "model": "planar_3rpr", "planar_3rpr": {"base": BASE, "platform": PLATFORM}}
    data["poses"] = [{"point": [x, y, 0], "euler": [phi, 0, 0]} for x, y, phi in poses]
    return casadi_pm.load_problem(data)


def shipped_points(base_radius, platform_radius):
    angles = np.pi / 2 + np.array([0, 2 * np.pi / 3, 4 * np.pi / 3])
    base = base_radius * np.column_stack([np.cos(angles), np.sin(angles)])
    plat = platform_radius * np.column_stack([np.cos(angles + 0.5), np.sin(angles + 0.5)])
    return base, plat


def loops_closed(problem, theta, q):
    model = build_model(problem)
    fn = ca.Function("rpr_loops_check", [model.theta, model.q, model.p], [ca.vertcat(*model.loop_products)])
    prods = np.asarray(fn(theta, q, problem.design_initial))
    return float(np.max(np.abs(prods - np.tile(np.eye(4), (prods.shape[0] // 4, 1)))))


def test_alias_two_assembly_modes_give_back_its_leg_lengths():
    problem = alias_problem(ALIAS_SOLUTIONS)
    analysed = casadi_pm.analyze(problem, plots=False, view=False)
    for pose, pa in zip(problem.poses, analysed.poses):
        rho = np.array(list(pa.initial.selected.actuators.values()))
        # ALIAS prints its second mode to 10 digits: the lengths agree to that
        assert np.allclose(rho**2, SQUARED_LENGTHS, atol=1e-6)
        theta, q = initial_configuration(problem, pose.point, rotation_from_euler(pose.euler, "zyx"), [])
        assert np.allclose(q, rho, atol=1e-12) and loops_closed(problem, theta, q) < 1e-12


def test_random_poses_the_oracles_lengths_and_direct_kinematics():
    rng = np.random.default_rng(4)
    poses = [tuple(rng.uniform([3, 4, -0.5], [6, 7, 0.5])) for _ in range(10)]
    problem = alias_problem(poses)
    for (x, y, phi), pose in zip(poses, problem.poses):
        theta, q = initial_configuration(problem, pose.point, rotation_from_euler(pose.euler, "zyx"), [])
        legs = numpy_legs(x, y, phi)
        assert np.allclose(q, np.linalg.norm(legs, axis=1), atol=1e-12)
        assert loops_closed(problem, theta, q) < 1e-12
        real = numpy_direct_kinematics(np.sum(legs**2, axis=1))[1]
        assert min(np.max(np.abs(np.array(s) - (x, y, phi))) for s in real) < 1e-7
        assert np.allclose(casadi_pm.ik(problem, {"point": [x, y, 0], "euler": [phi, 0, 0]}), q, atol=1e-10)


@pytest.mark.parametrize(
    "extra, path",
    [
        ({"poses": [{"point": [5, 5, 0.1]}]}, r"poses\[0\]\.point\[2\]: Z is not a task coordinate"),
        ({"poses": [{"point": [5, 5, 0], "euler": [0, 0.1, 0]}]}, r"poses\[0\]\.euler\[1\]: psi is not"),
        ({"workspace": {"grid": {"x": [4, 5, 2], "y": [4, 5, 2], "z": [0, 1, 2]}}}, r"workspace\.grid\.z"),
    ],
)
def test_a_coordinate_off_the_plane_is_refused_at_its_key(extra, path):
    data = {"name": "rpr", "model": "planar_3rpr", "planar_3rpr": {"base": BASE, "platform": PLATFORM}, "poses": []}
    data.update(extra)
    with pytest.raises(ProblemError, match=path):
        casadi_pm.load_problem(data)


def test_a_small_workspace_design_converges_with_the_oracles_leg_lengths():
    data = {
        "name": "rpr_workspace",
        "model": "planar_3rpr",
        "design": {
            "base_radius": {"initial": 10.0, "lower": 8.0, "upper": 12.0},
            "platform_radius": {"initial": 3.0, "lower": 1.5, "upper": 4.8},
        },
        "planar_3rpr": SHIPPED_LAYOUT,
        "poses": [],
        "workspace": {
            "grid": {"x": [-1, 1, 2], "y": [-1, 1, 2], "z": [0, 0, 1]},
            "orientations": [[0, 0, 0], [0.2, 0, 0]],
        },
        "objective": {"kind": "precision", "rows": ["X", "Y", "phi"], "characteristic_length": 3.0},
        "solver": {"print_level": 0},
    }
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.optimize(problem, plots=False, view=False)
    assert result.solver.success, result.solver.status
    assert result.objective.final < result.objective.initial
    base, plat = shipped_points(result.design.final["base_radius"], result.design.final["platform_radius"])
    for pose, pa in zip(problem.poses, result.poses):
        rho = np.array(list(pa.final.selected.actuators.values()))
        legs = numpy_legs(pose.point[0], pose.point[1], pose.euler[0], base, plat)
        assert np.allclose(rho, np.linalg.norm(legs, axis=1), atol=1e-8)
