"""``payload.leg_mass`` (casadi_pm/precision/leg_masses.py): each leg a point mass at the
midpoint of its joint centres, against NumPy: the midpoints' accelerations by finite differences
in time of the analysed joint centres, their d'Alembert forces by virtual work (dx = dB / 2); in
the statics the legs' weights by the same virtual work, in the natural frequencies the midpoints'
kinetic energy in scipy.linalg.eigh(K, M + M_legs)."""

import numpy as np
import pytest
import scipy.linalg

import casadi_pm
from casadi_pm.errors import ProblemError
from tests.oracles.test_dynamic_forces import _design, _numpy_forces
from tests.oracles.test_dynamics import G, _manoeuvre, _modes, _problem
from tests.support import solve

LEG_MASS = [9.0, 10.0, 11.0, 12.0, 13.0, 14.0]


def _arms(data, mode):
    """SI: a (6 x 6, rows (u_i, r_i x u_i)), the joint centres A, B and P."""
    s = {"m": 1.0, "mm": 1e-3}[data["units"]["length"]]
    base, plat = mode.joint_centres.base * s, mode.joint_centres.platform * s
    point = np.asarray(mode.platform_point) * s
    u = (plat - base) / np.linalg.norm(plat - base, axis=1)[:, None]
    return np.hstack([u, np.cross(plat - point, u)]), base, plat, point


def _numpy_leg_forces(data, result, tag="initial"):
    """(K-2, m) the legs' share of the actuator forces at the interior samples: x_i = (A_i + B_i) / 2,
    a_x by central differences of x_i in time, tau = a^-T sum_i (F_i, r_i x F_i), F_i = m_i (a_x - g) / 2."""
    times = result.dynamics[tag].times
    h = times[1] - times[0]
    ms = _modes(result, tag)
    frames = [_arms(data, m) for m in ms]
    mids = np.array([(base + plat) / 2 for _, base, plat, _ in frames])
    acc = (mids[2:] - 2 * mids[1:-1] + mids[:-2]) / h**2
    out = []
    for k in range(1, len(ms) - 1):
        a, _, plat, point = frames[k]
        f = np.array(LEG_MASS)[:, None] * (acc[k - 1] - G) / 2
        r = plat - point
        out.append(np.linalg.solve(a.T, np.concatenate([f.sum(axis=0), np.cross(r, f).sum(axis=0)])))
    return np.array(out)


def test_leg_masses_against_finite_differences():
    """Along a 41-sample manoeuvre the dynamic forces grow by the legs' share, which agrees with the
    NumPy midpoint model (accelerations by differences of the joint centres, an independent path)
    to the differences' O(h^2): 0.098 % of its largest value (167 N) measured."""
    t, points, euler = _manoeuvre(41)
    data = _problem(points, euler, float(t[-1]))
    massless = casadi_pm.analyze(casadi_pm.load_problem(data)).dynamics["initial"]
    data["payload"] = {**data["payload"], "leg_mass": LEG_MASS}
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.dynamics["initial"]
    ours = (rec.leg_forces - massless.leg_forces)[1:-1]
    ref = _numpy_leg_forces(data, result)
    assert np.abs(ref).max() > 50.0  # N: the legs' share is not negligible here
    assert np.abs(ours - ref).max() < 3e-3 * np.abs(ref).max()
    assert rec.leg_mass == LEG_MASS and "point mass" in rec.method
    # static: the payload's and the legs' weights (virtual work at each sample's joint centres)
    weights = np.array([_numpy_weight_forces(data, m) for m in _modes(result)])
    assert rec.static_leg_forces == pytest.approx(massless.static_leg_forces + weights, rel=1e-10, abs=1e-9)


def _numpy_weight_forces(data, mode):
    """(m,) N: the legs' weights by virtual work, m_i g at x_i = (A_i + B_i) / 2, dx_i = dB_i / 2:
    the force m_i g / 2 at B_i; the actuators balance it, tau = -a^-T sum_i (F_i, r_i x F_i)."""
    a, _, plat, p = _arms(data, mode)
    f = np.array(LEG_MASS)[:, None] * G / 2
    return -np.linalg.solve(a.T, np.concatenate([f.sum(axis=0), np.cross(plat - p, f).sum(axis=0)]))


