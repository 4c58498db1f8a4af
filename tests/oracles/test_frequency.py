"""``constraints.min_frequency`` (casadi_pm/precision/frequency.py) against independent numbers:
scipy.linalg.eigh of the stiffness and mass matrices a plain NumPy virtual-work computation
builds from the joint centres (tests/oracles/test_stiffness.py's ``_virtual_work``)."""

import numpy as np
import pytest
import scipy.linalg

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.precision.frequency import frequency_lambda
from casadi_pm.precision.stiffness import load_model
from tests.oracles.test_stiffness import _hexapod, _random_poses, _virtual_work, modes
from tests.support import solve


def _scipy_frequencies(data, mode):
    """Hz, ascending: scipy's generalised eigenvalues of (K, M) in SI."""
    _, _, stiff, mass = _virtual_work(data, mode)
    return np.sqrt(scipy.linalg.eigh(stiff, mass, eigvals_only=True)) / (2 * np.pi)


def _minors(problem, mode, f_min):
    lm = load_model(problem)
    e = [mode.euler.phi, mode.euler.psi, mode.euler.theta]
    lam = frequency_lambda(f_min, lm.metres)
    plat, point, base = mode.joint_centres.platform, mode.platform_point, mode.joint_centres.base
    out = lm.frequency(mode.jacobian, list(mode.actuators.values()), mode.orientation, e, lam, plat, point, base)
    return np.asarray(out, float).ravel()


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_pivots_against_scipy(unit):
    """At random poses the six NLP rows are the leading principal minors of A = I - lambda S M_q S:
    the last is det A = prod (1 - (f_min / f_i)^2) with f_i from scipy.linalg.eigh(K, M), each the
    NumPy determinant of A's leading block (A built here from scipy's K and M in actuator
    coordinates); all positive for f_min below the first frequency, one negative just above it."""
    scale = {"m": 1.0, "mm": 1000.0}[unit]
    data = _hexapod(unit, scale, poses=_random_poses(np.random.default_rng(17), 4, scale))
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    for mode in modes(result):
        hz = _scipy_frequencies(data, mode)
        for f_min in (0.3 * hz[0], 0.999 * hz[0], 1.001 * hz[0], 0.5 * (hz[1] + hz[2])):
            d = _minors(problem, mode, f_min)
            assert d[-1] == pytest.approx(np.prod(1 - (f_min / hz) ** 2), rel=1e-7)
            a = _a_matrix(data, mode, f_min)
            assert d == pytest.approx([np.linalg.det(a[:i, :i]) for i in range(1, 7)], rel=1e-7, abs=1e-12)
            assert bool(np.all(d > 0)) == (f_min < hz[0])


def _a_matrix(data, mode, f_min):
    """A = I - lambda S J_t^T M J_t S in NumPy (SI) from the joint centres: J_t = a^-1 with a the
    legs' Plucker rows of _virtual_work (dq = a (dP, w)), S = diag(k_i)^-1/2, k_i = E A / L_i."""
    s = {"m": 1.0, "mm": 1e-3}[data["units"]["length"]]
    base, plat = mode.joint_centres.base * s, mode.joint_centres.platform * s
    legs = plat - base
    length = np.linalg.norm(legs, axis=1)
    u = legs / length[:, None]
    a = np.hstack([u, np.cross(plat - np.asarray(mode.platform_point) * s, u)])
    k = data["stiffness"]["leg"]["E"] * np.array(data["stiffness"]["leg"]["area"]) / length
    jt, scale = np.linalg.inv(a), np.diag(1 / np.sqrt(k))
    mass = _virtual_work(data, mode)[3]
    return np.eye(6) - (2 * np.pi * f_min) ** 2 * scale @ jt.T @ mass @ jt @ scale


def _design_problem():
    data = _hexapod(poses=_random_poses(np.random.default_rng(3), 3))
    data["hexapod"]["layout"].update({"platform_radius": "r", "base_spacing": "sb", "platform_spacing": "sp"})
    data["design"] = {
        "r": {"initial": 0.5, "lower": 0.3, "upper": 0.7},
        "sb": {"initial": 0.35, "lower": 0.15, "upper": 1.2},
        "sp": {"initial": 0.4, "lower": 0.15, "upper": 1.2},
    }
    data["objective"] = {"kind": "compliance"}
    return data


