"""casadi_pm.fk / casadi_pm.ik / Machine.jacobian against independent NumPy: the leg-length
formula of a hexapod, finite differences of the rotation matrix and the screw rows of the legs."""

import numpy as np
import pytest

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model.rotations import rotation

# six legs by joint coordinates (not a symmetric layout), signs and offsets on some, P off the frame origin
# a perturbed 6-6 layout (base pairs on a circle of radius 1 at 0/120/240 deg, platform pairs of radius
# 0.5 at 60/180/300 deg), not a symmetric one; signs and offsets on some legs; P off the frame origin
BASE = np.array([[0.977, -0.261, -0.028], [0.94, 0.266, 0.025], [-0.264, 0.977, 0.003], [-0.673, 0.734, -0.03],
                 [-0.677, -0.743, 0.014], [-0.29, -0.941, 0.002]])  # fmt: skip
PLAT = np.array([[0.341, -0.361, -0.019], [0.334, 0.365, 0.006], [0.14, 0.477, 0.02], [-0.465, 0.131, 0.006],
                 [-0.477, -0.128, -0.015], [0.144, -0.48, -0.008]])  # fmt: skip
SIGNS = np.array([1, -1, 1, 1, -1, 1])
OFFSETS = np.array([0.0, 0.1, 0.0, -0.05, 0.0, 0.2])
POINT = np.array([0.02, -0.01, 0.1])  # P in the platform frame


def problem_data(convention):
    return {
        "name": f"legs_{convention}",
        "model": "hexapod",
        "hexapod": {
            "leg_type": "UPS",
            "signs": SIGNS.tolist(),
            "offsets": OFFSETS.tolist(),
            "legs": [{"base": b.tolist(), "platform": c.tolist()} for b, c in zip(BASE, PLAT)],
        },
        "platform": {"point": POINT.tolist(), "euler": convention},
        "poses": [{"point": [0, 0, 1]}],
    }


@pytest.fixture(scope="module", params=["zyx", "zxz"])
def machine(request):
    return casadi_pm.Machine(problem_data(request.param), codegen=False)


def random_poses(convention, n, seed):
    """Poses in the working region: P about 1 above the base, angles within ~0.2 rad
    (zxz: its middle angle kept away from 0, the convention's singularity)."""
    rng = np.random.default_rng(seed)
    points = np.column_stack([rng.uniform(-0.1, 0.1, (n, 2)), rng.uniform(0.9, 1.2, n)])
    euler = rng.uniform(-0.2, 0.2, (n, 3))
    if convention == "zxz":
        euler[:, 2] = rng.uniform(0.2, 0.4, n)
    return points, euler


def numpy_leg_values(point, euler, convention):
    """q_k from |b_k - c_k| = sign_k (q_k + offset_k), c_k = t + R p_k, t = P - R X_P (NumPy)."""
    rot = rotation(tuple(euler), convention)
    t = point - rot @ POINT
    lengths = np.linalg.norm(t + PLAT @ rot.T - BASE, axis=1)
    return lengths / SIGNS - OFFSETS, rot


def test_ik_is_the_leg_length_formula(machine):
    convention = machine.problem.platform.euler
    for point, euler in zip(*random_poses(convention, 5, seed=1)):
        q = casadi_pm.ik(machine, {"point": point.tolist(), "euler": euler.tolist()})
        expected, _ = numpy_leg_values(point, euler, convention)
        assert q.shape == (6,)
        assert np.allclose(q, expected, atol=1e-10, rtol=0)


def test_fk_of_ik_is_the_pose(machine):
    convention = machine.problem.platform.euler
    for k, (point, euler) in enumerate(zip(*random_poses(convention, 3, seed=2))):
        pose = {"point": point.tolist(), "euler": euler.tolist()}
        state = casadi_pm.fk(machine, casadi_pm.ik(machine, pose), near=pose)
        assert np.allclose(state.point, point, atol=1e-9, rtol=0)
        assert np.allclose(state.euler, euler, atol=1e-9, rtol=0)
        assert np.allclose(state.rotation, rotation(tuple(euler), convention), atol=1e-9, rtol=0)
        assert state.modes >= 2  # a hexapod has several assembly modes: the one asked for was chosen
        # and every mode found closes the legs at q (the NumPy formula applied to its pose)
        for mode in machine.modes(state.q) if k == 0 else ():
            assert np.allclose(numpy_leg_values(mode.point, mode.euler, convention)[0], state.q, atol=1e-9)


