"""The 3-PRS family (model: prs3, spec/prs3.py: three P-R-S legs as DH loops) against an
independent NumPy implementation of its leg equations (tests/prs3_oracle.py): forward
kinematics, inverse kinematics in closed form and the Jacobian by finite differences."""

import numpy as np
import pytest
from prs3_oracle import forward_kinematics, geometry, inverse_kinematics, leg_equations

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model import build_model

# mm and degrees, inclined rails (10 deg outwards) and an irregular layout, so that the
# conversions and the general geometry are checked, not only the symmetric case
GEOMETRY = {"base_radius": 150, "platform_radius": 80, "rod": 200, "rail_angle": 10, "arm_angles": [0, 115, 245]}
Q = [100.0, 88.0, 112.0]


def prs3_problem(q=Q, **extra):
    data = {
        "name": "prs3_check",
        "model": "prs3",
        "units": {"length": "mm", "angle": "deg"},
        "prs3": dict(GEOMETRY),
        "poses": [{"q": list(q)}],
        "assembly": {"seed": 1, "starts": 40, "platform_point": [0, 0, 290]},
    }
    data.update(extra)
    return data


GEO = geometry(150.0, 80.0, 200.0, np.radians(10.0), np.radians(GEOMETRY["arm_angles"]))


def pose_of(mode):
    e = mode.euler
    return np.array([*mode.platform_point, e.phi, e.psi, e.theta])


@pytest.fixture(scope="module")
def analysed():
    return casadi_pm.analyze(casadi_pm.load_problem(prs3_problem()))


def test_the_model_has_12_unknowns_and_12_rows():
    model = build_model(casadi_pm.load_problem(prs3_problem()))
    assert model.n_unknowns == 12 and model.closure.numel() == 12


def test_every_mode_satisfies_the_leg_equations(analysed):
    """Each mode the analysis finds solves the NumPy leg equations (the plane condition and
    the rod length of each leg) and closes every 4x4 loop product."""
    modes = analysed.poses[0].initial.modes
    assert len(modes) >= 2
    for m in modes:
        assert m.loop_product_error < 1e-9
        assert np.max(np.abs(leg_equations(GEO, pose_of(m), Q))) < 1e-7 * 200**2


def test_forward_and_inverse_kinematics(analysed):
    """The analysed mode (platform above the sliders) is the NumPy forward kinematics from
    the level pose at the rods' height; the closed-form inverse kinematics of it gives back Q."""
    m = analysed.poses[0].initial.selected
    guess = [0, 0, 100 + np.sqrt(200**2 - 70**2), 0, 0, 0]
    pose = forward_kinematics(GEO, Q, guess)
    assert np.allclose(pose_of(m), pose, atol=1e-8)
    assert np.allclose(inverse_kinematics(GEO, pose), Q, atol=1e-9)
    assert pose[2] > 250  # the upright mode, not a flipped one


def test_jacobian_against_finite_differences(analysed):
    """All six rows d(X, Y, Z, phi, psi, theta)/dq (the parasitic X, Y, phi included) against
    central differences of the NumPy forward kinematics."""
    m = analysed.poses[0].initial.selected
    start, h = pose_of(m), 1e-4
    fd = np.zeros((6, 3))
    for i in range(3):
        step = np.zeros(3)
        step[i] = h
        plus = forward_kinematics(GEO, np.add(Q, step), start)
        minus = forward_kinematics(GEO, np.subtract(Q, step), start)
        fd[:, i] = (plus - minus) / (2 * h)
    assert np.allclose(np.asarray(m.jacobian), fd, atol=1e-7)
    assert np.max(np.abs(fd[[0, 1, 3]])) > 1e-4  # the parasitic motions are there and checked


def test_dof_and_objective_rows():
    problem = casadi_pm.load_problem(prs3_problem())
    assert problem.platform.dof == ("Z", "psi", "theta")
    assert problem.objective.rows == ("Z",)  # the default: the dof's translations


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"prs3": {k: v for k, v in GEOMETRY.items() if k != "rod"}}, "prs3.rod: required key is missing"),
        ({"prs3": {**GEOMETRY, "rod": [1]}}, "prs3.rod: expected a number or an expression"),
        ({"prs3": {**GEOMETRY, "arm_angles": [0, 1]}}, "prs3.arm_angles: expected 3 angles (deg)"),
        ({"prs3": {**GEOMETRY, "rail_angle": "pi/18"}}, "prs3.rail_angle: 'pi/18' uses pi"),
        ({"prs3": {**GEOMETRY, "actuators": ["a", "b"]}}, "prs3.actuators: expected 3 names"),
        ({"platform": {"frame": {"loop": 1, "after": "P1_O"}}}, "platform.frame: the prs3 template places"),
        ({"objective": {"rows": ["X"]}}, "objective.rows[0]: 'X' is not a degree of freedom"),
    ],
)
def test_template_errors_name_the_key(edit, message):
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(prs3_problem(**edit))
    assert str(err.value).startswith(message)
