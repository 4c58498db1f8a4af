"""The planar 3-RPR family (model: planar_3rpr, spec/planar_3rpr.py) against ALIAS's example
and an independent NumPy solution of its direct kinematics (tests/planar_3rpr_oracle.py).

ALIAS library manual (J-P. Merlet, INRIA, COPRIN project), the 3-RPR direct kinematics
example: base points A = (0,0), (10,0), (3,10), platform points B = (0,0), (4,0), (2,2),
squared leg lengths 50, 26, 25; exactly two real solutions (x, y, theta):
(5, 5, 0) and (3.369707132, 6.216516219, -0.8067834380).
"""

import numpy as np
import pytest
from planar_3rpr_oracle import (  # the ALIAS literals are cited there
    ALIAS_SOLUTIONS,
    BASE,
    PLATFORM,
    SQUARED_LENGTHS,
    numpy_direct_kinematics,
    numpy_legs,
    numpy_pose,
)

import casadi_pm
from casadi_pm.errors import AssemblyError
from casadi_pm.model import build_model
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import planar_3rpr


def alias_problem(**extra):
    data = {
        "name": "alias_3rpr",
        "model": "planar_3rpr",
        "planar_3rpr": {"base": BASE, "platform": PLATFORM},
        "poses": [{"q": [float(np.sqrt(v)) for v in SQUARED_LENGTHS]}],
        "assembly": {"seed": 1, "starts": 200},
    }
    data.update(extra)
    return data


def test_numpy_oracle_finds_aliases_two_real_solutions():
    """The oracle itself: 6 complex solutions, exactly the two real ones ALIAS gives."""
    roots, real = numpy_direct_kinematics(SQUARED_LENGTHS)
    assert len(roots) == 6
    assert len(real) == 2
    for x, y, phi in real:
        assert np.allclose(np.sum(numpy_legs(x, y, phi) ** 2, axis=1), SQUARED_LENGTHS, atol=1e-9)
    assert np.allclose(real, sorted(ALIAS_SOLUTIONS), atol=1e-8)


def modes_of(problem):
    result = casadi_pm.analyze(problem)
    return sorted(
        (m.platform_point[0], m.platform_point[1], m.euler.phi) for m in result.poses[0].initial.modes
    ), result


@pytest.mark.parametrize("loops", ["declared", "bare"])
def test_analysis_finds_exactly_aliases_two_modes(monkeypatch, loops):
    """The analysis's mode enumeration finds two modes, ALIAS's two real solutions (the
    oracle says there are no others); with bare-list loops the rank check reduces the 12
    equations to the same 6."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = alias_problem()
    if loops == "bare":
        data = planar_3rpr.expand(data)
        data["loops"] = [loop["matrices"] for loop in data["loops"]]
    problem = casadi_pm.load_problem(data)
    model = build_model(problem)
    assert model.closure.numel() == 6
    assert {lab.rsplit(" ", 1)[1] for lab in model.closure_labels} == {"t_x", "t_y", "g_z"}
    modes, result = modes_of(problem)
    _, oracle = numpy_direct_kinematics(SQUARED_LENGTHS)
    assert len(modes) == len(oracle) == 2
    assert np.allclose(modes, oracle, atol=1e-8)
    for m in result.poses[0].initial.modes:
        assert m.loop_product_error < 1e-10  # the dropped equations hold too: every 4x4 product is I
        assert abs(m.platform_point[2]) < 1e-12 and abs(m.euler.psi) < 1e-12 and abs(m.euler.theta) < 1e-12


def test_direct_kinematics_from_different_starts(monkeypatch):
    """Newton from scattered joint values converges to one of the two, and both are reached."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    analyzer = Analyzer(casadi_pm.load_problem(alias_problem()))
    kin, p = analyzer.kin, np.asarray(analyzer.problem.design_initial)
    q = np.sqrt(SQUARED_LENGTHS)
    rng = np.random.default_rng(3)
    found = []
    for _ in range(40):
        try:
            conf = kin.solve_fk(q, p, rng.uniform(-np.pi, np.pi, 6))
        except AssemblyError:
            continue
        point, _, euler = kin.pose(conf.theta, conf.q, p)[:3]
        pose = (point[0], point[1], euler[0])
        assert min(np.max(np.abs(np.subtract(pose, s))) for s in ALIAS_SOLUTIONS) < 1e-8
        found.append(int(np.argmin([np.max(np.abs(np.subtract(pose, s))) for s in ALIAS_SOLUTIONS])))
    assert set(found) == {0, 1}


def test_jacobian_against_finite_differences(monkeypatch):
    """d(X, Y, phi)/d(rho) of each mode against central differences of the NumPy pose
    solver in the leg lengths; the rows outside platform.dof (Z, psi, theta) are zero."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    _, result = modes_of(casadi_pm.load_problem(alias_problem()))
    rho, h = np.sqrt(SQUARED_LENGTHS), 1e-6
    for m in result.poses[0].initial.modes:
        jac = np.asarray(m.jacobian)
        start = (m.platform_point[0], m.platform_point[1], m.euler.phi)
        fd = np.zeros((3, 3))
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            fd[:, i] = (numpy_pose((rho + step) ** 2, start) - numpy_pose((rho - step) ** 2, start)) / (2 * h)
        assert np.allclose(jac[[0, 1, 3], :], fd, atol=1e-6, rtol=1e-6)
        assert np.allclose(jac[[2, 4, 5], :], 0.0, atol=1e-12)


def test_general_geometry_modes_match_the_oracle(monkeypatch):
    """Away from ALIAS's special case (A_1 = B_1 = 0): every real root of the oracle's
    polynomial is a mode of the analysis and no mode is missing or extra."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    base, plat, sq = [[0, 0], [10, 0], [3, 10]], [[1, 0.5], [4, 0], [2, 2]], [40.0, 30.0, 20.0]
    data = alias_problem(planar_3rpr={"base": base, "platform": plat}, poses=[{"q": np.sqrt(sq).tolist()}])
    modes, _ = modes_of(casadi_pm.load_problem(data))
    roots, oracle = numpy_direct_kinematics(sq, base, plat)
    assert len(roots) == 6 and len(oracle) >= 1
    assert len(modes) == len(oracle)
    assert np.allclose(modes, oracle, atol=1e-8)


def test_a_non_finite_iterate_is_vouched_for_as_no_solution(monkeypatch):
    """Newton can run off to inf/NaN (the Delta's multi-start did): the check then reports a
    singular, unsolved configuration instead of failing in the SVD."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    analyzer = Analyzer(casadi_pm.load_problem(alias_problem()))
    p = np.asarray(analyzer.problem.design_initial)
    conf = analyzer.kin.check(np.full(6, np.nan), np.sqrt(SQUARED_LENGTHS), p)
    assert conf.condition == np.inf and not conf.residual < 1e-9