def _to_mm(data):
    out = _hexapod("mm", 1000.0, poses=[{**p, "point": [v * 1000 for v in p["point"]]} for p in data["poses"]])
    out["hexapod"]["layout"].update({"platform_radius": "r", "base_spacing": "sb", "platform_spacing": "sp"})
    out["design"] = {**data["design"], "r": {k: v * 1000 for k, v in data["design"]["r"].items()}}
    out["objective"] = data["objective"]
    return out


def test_min_frequency_binds_at_the_optimum():
    """The compliance optimum of three poses lowers the first frequency (31.7 -> 28.0 Hz, scipy);
    with min_frequency halfway the optimum keeps every pose's scipy first frequency >= f_min and
    binds it (within 1e-5 relative at its lowest pose), at a deflection between the free
    optimum's and the start's; the same in millimetres (the dimensionless NLP scales f_min)."""
    data = _design_problem()
    free, _ = solve(casadi_pm.load_problem(data))
    assert free.solver.success
    start_f = min(_scipy_frequencies(data, m)[0] for m in modes(free))
    free_f = min(_scipy_frequencies(data, m)[0] for m in modes(free, "final"))
    assert free_f < 0.95 * start_f  # the unconstrained optimum is below: the constraint can bind
    f_min = 0.5 * (start_f + free_f)
    for case, rel in ((data, 1.0), (_to_mm(data), 1000.0)):  # the objective is a length (mm in the second)
        case = {**case, "constraints": {"min_frequency": f_min}}
        result, _ = solve(casadi_pm.load_problem(case))
        assert result.solver.success
        firsts = [_scipy_frequencies(case, m)[0] for m in modes(result, "final")]
        assert min(firsts) >= f_min * (1 - 1e-8)
        assert min(firsts) <= f_min * (1 + 1e-5)  # active
        assert result.loads["final"].first_frequency_hz == pytest.approx(min(firsts), rel=1e-8)
        assert not [v for v in result.diagnostics.final_violations if v.kind == "min_frequency"]
        assert free.objective.final * rel * (1 - 1e-6) < result.objective.final < free.objective.initial * rel


def test_margins_and_violations_of_min_frequency():
    """The exchange's relative slack is 1 - f_min / f_1 per pose, and the report lists the poses
    whose scipy first frequency is below f_min (a start that violates it)."""
    from casadi_pm.design.exchange import constraint_margins
    from casadi_pm.numeric.analysis import Analyzer

    data = _hexapod(poses=_random_poses(np.random.default_rng(11), 5))
    probe = casadi_pm.analyze(casadi_pm.load_problem(data))
    firsts = np.array([_scipy_frequencies(data, m)[0] for m in modes(probe)])
    f_min = float(np.median(firsts))
    data["constraints"] = {"min_frequency": f_min}
    problem = casadi_pm.load_problem(data)
    analyzer = Analyzer(problem)
    p = np.asarray(problem.design_initial, float)
    margins = constraint_margins(problem, analyzer, analyzer.analyze_design(p), p)
    assert margins["min_frequency"] == pytest.approx(1 - f_min / firsts, rel=1e-8, abs=1e-12)
    result = casadi_pm.analyze(problem)
    low = [v.pose for v in result.diagnostics.initial_violations if v.kind == "min_frequency"]
    assert low == [k + 1 for k in np.nonzero(firsts < f_min * (1 - 1e-9))[0]]
    # report.md says the limit is violated at those poses (it said "binding" of poses far below it)
    from casadi_pm.output.report import render

    report = render(result)
    assert f"BELOW, violated at {len(low)} pose(s): " + ", ".join(map(str, low)) in report
    median_pose = int(np.argmin(np.abs(firsts - f_min))) + 1  # f_min is its frequency: it binds
    assert f"binding within 1e-6 at 1 pose(s): {median_pose})" in report


@pytest.mark.parametrize(
    "patch, path",
    [
        ({"constraints": {"min_frequency": -5}}, "constraints.min_frequency"),
        ({"constraints": {"min_frequency": 2e6}}, "constraints.min_frequency"),
        ({"constraints": {"min_frequency": "fast"}}, "constraints.min_frequency"),
        (
            {"payload": None, "load": {"force": [0, 0, -100]}, "constraints": {"min_frequency": 5}},
            "constraints.min_frequency",
        ),
        ({"stiffness": None, "constraints": {"min_frequency": 5}}, "constraints.min_frequency"),
    ],
)
def test_bad_min_frequency_names_the_key(patch, path):
    data = _hexapod(poses=[{"point": [0, 0, 1.1]}])
    data.update(patch)
    data = {k: v for k, v in data.items() if v is not None}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == path