def test_still_trajectory_adds_the_legs_weight():
    """At rest a leg's share is its weight, half of it at its platform joint: exactly, and the
    static forces (which now carry the legs' weight) are the dynamic ones."""
    point, e = [0.03, -0.02, 1.12], [0.05, -0.04, 0.03]
    data = _problem([point] * 6, [e] * 6, 2.0)
    data["payload"] = {**data["payload"], "leg_mass": LEG_MASS}
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.dynamics["initial"]
    a, _, plat, p = _arms(data, _modes(result)[0])
    f = -np.array(LEG_MASS)[:, None] * G / 2
    extra = np.linalg.solve(a.T, np.concatenate([f.sum(axis=0), np.cross(plat - p, f).sum(axis=0)]))
    massless = casadi_pm.analyze(casadi_pm.load_problem(_problem([point] * 6, [e] * 6, 2.0)))
    assert rec.leg_forces[0] == pytest.approx(massless.dynamics["initial"].static_leg_forces[0] + extra, rel=1e-10)
    assert rec.static_leg_forces[0] == pytest.approx(rec.leg_forces[0], rel=1e-10)


def test_dynamic_limit_with_leg_masses_binds_in_mm():
    """In millimetres (the legs' Omega scaled by L in the dimensionless NLP): with leg masses and
    max_leg_force 4 % below the free optimum's worst dynamic force, the optimum's reported dynamic
    forces reach the limit within 1e-6 and stay within it; the NumPy payload + midpoint model agrees
    with them to the differences' O(h^2) at the interior samples."""
    data = _design("mm")
    data["payload"] = {**data["payload"], "leg_mass": LEG_MASS}
    free, _ = solve(casadi_pm.load_problem(data))
    assert free.solver.success
    limit = 0.96 * float(np.abs(free.dynamics["final"].leg_forces).max())
    data["constraints"] = {"max_leg_force": limit}
    result, _ = solve(casadi_pm.load_problem(data))
    assert result.solver.success
    rec = result.dynamics["final"]
    assert limit * (1 - 1e-6) <= np.abs(rec.leg_forces).max() <= limit * (1 + 1e-6)
    assert not [v for v in result.diagnostics.final_violations if v.kind == "max_leg_force"]
    ref = _numpy_forces(data, result, "final")[1:-1] + _numpy_leg_forces(data, result, "final")
    assert np.abs(rec.leg_forces[1:-1] - ref).max() < 1e-2 * limit


@pytest.mark.parametrize(
    "patch, path",
    [
        ({"leg_mass": -1.0}, "payload.leg_mass"),
        ({"leg_mass": [1.0, 2.0]}, "payload.leg_mass"),
    ],
)
def test_bad_leg_mass_names_the_key(patch, path):
    t, points, euler = _manoeuvre(8)
    data = _problem(points, euler, float(t[-1]))
    data["payload"] = {**data["payload"], **patch}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path.startswith(path)


