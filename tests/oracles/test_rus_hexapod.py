"""The 6-RUS rotary hexapod family (model: rus_hexapod, spec/rus_hexapod.py: five DH loops)
against the crank-rod geometry in plain NumPy (tests/rus_hexapod_oracle.py): the modes the
homotopy finds satisfy the six rod equations, the selected one is the pose whose crank
angles the oracle's closed-form inverse kinematics gave (its Newton reaches it too), that
inverse kinematics gives the crank angles back at every mode, and the platform Jacobian
is the oracle's by central differences."""

import math

import casadi as ca
import numpy as np
import pytest
from rus_hexapod_oracle import crank_tips, euler_zyx, fk, geometry, ik, residual

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model import build_model

# radians here; crank_beta != 0 so that the cranks are not along the tangent
SECTION = {
    "base_radius": 150.0,
    "platform_radius": 100.0,
    "crank": 40.0,
    "rod": 200.0,
    "base_half_angle": 0.2,
    "platform_half_angle": 0.6,
    "crank_beta": 0.3,
}
GEO = geometry(**SECTION)
# a turned pose and its crank angles by the oracle's closed form (the root nearest q = 0)
TARGET_POINT, TARGET_EULER = np.array([5.0, -3.0, 190.0]), (0.04, -0.03, 0.05)  # Euler zyx (phi, psi, theta)
_ROOTS = ik(GEO, TARGET_POINT, euler_zyx(*TARGET_EULER))
Q = list(_ROOTS[np.arange(6), np.argmin(np.abs(_ROOTS), axis=1)])


def rus_problem(q=Q, **extra):
    data = {
        "name": "rus_check",
        "model": "rus_hexapod",
        "rus_hexapod": dict(SECTION),
        "poses": [{"q": list(q)}],
        "assembly": {"seed": 1, "platform_point": [0, 0, 190]},
    }
    data.update(extra)
    return data


def zyx_angles(r):
    """(phi, psi, theta) of R = Rz(phi) Ry(theta) Rx(psi)."""
    return np.array([math.atan2(r[1, 0], r[0, 0]), math.atan2(r[2, 1], r[2, 2]), -math.asin(r[2, 0])])


@pytest.fixture(scope="module")
def analysed():
    return casadi_pm.analyze(casadi_pm.load_problem(rus_problem()))


def test_the_model_has_30_joints_and_30_rows():
    model = build_model(casadi_pm.load_problem(rus_problem()))
    assert model.n_unknowns == 30 and model.closure.numel() == 30


def test_every_mode_closes_the_six_rods(analysed):
    """Every mode: the rod equations of the oracle hold, the model's base joint centres are
    the oracle's crank tips, its platform centres t + R p_k; the homotopy found them all."""
    initial = analysed.poses[0].initial
    assert initial.enumeration["method"] == "homotopy" and initial.enumeration["certified"]
    assert len(initial.modes) >= 2
    for m in initial.modes:
        t, r = np.asarray(m.platform_point), np.asarray(m.orientation)
        assert np.max(np.abs(residual(GEO, Q, t, r))) < 1e-9
        assert np.allclose(m.joint_centres.base, crank_tips(GEO, Q), atol=1e-9)
        assert np.allclose(m.joint_centres.platform, t + GEO[2] @ r.T, atol=1e-9)
        assert m.loop_product_error < 1e-10


def test_forward_kinematics_reaches_the_target_pose(analysed):
    """The selected mode (nearest assembly.platform_point) is the pose the crank angles were
    computed for, and the oracle's Newton from a guess 10 off ends on it too."""
    sel = analysed.poses[0].initial.selected
    assert np.allclose(sel.platform_point, TARGET_POINT, atol=1e-8)
    assert np.allclose(sel.orientation, euler_zyx(*TARGET_EULER), atol=1e-10)
    t, r = fk(GEO, Q, TARGET_POINT + [10, -10, 10])
    assert np.max(np.abs(residual(GEO, Q, t, r))) < 1e-10
    assert np.allclose(sel.platform_point, t, atol=1e-8) and np.allclose(sel.orientation, r, atol=1e-10)


