"""The planar 3-RRR family (model: planar_3rrr, spec/planar_3rrr.py) against an independent
NumPy implementation (tests/planar_3rrr_oracle.py): inverse kinematics by circle
intersections, forward kinematics as the 3-RPR polynomial with the elbows as base points,
the Jacobian by central differences."""

import numpy as np
import pytest
from planar_3rrr_oracle import direct_kinematics, inverse_kinematics, pose

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model import build_model

# an irregular geometry in m and rad (the shipped problem is the symmetric one in mm, deg)
BASE = [[0.0, 0.3], [-0.26, -0.12], [0.24, -0.17]]
PLATFORM = [[0.0, 0.07], [-0.06, -0.03], [0.055, -0.04]]
PROXIMAL, DISTAL = 0.2, 0.17
TARGET = (0.02, 0.01, 0.1)  # the pose (x, y, phi) the crank angles are computed for
Q = inverse_kinematics(BASE, PLATFORM, PROXIMAL, DISTAL, TARGET, [0, 0, 0])


def rrr_problem(q=Q, **extra):
    data = {
        "name": "rrr_check",
        "model": "planar_3rrr",
        "planar_3rrr": {"base": BASE, "platform": PLATFORM, "proximal": PROXIMAL, "distal": DISTAL},
        "poses": [{"q": [float(v) for v in q]}],
        "assembly": {"seed": 1, "starts": 60},
    }
    data.update(extra)
    return data


def pose_of(mode):
    return np.array([mode.platform_point[0], mode.platform_point[1], mode.euler.phi])


@pytest.fixture(scope="module")
def analysed():
    return casadi_pm.analyze(casadi_pm.load_problem(rrr_problem()))


def test_the_model_keeps_6_planar_rows():
    model = build_model(casadi_pm.load_problem(rrr_problem()))
    assert model.n_unknowns == 6 and model.closure.numel() == 6
    assert {lab.rsplit(" ", 1)[1] for lab in model.closure_labels} == {"t_x", "t_y", "g_z"}


def test_modes_are_the_oracles_real_solutions(analysed):
    """The analysis finds exactly the real roots of the 3-RPR polynomial at the elbows (the
    pose the crank angles were computed for among them); each mode is planar and closes
    every 4x4 loop product."""
    oracle = direct_kinematics(BASE, PLATFORM, PROXIMAL, DISTAL, Q)
    modes = sorted(tuple(pose_of(m)) for m in analysed.poses[0].initial.modes)
    assert len(modes) == len(oracle) >= 2
    assert np.allclose(modes, oracle, atol=1e-9)
    assert min(np.max(np.abs(np.subtract(m, TARGET))) for m in modes) < 1e-9
    for m in analysed.poses[0].initial.modes:
        assert m.loop_product_error < 1e-10
        assert abs(m.platform_point[2]) < 1e-12 and abs(m.euler.psi) < 1e-12 and abs(m.euler.theta) < 1e-12


def test_inverse_kinematics_of_each_mode_gives_the_crank_angles_back(analysed):
    """Circle intersections at each mode's pose: one of the 8 elbow-branch combinations
    gives back Q."""
    for m in analysed.poses[0].initial.modes:
        best = min(
            np.max(np.abs(inverse_kinematics(BASE, PLATFORM, PROXIMAL, DISTAL, pose_of(m), [i, j, k]) - Q))
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        )
        assert best < 1e-9


def test_jacobian_against_finite_differences(analysed):
    """d(X, Y, phi)/dq of each mode against central differences of the NumPy pose solver;
    the rows outside platform.dof (Z, psi, theta) are zero."""
    h = 1e-6
    for m in analysed.poses[0].initial.modes:
        start = pose_of(m)
        fd = np.zeros((3, 3))
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            plus = pose(BASE, PLATFORM, PROXIMAL, DISTAL, Q + step, start)
            minus = pose(BASE, PLATFORM, PROXIMAL, DISTAL, Q - step, start)
            fd[:, i] = (plus - minus) / (2 * h)
        jac = np.asarray(m.jacobian)
        assert np.allclose(jac[[0, 1, 3], :], fd, atol=1e-7)
        assert np.allclose(jac[[2, 4, 5], :], 0.0, atol=1e-12)


def test_degree_file_turns_the_crank_angles_into_radians():
    data = rrr_problem(q=np.degrees(Q), units={"angle": "deg"})
    problem = casadi_pm.load_problem(data)
    assert np.allclose(problem.poses[0].q, Q, atol=1e-12)
    assert problem.platform.dof == ("X", "Y", "phi")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"planar_3rrr": {"base": BASE, "platform": PLATFORM, "proximal": PROXIMAL}}, "planar_3rrr.distal: required"),
        (
            {"planar_3rrr": {"base": BASE, "platform": PLATFORM, "proximal": [1], "distal": DISTAL}},
            "planar_3rrr.proximal: expected a number or an expression",
        ),
        (
            {"planar_3rrr": {"base": BASE[:2], "platform": PLATFORM, "proximal": PROXIMAL, "distal": DISTAL}},
            "planar_3rrr.base: expected a list of 3 points",
        ),
        ({"platform": {"euler": "zxz"}}, "platform.euler: a planar platform turns about z only"),
        ({"objective": {"rows": ["Z"]}}, "objective.rows[0]: 'Z' is not a degree of freedom"),
    ],
)
def test_template_errors_name_the_key(edit, message):
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(rrr_problem(**edit))
    assert str(err.value).startswith(message)
