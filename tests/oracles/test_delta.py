"""The rotary Delta family (model: delta, spec/delta.py: R-R-Pa-R arms as DH loops, each
parallelogram a planar loop) against the closed-form intersection of three spheres
(tests/delta_oracle.py)."""

import numpy as np
import pytest
from delta_oracle import sphere_centres, three_spheres

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model import build_model

GEOMETRY = {"base_radius": 0.2, "platform_radius": 0.05, "crank": 0.2, "rod": 0.5, "rod_spacing": 0.06}
Q = [0.5, 0.6, 0.4]


def delta_problem(q=Q, **extra):
    data = {
        "name": "delta_check",
        "model": "delta",
        "delta": dict(GEOMETRY),
        "poses": [{"q": list(q)}],
        "assembly": {"seed": 1, "starts": 300},
    }
    data.update(extra)
    return data


def oracle(q):
    g = GEOMETRY
    return three_spheres(
        sphere_centres(np.asarray(q, float), g["base_radius"], g["platform_radius"], g["crank"]), g["rod"]
    )


@pytest.fixture(scope="module")
def analysed():
    return casadi_pm.analyze(casadi_pm.load_problem(delta_problem()))


def test_the_model_keeps_18_independent_rows():
    model = build_model(casadi_pm.load_problem(delta_problem()))
    assert model.n_unknowns == 18 and model.closure.numel() == 18


def test_forward_kinematics_is_the_intersection_of_three_spheres(analysed):
    """Every mode the analysis finds with the platform level (the parallelograms closed as
    parallelograms) is one of the two sphere intersections, both are found, and each has
    every 4x4 loop product equal to I (the undeclared rotation rows hold too)."""
    low, high = oracle(Q)
    modes = analysed.poses[0].initial.modes
    level = [m for m in modes if np.allclose(m.orientation, np.eye(3), atol=1e-9)]
    for m in modes:
        assert m.loop_product_error < 1e-10
    points = [np.asarray(m.platform_point) for m in level]
    assert any(np.allclose(p, low, atol=1e-9) for p in points)
    assert any(np.allclose(p, high, atol=1e-9) for p in points)
    for p in points:
        assert min(np.linalg.norm(p - low), np.linalg.norm(p - high)) < 1e-9


def test_without_a_platform_point_the_platform_hangs_below_the_base(analysed):
    """No assembly.platform_point: of the two level modes (the spheres' two intersections)
    the selected one is the lower, the platform below the motors as a Delta robot hangs; a
    new user's Delta was optimised with the platform 239 mm above its base (trial 11)."""
    low, high = oracle(Q)
    assert low[2] < 0 < high[2]
    assert np.allclose(analysed.poses[0].initial.selected.platform_point, low, atol=1e-9)


def test_jacobian_against_finite_differences(analysed):
    """d(X, Y, Z)/dq of the level modes against central differences of the closed form; the
    orientation rows are zero (the platform only translates)."""
    h = 1e-6
    for m in analysed.poses[0].initial.modes:
        if not np.allclose(m.orientation, np.eye(3), atol=1e-9):
            continue
        branch = int(np.argmin([np.linalg.norm(np.asarray(m.platform_point) - p) for p in oracle(Q)]))
        fd = np.zeros((3, 3))
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            fd[:, i] = (oracle(np.add(Q, step))[branch] - oracle(np.subtract(Q, step))[branch]) / (2 * h)
        jac = np.asarray(m.jacobian)
        assert np.allclose(jac[:3], fd, atol=1e-6)
        assert np.allclose(jac[3:], 0.0, atol=1e-9)


def test_dof_and_objective_rows():
    problem = casadi_pm.load_problem(delta_problem())
    assert problem.platform.dof == ("X", "Y", "Z")
    assert problem.objective.rows == ("X", "Y", "Z")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"delta": {k: v for k, v in GEOMETRY.items() if k != "rod"}}, "delta.rod: required key is missing"),
        ({"delta": {**GEOMETRY, "rod": [1]}}, "delta.rod: expected a number or an expression"),
        ({"delta": {**GEOMETRY, "arm_angles": [0, 1]}}, "delta.arm_angles: expected 3 angles"),
        ({"platform": {"frame": {"loop": 1, "after": "D1_O"}}}, "platform.frame: the delta template places"),
        ({"objective": {"rows": ["X", "phi"]}}, "objective.rows[1]: 'phi' is not a degree of freedom"),
    ],
)
def test_template_errors_name_the_key(edit, message):
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(delta_problem(**edit))
    assert str(err.value).startswith(message)


def test_a_crank_angle_in_degrees_gets_the_hint():
    """q = 30 in a radian file (the Delta's file unit): the 'looks like degrees' hint, with
    the radian value to write (the delta template has no degree option)."""
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(delta_problem(q=[30, 30, 30]))
    assert str(err.value) == (
        "poses[0].q[0]: crank angle 30 rad is beyond 2 pi (6.2832); it looks like degrees: "
        "write it in radians (0.523599)"
    )


def test_crossed_parallelograms_are_never_selected():
    """Without assembly.platform_point the best-conditioned mode at these crank angles has
    the platform turned by 180 deg (crossed parallelograms; tracking it failed at the next
    pose with a loop-products message): the selection keeps to the level modes, and the
    analysis of a second pose goes through."""
    data = delta_problem(q=[0.5, 0.5, 0.5])
    data["poses"].append({"q": [0.49, 0.505, 0.5]})
    data["assembly"] = {"seed": 1, "starts": 300}
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    first = result.poses[0].initial
    turned = [m for m in first.modes if not np.allclose(m.orientation, np.eye(3), atol=1e-6)]
    assert turned and min(m.closure_condition for m in turned) < first.selected.closure_condition
    assert np.allclose(first.selected.orientation, np.eye(3), atol=1e-9)
    assert min(np.linalg.norm(first.selected.platform_point - p) for p in oracle([0.5] * 3)) < 1e-9
    assert np.allclose(result.poses[1].initial.selected.orientation, np.eye(3), atol=1e-9)
