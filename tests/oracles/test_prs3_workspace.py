"""A 3-PRS (model: prs3) with platform poses and a workspace: a pose prescribes the height
and the two tilts (platform.dof: Z, psi, theta); the parasitic X, Y, phi and the slider
travels come from model/prs3_ik.py and are checked against tests/prs3_oracle.py: at random
(Z, psi, theta) the oracle's forward kinematics from the sliders gives back the pose (with
the same parasitic motion), its closed-form inverse kinematics the same travels, every
loop closes; a small workspace design solve converges with the oracle's travels at the
final design."""

import math

import casadi as ca
import numpy as np
import pytest
from prs3_oracle import forward_kinematics, geometry, inverse_kinematics, leg_equations

import casadi_pm
from casadi_pm.errors import AssemblyError, ProblemError
from casadi_pm.model import build_model
from casadi_pm.model.frontends import initial_configuration
from casadi_pm.model.rotations import rotation_from_euler


def problem_data(poses=(), workspace=None, **extra):
    data = {
        "name": "prs3_poses",
        "model": "prs3",
        "units": {"length": "mm", "angle": "deg"},
        "design": {
            "base_radius": {"initial": 170, "lower": 110, "upper": 220},
            "rod": {"initial": 150, "lower": 120, "upper": 300},
        },
        "prs3": {"base_radius": "base_radius", "platform_radius": 80, "rod": "rod"},
        "poses": list(poses),
        "objective": {"kind": "precision", "rows": ["Z", "psi", "theta"], "characteristic_length": 80},
    }
    if workspace is not None:
        data["workspace"] = workspace
    data.update(extra)
    return data


def random_poses(n, seed):
    """(Z mm, psi deg, theta deg): Z from 190 to 240 mm, each tilt within +-8 deg."""
    rng = np.random.default_rng(seed)
    return [tuple(float(v) for v in rng.uniform([190, -8, -8], [240, 8, 8])) for _ in range(n)]


def as_pose(z, psi, theta):
    return {"point": [0, 0, z], "euler": [0, psi, theta]}


