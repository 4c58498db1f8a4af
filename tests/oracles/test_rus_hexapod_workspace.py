"""A 6-RUS (model: rus_hexapod) with a workspace of platform poses: the closed-form initial
configuration (model/rus_ik.py) against the crank-rod geometry in plain NumPy
(tests/rus_hexapod_oracle.py): at random poses its crank angles are the oracle's root of
the home configuration's branch (atan2(b, a) - acos(c / |(a, b)|)), its passive joints close
every DH loop, inverse kinematics reaches the pose from it, and a small workspace design
solve converges with the final design's crank angles again the oracle's."""

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from rus_hexapod_oracle import euler_zyx, geometry, ik, residual

import casadi_pm
from casadi_pm.errors import AssemblyError, ProblemError
from casadi_pm.model import build_model
from casadi_pm.model.frontends import initial_configuration
from casadi_pm.model.rus_ik import RUSGeometry, elbow_signs
from casadi_pm.numeric.analysis import Analyzer

SECTION = {  # mm and deg, the shipped problem's layout with the cranks turned out by 10 deg
    "base_radius": "base_radius",
    "platform_radius": 100.0,
    "crank": 40.0,
    "rod": "rod",
    "base_half_angle": 12.0,
    "platform_half_angle": 35.0,
    "crank_beta": 10.0,
}
DESIGN = {"base_radius": 150.0, "rod": 200.0}


def problem_data(poses=(), workspace=None, **extra):
    data = {
        "name": "rus_workspace",
        "model": "rus_hexapod",
        "units": {"length": "mm", "angle": "deg"},
        "design": {
            "base_radius": {"initial": DESIGN["base_radius"], "lower": 120, "upper": 200},
            "rod": {"initial": DESIGN["rod"], "lower": 150, "upper": 260},
        },
        "rus_hexapod": dict(SECTION),
        "poses": list(poses),
        "objective": {"kind": "precision", "rows": ["X", "Y", "Z"]},
    }
    if workspace is not None:
        data["workspace"] = workspace
    data.update(extra)
    return data


def oracle_geometry(base_radius=150.0, rod=200.0):
    return geometry(base_radius, 100.0, 40.0, rod, math.radians(12), math.radians(35), math.radians(10))


def random_poses(n, seed):
    """n poses inside x, y in +-15 mm, z in 180..205 mm, each angle within +-6 deg."""
    rng = np.random.default_rng(seed)
    return [
        {"point": [float(v) for v in rng.uniform([-15, -15, 180], [15, 15, 205])], "euler": list(rng.uniform(-6, 6, 3))}
        for _ in range(n)
    ]


def closure_function(model):
    return ca.Function("rus_closure_check", [model.theta, model.q, model.p], [model.closure])


def test_the_initial_configuration_is_the_oracles_inverse_kinematics_and_closes_every_loop():
    poses = random_poses(12, seed=7)
    problem = casadi_pm.load_problem(problem_data(poses))
    design = problem.design_initial
    model = build_model(problem)
    closure = closure_function(model)
    geo = oracle_geometry()
    for pose, spec in zip(problem.poses, poses):
        rot = euler_zyx(*np.radians(spec["euler"]))
        assert np.allclose(pose.euler, np.radians(spec["euler"]), atol=1e-15)  # degrees read as degrees
        theta, q = initial_configuration(problem, pose.point, rot, design)
        roots = ik(geo, pose.point, rot)
        assert np.all(np.isfinite(roots))
        home_branch = np.angle(np.exp(1j * roots[:, 0]))  # atan2(b, a) - acos(...), wrapped
        assert np.max(np.abs(q - home_branch)) < 1e-10
        assert np.max(np.abs(residual(geo, q, pose.point, rot))) < 1e-9  # the rods close
        assert np.max(np.abs(np.asarray(closure(theta, q, design)))) < 1e-9  # and so do the five DH loops


def test_inverse_kinematics_reaches_each_pose_with_the_oracles_crank_angles():
    """casadi_pm.ik (Newton on closure and pose from the closed form) and the analysis of a
    workspace: the oracle's crank angles, the pose reached, the home branch's elbow signs."""
    poses = random_poses(6, seed=11)
    problem = casadi_pm.load_problem(problem_data(poses))
    geo = oracle_geometry()
    analysed = casadi_pm.analyze(problem, plots=False, view=False)
    for k, (spec, pa) in enumerate(zip(poses, analysed.poses)):
        rot = euler_zyx(*np.radians(spec["euler"]))
        expected = np.angle(np.exp(1j * ik(geo, spec["point"], rot)[:, 0]))
        q_ik = casadi_pm.ik(problem, spec)
        sel = pa.initial.selected
        assert np.allclose(q_ik, expected, atol=1e-10)
        assert np.allclose(list(sel.actuators.values()), expected, atol=1e-10)
        assert np.allclose(sel.platform_point, spec["point"], atol=1e-9)
        assert np.allclose(sel.orientation, rot, atol=1e-10)
        signs = elbow_signs(RUSGeometry(problem, problem.design_initial), expected, sel.joint_centres.platform)
        assert np.all(signs == 1), (k, signs)