def test_fk_without_near_follows_the_problems_mode_rule():
    """Without ``near``: the mode nearest ``assembly.platform_point`` if the problem gives it,
    else the best-conditioned one (the analysis's first-pose rule)."""
    data = problem_data("zyx")
    point, euler = np.array([0.03, -0.02, 1.05]), np.array([0.05, -0.1, 0.08])
    q, _ = numpy_leg_values(point, euler, "zyx")
    plain = casadi_pm.Machine(data, codegen=False)
    modes = plain.modes(q)
    assert casadi_pm.fk(plain, q).condition == min(mode.condition for mode in modes)
    data["assembly"] = {"platform_point": [0, 0, 1]}
    state = casadi_pm.fk(casadi_pm.Machine(data, codegen=False), q)
    assert np.allclose(state.point, point, atol=1e-9) and np.allclose(state.euler, euler, atol=1e-9)


def test_geometric_jacobian_is_the_rotation_rate(machine):
    """omega^ = dR/dt R^T: central differences of R along each q_i (Newton from the state, the
    closure only), and the legs' screw rows dq = [u_k, (c_k - P) x u_k] (v_P, omega), inverted."""
    convention = machine.problem.platform.euler
    points, eulers = random_poses(convention, 2, seed=3)
    kin, p = machine.analyzer.kin, machine.design
    for point, euler in zip(points, eulers):
        state = machine.ik_state({"point": point.tolist(), "euler": euler.tolist()})
        geo = machine.jacobian(state, kind="geometric")
        eul = machine.jacobian(state, kind="euler")
        assert np.array_equal(geo[:3], eul[:3])
        h = 1e-6
        for i in range(6):
            dq = h * np.eye(6)[i]
            ends = [kin.solve_fk(state.q + s * dq, p, state.theta) for s in (1, -1)]
            (p_plus, r_plus), (p_minus, r_minus) = (kin.pose(c.theta, c.q, p)[:2] for c in ends)
            w = (r_plus - r_minus) / (2 * h) @ state.rotation.T
            assert np.allclose(w, -w.T, atol=1e-7)
            assert np.allclose(geo[3:, i], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-7)
            assert np.allclose(geo[:3, i], (p_plus - p_minus) / (2 * h), atol=1e-7)
        rot = state.rotation
        r = (PLAT - POINT) @ rot.T  # c_k - P
        legs = point + r - BASE
        u = legs / np.linalg.norm(legs, axis=1)[:, None]
        rows = (1 / SIGNS)[:, None] * np.hstack([u, np.cross(r, u)])  # dq_k per (v_P, omega)
        assert np.allclose(geo, np.linalg.inv(rows), atol=1e-9)
        # the Euler rows are not the angular velocity away from R = I
        assert not np.allclose(geo[3:], eul[3:], atol=1e-3)


def test_jacobian_at_geometric_matches_the_machine():
    data = problem_data("zyx")
    data["poses"] = [{"point": [0.05, 0.02, 1.1], "euler": [0.1, 0.15, -0.1]}]
    m = casadi_pm.Machine(data, codegen=False)
    state = m.ik_state(0)
    assert np.allclose(casadi_pm.jacobian_at(data, pose=0, kind="geometric"), m.jacobian(state, "geometric"))
    assert np.allclose(casadi_pm.jacobian_at(data, pose=0), m.jacobian(state, "euler"))


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda m: casadi_pm.fk(m, [1.0, 1.1]),
            r"q: expected 6 actuator values \(q1, .*of shape \(2,\)",
        ),
        (lambda m: casadi_pm.fk(m, np.ones((2, 3))), r"q: expected 6 .* shape \(2, 3\)"),
        (lambda m: casadi_pm.fk(m, [1, 1, 1, 1, 1, float("nan")]), "q: .*non-finite"),
        (lambda m: casadi_pm.fk(m, "abc"), "q: expected 6 actuator values"),
        (lambda m: casadi_pm.ik(m, {"point": [0, 0]}), r"^pose\.point: "),  # the argument, not poses[0]
        (lambda m: casadi_pm.ik(m, [0, 0, 1]), "pose: expected a platform pose"),
        (lambda m: casadi_pm.ik(m, 1), "pose: expected a pose index 0..0, found 1"),
        (lambda m: m.jacobian(m.ik_state({"point": [0, 0, 1]}), kind="spatial"), "kind: expected one of euler"),
        (lambda m: casadi_pm.fk(m, [1.0] * 6, design={"r": 1}), "design: a Machine has its design"),
    ],
)
def test_bad_arguments_are_one_line_problem_errors(call, message):
    m = casadi_pm.Machine(problem_data("zyx"), codegen=False)
    with pytest.raises(ProblemError, match=message) as info:
        call(m)
    assert "\n" not in str(info.value)