def test_the_initial_configuration_is_the_oracles_and_closes_every_loop():
    specs = random_poses(10, seed=6)
    problem = casadi_pm.load_problem(problem_data([as_pose(*s) for s in specs]))
    design = problem.design_initial
    model = build_model(problem)
    assert model.task_dof == ("Z", "psi", "theta")
    loops = ca.Function("prs3_loops_check", [model.theta, model.q, model.p], [ca.vertcat(*model.loop_products)])
    geo = geometry(170, 80, 150)
    for (z, psi, theta), pose in zip(specs, problem.poses):
        th, q = initial_configuration(problem, pose.point, rotation_from_euler(pose.euler, "zyx"), design)
        prods = np.asarray(loops(th, q, design))
        assert np.max(np.abs(prods - np.tile(np.eye(4), (prods.shape[0] // 4, 1)))) < 1e-10
        # the oracle from the sliders: the same height and tilts, and the parasitic motion it implies
        full = forward_kinematics(geo, q, [0, 0, z, 0, math.radians(psi), math.radians(theta)])
        assert np.max(np.abs(leg_equations(geo, full, q))) < 1e-10 * 150**2  # the oracle's own tolerance
        assert abs(full[2] - z) < 1e-9 and np.allclose(full[4:], np.radians([psi, theta]), atol=1e-11)
        assert np.allclose(inverse_kinematics(geo, full), q, atol=1e-9)


def test_the_analysis_reports_the_parasitic_motion_the_oracle_finds():
    specs = random_poses(4, seed=12)
    problem = casadi_pm.load_problem(problem_data([as_pose(*s) for s in specs]))
    analysed = casadi_pm.analyze(problem, plots=False, view=False)
    geo = geometry(170, 80, 150)
    for (z, psi, theta), pa in zip(specs, analysed.poses):
        sel = pa.initial.selected
        q = np.array(list(sel.actuators.values()))
        full = forward_kinematics(geo, q, [0, 0, z, 0, math.radians(psi), math.radians(theta)])
        assert np.allclose(sel.platform_point, full[:3], atol=1e-8)  # X, Y parasitic, Z prescribed
        assert np.allclose(sel.orientation, rotation_from_euler(full[3:], "zyx"), atol=1e-10)
        assert np.allclose(casadi_pm.ik(problem, as_pose(z, psi, theta)), q, atol=1e-9)


@pytest.mark.parametrize(
    "pose, path",
    [
        ({"point": [1, 0, 200]}, r"poses\[0\]\.point\[0\]: X is not a task coordinate of the prs3"),
        ({"point": [0, 0, 200], "euler": [3, 0, 0]}, r"poses\[0\]\.euler\[0\]: phi is not"),
    ],
)
def test_a_parasitic_coordinate_is_refused_at_its_key(pose, path):
    with pytest.raises(ProblemError, match=path):
        casadi_pm.load_problem(problem_data([pose]))


def test_a_pose_out_of_reach_names_the_leg():
    problem = casadi_pm.load_problem(problem_data([as_pose(200, 0, 0)]))
    with pytest.raises(AssemblyError, match=r"leg 1's rod \(100\) cannot reach"):
        initial_configuration(problem, (0, 0, 200), np.eye(3), [300, 100])


def test_a_small_workspace_design_converges_with_the_oracles_travels():
    workspace = {
        "grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [200, 230, 2]},
        "orientations": [[0, 0, 0], [0, 6, 0], [0, -3, 5]],
    }
    problem = casadi_pm.load_problem(problem_data(workspace=workspace, solver={"print_level": 0}))
    result = casadi_pm.optimize(problem, plots=False, view=False)
    assert result.solver.success, result.solver.status
    assert result.objective.final < result.objective.initial
    final = result.design.final
    geo = geometry(final["base_radius"], 80, final["rod"])
    for pose, pa in zip(problem.poses, result.poses):
        sel = pa.final.selected
        q = np.array(list(sel.actuators.values()))
        full = forward_kinematics(geo, q, [0, 0, pose.point[2], 0, pose.euler[1], pose.euler[2]])
        assert abs(full[2] - pose.point[2]) < 1e-8 and np.allclose(full[4:], pose.euler[1:], atol=1e-10)
        assert np.allclose(inverse_kinematics(geo, full), q, atol=1e-8)


def test_the_last_iterate_check_leaves_the_parasitic_motion_alone():
    """results/diagnostics.py's re-check of a failed solve's last iterate compares only the
    coordinates a pose prescribes (platform.dof): at a closed configuration of tilted poses
    the parasitic X, Y the mechanism sets (up to 0.34 mm at 8 deg here) is no violation.  A
    new user's infeasible 3-PRS listed 24 such false ones (trial 13)."""
    from types import SimpleNamespace

    from casadi_pm.numeric.analysis import Analyzer
    from casadi_pm.results.diagnostics import last_iterate_violations

    specs = random_poses(4, seed=12)
    problem = casadi_pm.load_problem(problem_data([as_pose(*s) for s in specs]))
    analysed = casadi_pm.analyze(problem, plots=False, view=False)
    model = build_model(problem)
    thetas = [np.array([pa.initial.selected.joints[n] for n in model.unknown_names]) for pa in analysed.poses]
    qs = [np.array(list(pa.initial.selected.actuators.values())) for pa in analysed.poses]
    drift = max(max(abs(pa.initial.selected.platform_point[i]) for i in (0, 1)) for pa in analysed.poses)
    assert drift > 1e-3  # the poses do move the platform sideways: the check has something to leave alone
    sol = SimpleNamespace(design=np.asarray(problem.design_initial, float), thetas=thetas, qs=qs)
    found = last_iterate_violations(problem, Analyzer(problem).kin, sol)
    assert [v for v in found if v.kind == "pose"] == [], found