def _numpy_statics(data, mode):
    """SI NumPy, the legs' share alone: (leg forces (m,), deflection (6,) of P, K, M_legs) by virtual
    work; M_legs from the midpoints' kinetic energy, sum_i m_i |v_B_i / 2|^2 / 2 = v^T M_legs v / 2
    with v_B_i = T_i (dP, w), T_i = [I, -[r_i]x]."""
    a, base, plat, p = _arms(data, mode)
    k = data["stiffness"]["leg"]["E"] * data["stiffness"]["leg"]["area"] / np.linalg.norm(plat - base, axis=1)  # N/m
    f = _numpy_weight_forces(data, mode)
    dx = np.linalg.solve(a, -f / k)
    stiff = a.T @ np.diag(k) @ a
    m_legs = np.zeros((6, 6))
    for m, r in zip(LEG_MASS, plat - p):
        t = np.hstack([np.eye(3), -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])])
        m_legs += m * (t / 2).T @ (t / 2)
    return f, dx, stiff, m_legs


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_leg_masses_in_the_statics_and_the_frequencies(unit):
    """Without a trajectory (poses only) the legs' weights add to the static leg forces and to the
    deflection exactly what NumPy's virtual work gives, and the natural frequencies are
    scipy.linalg.eigh(K, M + M_legs) with M_legs from the midpoints' kinetic energy (m and mm)."""
    from tests.oracles.test_stiffness import _virtual_work

    s = {"m": 1.0, "mm": 1000.0}[unit]
    rng = np.random.default_rng(5)
    data = _problem(*_manoeuvre(8)[1:], 1.0, unit)
    del data["workspace"]
    data["stiffness"] = {"leg": {"E": 2.1e11, "area": 1.0e-4}}  # SI as written: E A in N
    data["poses"] = [
        {
            "point": [float(v) * s for v in (rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 1.1)],
            "euler": [0.1, -0.05, 0.08],
        }
        for _ in range(4)
    ]
    massless = casadi_pm.analyze(casadi_pm.load_problem(data)).loads["initial"]
    data["payload"] = {**data["payload"], "leg_mass": LEG_MASS}
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.loads["initial"]
    scale = np.array([s, s, s, 1, 1, 1])  # deflection: length unit, rad
    for k, mode in enumerate(_modes(result)):
        f, dx, stiff, m_legs = _numpy_statics(data, mode)
        assert np.abs(f).max() > 20.0  # N: the legs' weight is not negligible
        assert rec.leg_forces[k] == pytest.approx(massless.leg_forces[k] + f, rel=1e-10, abs=1e-9)
        assert rec.deflection[k] == pytest.approx(massless.deflection[k] + dx * scale, rel=1e-9, abs=1e-15)
        mass = _virtual_work({**data, "load": {"force": [0, 0, 0]}}, mode)[3]
        hz = np.sqrt(scipy.linalg.eigh(stiff, mass + m_legs, eigvals_only=True)) / (2 * np.pi)
        assert rec.first_frequencies_hz[k] == pytest.approx(hz[0], rel=1e-9)
        assert hz[0] < massless.first_frequencies_hz[k]  # heavier: lower


def test_min_frequency_with_leg_masses_binds_on_the_heavier_mass_matrix():
    """The NLP's frequency rows carry the legs' m_i / 4 at each platform joint: with min_frequency
    just below the start's first frequency of the legged model (scipy.linalg.eigh(K, M + M_legs)),
    the compliance optimum binds it there within 1e-5, while the massless model's frequency at the
    same design stays above (the legs lower it)."""
    from tests.oracles.test_frequency import _design_problem
    from tests.oracles.test_stiffness import _virtual_work, modes

    data = _design_problem()
    data["payload"] = {**data["payload"], "leg_mass": LEG_MASS}

    def legged(mode):
        _, _, stiff, mass = _virtual_work(data, mode)
        m_legs = _numpy_statics({**data, "stiffness": {"leg": {"E": 1.0, "area": 1.0}}}, mode)[3]
        return np.sqrt(scipy.linalg.eigh(stiff, mass + m_legs, eigvals_only=True)[0]) / (2 * np.pi), np.sqrt(
            scipy.linalg.eigh(stiff, mass, eigvals_only=True)[0]
        ) / (2 * np.pi)

    start = casadi_pm.analyze(casadi_pm.load_problem(data))
    f_min = 0.99 * min(legged(m)[0] for m in modes(start))
    case = {**data, "constraints": {"min_frequency": f_min}}
    result, _ = solve(casadi_pm.load_problem(case))
    assert result.solver.success
    firsts = [legged(m) for m in modes(result, "final")]
    assert f_min * (1 - 1e-8) <= min(f for f, _ in firsts) <= f_min * (1 + 1e-5)
    assert min(f for _, f in firsts) > f_min * (1 + 1e-3)  # massless: above, the legs bind it
