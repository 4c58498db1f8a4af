"""The closed-form pose maps (design/pose_map.py) against independent paths: the DH-chain
analysis's platform Jacobian (closure equations and Newton, numeric/analysis.py) and
central finite differences of the actuator values."""

from pathlib import Path

import numpy as np
import pytest

from casadi_pm.api import jacobian_at, load_problem
from casadi_pm.design.joint_cones import cone_angles
from casadi_pm.design.objectives import objective_entries
from casadi_pm.design.pose_map import PoseMap, pose_vector
from casadi_pm.model.rotations import rotation

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = [ROOT / "problems" / "hexapod_workspace.yaml", ROOT / "tests" / "problems" / "h811_mm.yaml"]


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_entries_match_the_closure_analysis(path):
    problem = load_problem(path)
    maps = PoseMap(problem)
    p = np.asarray(problem.design_initial, float)
    for k in (0, len(problem.poses) // 2, len(problem.poses) - 1):
        reference = objective_entries(jacobian_at(problem, pose=k), problem.objective, problem.load)
        got = np.asarray(maps.entries(p, pose_vector(problem.poses[k]))).ravel()
        np.testing.assert_allclose(got, reference, rtol=1e-9, atol=1e-12 * np.max(np.abs(reference)))


def test_inverse_jacobian_is_the_derivative_of_the_actuators():
    problem = load_problem(PROBLEMS[1])
    maps = PoseMap(problem)
    p = np.asarray(problem.design_initial, float)
    x = pose_vector(problem.poses[7])
    a = np.asarray(maps.inverse_jacobian(p, x))
    h = np.array([1e-4] * 3 + [1e-6] * 3)  # mm and rad
    fd = np.column_stack(
        [
            (np.asarray(maps.actuators(p, x + h[i] * e)) - np.asarray(maps.actuators(p, x - h[i] * e))).ravel()
            / (2 * h[i])
            for i, e in enumerate(np.eye(6))
        ]
    )
    np.testing.assert_allclose(a, fd, rtol=1e-6, atol=1e-8 * np.abs(a).max())


def test_cone_rows_are_the_cosines_of_the_cone_angles():
    problem = load_problem(PROBLEMS[1])
    maps = PoseMap(problem)
    cones = problem.constraints.joint_cones
    p = np.asarray(problem.design_initial, float)
    x = pose_vector(problem.poses[11])
    b, c = (np.asarray(v) for v in maps.joints(p, x))
    rot = rotation(x[3:], problem.platform.euler)
    angles = cone_angles(cones, rot[None], b.T[None], c.T[None])[0]
    expected = np.cos(angles) - np.cos([cone.max_angle for cone in cones])
    np.testing.assert_allclose(np.asarray(maps.cones(p, x)).ravel(), expected, atol=1e-12)