def test_the_other_branch_is_the_other_root():
    """elbows -1: atan2(b, a) + acos(...), the oracle's second root (the crank folded under its rod)."""
    problem = casadi_pm.load_problem(problem_data(random_poses(1, seed=3)))
    pose = problem.poses[0]
    rot = euler_zyx(*pose.euler)
    _, q = RUSGeometry(problem, problem.design_initial).configuration(pose.point, rot, elbows=(-1,) * 6)
    assert np.allclose(q, np.angle(np.exp(1j * ik(oracle_geometry(), pose.point, rot)[:, 1])), atol=1e-10)


def test_a_pose_out_of_reach_names_the_leg():
    problem = casadi_pm.load_problem(problem_data([{"point": [0, 0, 400], "euler": [0, 0, 0]}]))
    with pytest.raises(AssemblyError, match=r"leg 1's rod \(200\) cannot reach"):
        initial_configuration(problem, (0, 0, 400), np.eye(3), problem.design_initial)


def test_a_small_workspace_design_converges_with_the_oracles_crank_angles():
    """A 2 x 2 x 2 grid times two orientations: the design NLP converges; at the final design
    every pose's crank angles are the oracle's home-branch inverse kinematics."""
    workspace = {
        "grid": {"x": [-10, 10, 2], "y": [-10, 10, 2], "z": [185, 200, 2]},
        "orientations": [[0, 0, 0], [5, 3, -3]],
    }
    problem = casadi_pm.load_problem(problem_data(workspace=workspace, solver={"print_level": 0}))
    result = casadi_pm.optimize(problem, plots=False, view=False)
    assert result.solver.success, result.solver.status
    final = result.design.final
    geo = oracle_geometry(final["base_radius"], final["rod"])
    assert result.objective.final < result.objective.initial
    for pose, pa in zip(problem.poses, result.poses):
        rot = euler_zyx(*pose.euler)
        expected = np.angle(np.exp(1j * ik(geo, pose.point, rot)[:, 0]))
        assert np.allclose(list(pa.final.selected.actuators.values()), expected, atol=1e-8)


def test_platform_poses_still_need_a_front_end_that_places_the_platform():
    """A raw DH-loop problem (tests/tiny_valid.yaml) has no closed form to start from."""
    import yaml

    data = yaml.safe_load((Path(__file__).parents[1] / "tiny_valid.yaml").read_text())
    data["poses"] = [{"point": [0, 0, 0.3]}]
    with pytest.raises(ProblemError, match="need model: hexapod or a family of rus_hexapod, delta"):
        casadi_pm.load_problem(data)


def test_a_configuration_off_the_home_branch_is_refused():
    """The analysis checks each platform pose's elbow signs: a tracked configuration on the
    other branch (the oracle's second root, its joints from the closed form) is an assembly
    error naming the pose, not a silent change of working mode."""
    poses = random_poses(2, seed=5)
    problem = casadi_pm.load_problem(problem_data(poses))
    geo = RUSGeometry(problem, problem.design_initial)
    tracked = []
    for pose in problem.poses:
        rot = euler_zyx(*pose.euler)
        tracked.append(geo.configuration(pose.point, rot, elbows=(1,) * 6))
    other = problem.poses[1]
    tracked[1] = geo.configuration(other.point, euler_zyx(*other.euler), elbows=(1, 1, -1, 1, 1, 1))
    analyzer = Analyzer(problem)
    with pytest.raises(AssemblyError, match=r"pose 2: the working mode changed: the 6-RUS elbow signs are \(\+, \+, -"):
        analyzer.analyze_design(problem.design_initial, tracked=tracked)
    q2 = tracked[1][1]
    roots = ik(oracle_geometry(), other.point, euler_zyx(*other.euler))
    assert abs(np.angle(np.exp(1j * (q2[2] - roots[2, 1])))) < 1e-10  # leg 3 on the oracle's other root
