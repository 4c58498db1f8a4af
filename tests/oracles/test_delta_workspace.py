"""A rotary Delta (model: delta) with platform poses and a workspace: only the platform
point is prescribed (platform.dof: X, Y, Z; the parallelograms keep the orientation), the
closed-form initial configuration (model/delta_ik.py) against tests/delta_oracle.py: at
random points its crank angles are one of the oracle's two half-angle roots and the
oracle's three spheres meet at the point again, every DH loop closes from it, inverse
kinematics reaches the point, and a small workspace design solve converges with the final
design's crank angles again the oracle's."""

import casadi as ca
import numpy as np
import pytest
from delta_oracle import inverse, sphere_centres, three_spheres

import casadi_pm
from casadi_pm.errors import AssemblyError, ProblemError
from casadi_pm.model import build_model
from casadi_pm.model.delta_ik import DeltaGeometry
from casadi_pm.model.frontends import initial_configuration

FIXED = {"platform_radius": 0.05, "crank": 0.2, "rod_spacing": 0.06}
DESIGN = {"base_radius": 0.2, "rod": 0.5}


def problem_data(poses=(), workspace=None, **extra):
    data = {
        "name": "delta_workspace_check",
        "model": "delta",
        "design": {
            "base_radius": {"initial": DESIGN["base_radius"], "lower": 0.1, "upper": 0.3},
            "rod": {"initial": DESIGN["rod"], "lower": 0.35, "upper": 0.7},
        },
        "delta": {"base_radius": "base_radius", "rod": "rod", **FIXED},
        "poses": list(poses),
    }
    if workspace is not None:
        data["workspace"] = workspace
    data.update(extra)
    return data


def random_points(n, seed):
    """n platform points in x, y within +-80 mm, z from -540 to -420 mm."""
    rng = np.random.default_rng(seed)
    return [[float(v) for v in rng.uniform([-0.08, -0.08, -0.54], [0.08, 0.08, -0.42])] for _ in range(n)]


def oracle_point(q, base_radius=0.2, rod=0.5):
    centres = sphere_centres(np.asarray(q, float), base_radius, FIXED["platform_radius"], FIXED["crank"])
    return three_spheres(centres, rod)[0]  # the platform below its elbows


def oracle_q(point, base_radius=0.2, rod=0.5):
    return inverse(point, base_radius, FIXED["platform_radius"], FIXED["crank"], rod)


def matches_a_root(q, roots, tol):
    """Each arm's q is one of its two oracle roots (mod 2 pi); the index of the root per arm."""
    which = []
    for qk, pair in zip(q, roots):
        off = np.abs(np.angle(np.exp(1j * (qk - pair))))
        assert np.min(off) < tol, (qk, pair)
        which.append(int(np.argmin(off)))
    return which