def test_inverse_kinematics_gives_the_crank_angles_back(analysed):
    """a cos q + b sin q = c per leg at every mode's pose: one of its two roots is q."""
    for m in analysed.poses[0].initial.modes:
        roots = ik(GEO, m.platform_point, m.orientation)
        off = np.min(np.abs(np.angle(np.exp(1j * (roots - np.asarray(Q)[:, None])))), axis=1)
        assert np.max(off) < 1e-9


def test_jacobian_against_finite_differences(analysed):
    """d(X, Y, Z, phi, psi, theta)/dq of the selected mode against central differences of
    the oracle's forward kinematics (Newton from the selected pose)."""
    sel = analysed.poses[0].initial.selected
    t0, r0 = np.asarray(sel.platform_point), np.asarray(sel.orientation)
    h = 1e-6
    fd = np.zeros((6, 6))
    for i in range(6):
        step = np.zeros(6)
        step[i] = h
        ends = []
        for s in (1, -1):
            t, r = fk(GEO, np.add(Q, s * step), t0, r0)
            ends.append(np.concatenate([t, zyx_angles(r)]))
        fd[:, i] = (ends[0] - ends[1]) / (2 * h)
    jac = np.asarray(sel.jacobian)
    assert np.allclose(jac, fd, rtol=1e-5, atol=1e-5 * np.max(np.abs(fd)))


def test_a_degree_file_is_the_radian_file():
    """units.angle: deg: the angle keys and the crank angles in degrees give the same model
    (the same crank angles in radians, the same closure at random joint values)."""
    deg = {
        k: math.degrees(v) if k in ("base_half_angle", "platform_half_angle", "crank_beta") else v
        for k, v in SECTION.items()
    }
    data = rus_problem(q=[math.degrees(v) for v in Q], units={"angle": "deg"})
    data["rus_hexapod"] = deg
    problem = casadi_pm.load_problem(data)
    assert np.allclose(problem.poses[0].q, Q, atol=1e-14)
    radian = build_model(casadi_pm.load_problem(rus_problem()))
    degree = build_model(problem)
    theta = np.random.default_rng(3).uniform(-np.pi, np.pi, 30)
    closures = [
        np.asarray(ca.Function("closure_at", [m.theta, m.q, m.p], [m.closure])(theta, Q, []), float)
        for m in (radian, degree)
    ]
    assert np.max(np.abs(closures[0])) > 1  # random joints: the loops are open
    assert np.allclose(closures[0], closures[1], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"rus_hexapod": {k: v for k, v in SECTION.items() if k != "rod"}}, "rus_hexapod.rod: required key is missing"),
        ({"rus_hexapod": {**SECTION, "crank": [1]}}, "rus_hexapod.crank: expected a number or an expression"),
        ({"rus_hexapod": {**SECTION, "actuators": ["a", "b"]}}, "rus_hexapod.actuators: expected 6 names"),
        ({"platform": {"frame": {"loop": 1, "after": "L1_O"}}}, "platform.frame: the rus_hexapod template places"),
        ({"platform": {"dof": ["X", "Y", "Z"]}}, "platform.dof: a 6-RUS platform has all six"),
        (
            {"constraints": {"joint_cones": {"base": {"max_angle_deg": 30}}}},
            "constraints.joint_cones.base: the universal joints of a 6-RUS turn with their cranks",
        ),
        (
            {
                "units": {"angle": "deg"},
                "design": {"beta": {"initial": 10, "lower": 0, "upper": 20}},
                "rus_hexapod": {**SECTION, "crank_beta": "beta"},
            },
            "rus_hexapod.crank_beta: 'beta' uses beta: in a degree file",
        ),
        (
            {"units": {"angle": "deg"}, "rus_hexapod": {**SECTION, "crank_beta": "pi/18"}},
            "rus_hexapod.crank_beta: 'pi/18' uses pi, but this value is in degrees",
        ),
        ({"units": {"angle": "deg"}, "model": "delta"}, "units.angle: angle: deg applies to"),
    ],
)
def test_template_errors_name_the_key(edit, message):
    data = rus_problem(**edit)
    if data["model"] == "delta":
        data = {
            "model": "delta",
            "delta": {"base_radius": 0.2, "platform_radius": 0.05, "crank": 0.2, "rod": 0.5, "rod_spacing": 0.06},
            "poses": [{"q": [0.5, 0.5, 0.5]}],
            "units": edit["units"],
        }
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert str(err.value).startswith(message)
