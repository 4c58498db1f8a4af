"""``stiffness.joints.k``: the joints' axial compliance in series with each leg (1 / k_eff =
1 / k_leg + 1 / k_joints; casadi_pm/precision/stiffness.py), against the cubic configuration's
textbook stiffness scaled by k_eff and a NumPy virtual-work computation."""

import numpy as np
import pytest
import scipy.linalg

import casadi_pm
from casadi_pm.errors import ProblemError
from tests.oracles.test_stiffness import _hexapod, _random_poses, _virtual_work, cube_legs, loads_of, modes


def test_cubic_configuration_with_joints():
    """Unit legs in series with joints of k = 3: k_eff = 3/4, so K = 3/4 diag(2, 2, 2, 3/2 Hc^2,
    3/2 Hc^2, 6 Hc^2) at the cube's centre (T. Dehaeze's cubic-configuration notes, unit legs)."""
    hc = 0.3
    legs = [{"base": b.tolist(), "platform": p.tolist()} for b, p in cube_legs(hc)]
    problem = casadi_pm.load_problem(
        {
            "name": "cube",
            "model": "hexapod",
            "hexapod": {"leg_type": "SPS", "legs": legs},
            "poses": [{"point": [0, 0, 0]}],
            "stiffness": {"leg": {"k": 1.0}, "joints": {"k": 3.0}},
            "payload": {"mass": 1.0},
        }
    )
    result = casadi_pm.analyze(problem)
    k = loads_of(problem, modes(result)).stiffness[0]
    expected = 0.75 * np.diag([2, 2, 2, 1.5 * hc**2, 1.5 * hc**2, 6 * hc**2])
    assert np.max(np.abs(k - expected)) < 1e-9
    rec = result.loads["initial"]
    assert rec.joint_stiffness == [3.0] * 6
    assert [leg.stiffness_range[0] for leg in rec.legs] == pytest.approx([0.75] * 6, rel=1e-12)


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_series_joints_against_numpy(unit):
    """Random poses, E A / L legs and per-leg joint stiffnesses: the deflection and the natural
    frequencies are the NumPy virtual work's with k_eff = k_leg k_j / (k_leg + k_j) (SI), in
    metres and in mm (k_j written in N/m either way); the leg forces do not change, and the first
    frequency drops at every pose (K_eff <= K in the positive semidefinite order)."""
    scale = {"m": 1.0, "mm": 1000.0}[unit]
    joints = [4e8, 3e8, 5e8, 2.5e8, 6e8, 3.5e8]  # N/m
    data = _hexapod(unit, scale, poses=_random_poses(np.random.default_rng(23), 4, scale))
    rigid = casadi_pm.analyze(casadi_pm.load_problem(data)).loads["initial"]
    data["stiffness"] = {**data["stiffness"], "joints": {"k": joints}}
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    rec = result.loads["initial"]
    leg = data["stiffness"]["leg"]
    for k, mode in enumerate(modes(result)):
        f, _, _, mass = _virtual_work(data, mode)
        s = {"m": 1.0, "mm": 1e-3}[unit]
        base, plat = mode.joint_centres.base * s, mode.joint_centres.platform * s
        point = np.asarray(mode.platform_point) * s
        length = np.linalg.norm(plat - base, axis=1)
        u = (plat - base) / length[:, None]
        a = np.hstack([u, np.cross(plat - point, u)])
        k_leg = leg["E"] * np.array(leg["area"]) / length
        k_eff = k_leg * np.array(joints) / (k_leg + np.array(joints))
        dx = np.linalg.solve(a, -f / k_eff)
        dx_file = np.concatenate([dx[:3] * scale, dx[3:]])
        assert np.allclose(rec.deflection[k], dx_file, rtol=1e-8, atol=1e-9 * np.abs(dx_file).max())
        assert np.allclose(rec.leg_forces[k], rigid.leg_forces[k], rtol=1e-12)
        hz = np.sqrt(scipy.linalg.eigh(a.T @ np.diag(k_eff) @ a, mass, eigvals_only=True)) / (2 * np.pi)
        assert loads_of(problem, [mode]).frequencies[0] == pytest.approx(hz, rel=1e-8)
    assert np.all(rec.first_frequencies_hz < rigid.first_frequencies_hz)  # K_eff < K: every mode softer


@pytest.mark.parametrize(
    "joints, path",
    [
        ({"k": -1.0}, "stiffness.joints.k"),
        ({"k": [1e8, 2e8]}, "stiffness.joints.k"),
        ({"stiffness": 1e8}, "stiffness.joints"),
        ({}, "stiffness.joints"),
    ],
)
def test_bad_joint_stiffness_names_the_key(joints, path):
    data = _hexapod(poses=[{"point": [0, 0, 1.1]}])
    data["stiffness"] = {**data["stiffness"], "joints": joints}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path.startswith(path)