def test_the_initial_configuration_is_the_oracles_inverse_kinematics_and_closes_every_loop():
    points = random_points(12, seed=5)
    problem = casadi_pm.load_problem(problem_data([{"point": p} for p in points]))
    design = problem.design_initial
    model = build_model(problem)
    assert model.task_dof == ("X", "Y", "Z")
    closure = ca.Function("delta_closure_check", [model.theta, model.q, model.p], [model.closure])
    products = ca.Function("delta_loops_check", [model.theta, model.q, model.p], [ca.vertcat(*model.loop_products)])
    branches = set()
    for point in points:
        theta, q = initial_configuration(problem, point, np.eye(3), design)
        branches.update(matches_a_root(q, oracle_q(point), 1e-10))
        assert np.allclose(oracle_point(q), point, atol=1e-10)  # the three spheres meet at the point
        assert np.max(np.abs(np.asarray(closure(theta, q, design)))) < 1e-10
        prods = np.asarray(products(theta, q, design))  # every 4x4 loop product, the undeclared rows too
        assert np.max(np.abs(prods - np.tile(np.eye(4), (prods.shape[0] // 4, 1)))) < 1e-10
    assert len(branches) == 1  # one working mode: the same root on every arm at every point


def test_inverse_kinematics_and_the_analysis_reach_each_point_with_the_oracles_crank_angles():
    points = random_points(6, seed=9)
    problem = casadi_pm.load_problem(problem_data([{"point": p} for p in points]))
    analysed = casadi_pm.analyze(problem, plots=False, view=False)
    for point, pa in zip(points, analysed.poses):
        sel = pa.initial.selected
        q = np.array(list(sel.actuators.values()))
        matches_a_root(q, oracle_q(point), 1e-9)
        assert np.allclose(casadi_pm.ik(problem, {"point": point}), q, atol=1e-10)
        assert np.allclose(oracle_point(q), point, atol=1e-9)
        assert np.allclose(sel.platform_point, point, atol=1e-9)
        assert np.allclose(sel.orientation, np.eye(3), atol=1e-9)  # the parallelograms keep it level


def test_the_shipped_crank_poses_come_back_from_their_points():
    """problems/delta.yaml's crank poses are analysed in the working mode delta_ik follows:
    the platform point of q = (0.5, 0.6, 0.4) gives back those crank angles."""
    q = np.array([0.5, 0.6, 0.4])
    point = oracle_point(q)
    problem = casadi_pm.load_problem(problem_data([{"point": list(point)}]))
    _, q_ik = DeltaGeometry(problem, problem.design_initial).configuration(point, np.eye(3))
    assert np.allclose(q_ik, q, atol=1e-12)


@pytest.mark.parametrize(
    "pose, path",
    [
        (
            {"poses": [{"point": [0, 0, -0.5]}, {"point": [0, 0, -0.5], "euler": [0, 0.1, 0]}]},
            r"poses\[1\]\.euler\[1\]",
        ),
        (
            {"workspace": {"grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [-0.5, -0.4, 2]}, "euler": [0.2, 0, 0]}},
            r"workspace\.euler\[0\]",
        ),
        (
            {
                "workspace": {
                    "grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [-0.5, -0.4, 2]},
                    "orientations": [[0, 0, 0], [0, 0, 0.1]],
                }
            },
            r"workspace\.orientations\[1\]\[2\]",
        ),
        (
            {
                "workspace": {
                    "trajectory": {
                        "points": [[0, 0, -0.5], [0, 0, -0.4]],
                        "euler": [[0, 0, 0], [0.1, 0, 0]],
                        "samples": 3,
                    }
                }
            },
            r"workspace\.trajectory\.euler\[1\]\[0\]",
        ),
        ({"workspace": {"box": {"x": [0, 0.01], "y": [0, 0.01], "z": [-0.5, -0.4]}}}, r"workspace\.box"),
    ],
)
def test_an_orientation_the_parallelograms_fix_is_refused_at_its_key(pose, path):
    data = problem_data()
    data.update(pose)
    with pytest.raises(ProblemError) as info:
        casadi_pm.load_problem(data)
    assert info.match(path)
    assert "\n" not in str(info.value)


def test_a_point_out_of_reach_names_the_arm():
    problem = casadi_pm.load_problem(problem_data([{"point": [0, 0, -0.9]}]))
    with pytest.raises(AssemblyError, match=r"arm 1: the rod \(0\.5\) cannot reach"):
        initial_configuration(problem, (0, 0, -0.9), np.eye(3), problem.design_initial)


def test_a_small_workspace_design_converges_with_the_oracles_crank_angles():
    """A 2 x 2 x 2 grid of points: the design NLP (three task equations a pose) converges;
    at the final design every pose's crank angles are the oracle's and place the point."""
    workspace = {"grid": {"x": [-0.06, 0.06, 2], "y": [-0.06, 0.06, 2], "z": [-0.5, -0.44, 2]}}
    problem = casadi_pm.load_problem(problem_data(workspace=workspace, solver={"print_level": 0}))
    result = casadi_pm.optimize(problem, plots=False, view=False)
    assert result.solver.success, result.solver.status
    final = result.design.final
    assert result.objective.final < result.objective.initial
    for pose, pa in zip(problem.poses, result.poses):
        q = np.array(list(pa.final.selected.actuators.values()))
        matches_a_root(q, oracle_q(pose.point, final["base_radius"], final["rod"]), 1e-8)
        assert np.allclose(oracle_point(q, final["base_radius"], final["rod"]), pose.point, atol=1e-8)
