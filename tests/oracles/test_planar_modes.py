"""Certified assembly modes of the planar families (numeric/planar_fk.py, numeric/planar_modes.py):
every solution of the 3-RPR polynomial, for the 3-RPR itself and for the 3-RRR at fixed crank
angles (a 3-RPR with the elbows as base points), against the independent NumPy polynomial of
tests/planar_3rpr_oracle.py and the ALIAS manual's example."""

import numpy as np
import pytest
from planar_3rpr_oracle import ALIAS_SOLUTIONS, BASE, PLATFORM, SQUARED_LENGTHS, numpy_direct_kinematics
from planar_3rrr_oracle import direct_kinematics, elbows, inverse_kinematics

import casadi_pm
from casadi_pm.numeric import planar_modes
from casadi_pm.numeric.planar_fk import solve_planar_fk

# the irregular 3-RRR of tests/oracles/test_planar_3rrr.py (m, rad)
RRR_BASE = [[0.0, 0.3], [-0.26, -0.12], [0.24, -0.17]]
RRR_PLATFORM = [[0.0, 0.07], [-0.06, -0.03], [0.055, -0.04]]
PROXIMAL, DISTAL = 0.2, 0.17


def test_aliases_example_has_6_complex_and_its_2_real_solutions():
    res = solve_planar_fk(BASE, PLATFORM, SQUARED_LENGTHS)
    assert res.certified and res.n_complex == 6 and res.n_real == 2
    assert np.allclose(sorted(map(tuple, res.poses_real)), sorted(ALIAS_SOLUTIONS), atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_random_3rpr_solutions_are_the_oracles_roots(seed):
    """Scattered geometries (mm-sized): the same 6 complex solutions (as tan(phi/2)) and the
    same real poses as the oracle's sextic."""
    rng = np.random.default_rng(seed)
    base, plat = rng.uniform(-300, 300, (3, 2)), rng.uniform(-80, 80, (3, 2))
    sq = rng.uniform(0.5, 1.5, 3) * 200.0**2
    res = solve_planar_fk(base, plat, sq, seed=seed)
    roots, real = numpy_direct_kinematics(sq, base, plat)
    assert res.certified and res.n_complex == len(roots) == 6
    ours = np.tan(res.poses_complex[:, 2] / 2)
    gap = np.abs(ours[:, None] - roots[None, :]) / (1 + np.abs(roots[None, :]))
    assert np.all(gap.min(axis=0) < 1e-7) and np.all(gap.min(axis=1) < 1e-7)  # the same six, each once
    assert np.allclose(sorted(map(tuple, res.poses_real)), real, atol=1e-6)


def rrr_problem(q):
    return {
        "name": "rrr_modes",
        "model": "planar_3rrr",
        "planar_3rrr": {"base": RRR_BASE, "platform": RRR_PLATFORM, "proximal": PROXIMAL, "distal": DISTAL},
        "poses": [{"q": [float(v) for v in q]}],
        "assembly": {"seed": 1, "starts": 60, "platform_point": [0.02, 0.01, 0.0]},
    }


def test_3rrr_modes_are_certified_and_the_oracles():
    """At fixed crank angles the elbows the tool reads from the template's matrices are the
    oracle's; the analysis says every solution was found (6 complex, certified), its modes
    are exactly the oracle's real poses, and the selected one is the mode nearest the
    platform point."""
    q = inverse_kinematics(RRR_BASE, RRR_PLATFORM, PROXIMAL, DISTAL, (0.02, 0.01, 0.1), [0, 1, 0]).tolist()
    problem = casadi_pm.load_problem(rrr_problem(q))
    base, plat, sq = planar_modes.geometry(problem, q, problem.design_initial)
    assert np.allclose(base, elbows(RRR_BASE, PROXIMAL, q), atol=1e-14)
    assert np.allclose(plat, RRR_PLATFORM, atol=1e-14) and np.allclose(sq, DISTAL**2)
    result = casadi_pm.analyze(problem)
    pose = result.poses[0].initial
    en = pose.enumeration
    assert en["method"] == "polynomial" and en["certified"] and en["complex"] == 6
    modes = sorted((m.platform_point[0], m.platform_point[1], m.euler.phi) for m in pose.modes)
    oracle = direct_kinematics(RRR_BASE, RRR_PLATFORM, PROXIMAL, DISTAL, q)
    assert len(modes) == len(oracle) == en["real"] >= 2
    assert np.allclose(modes, oracle, atol=1e-9)
    nearest = min(pose.modes, key=lambda m: np.hypot(m.platform_point[0] - 0.02, m.platform_point[1] - 0.01))
    assert np.array_equal(pose.selected.platform_point, nearest.platform_point)


def test_3rpr_modes_of_aliases_example_are_certified():
    data = {
        "name": "alias_3rpr",
        "model": "planar_3rpr",
        "planar_3rpr": {"base": BASE, "platform": PLATFORM},
        "poses": [{"q": [float(np.sqrt(v)) for v in SQUARED_LENGTHS]}],
        "assembly": {"seed": 1, "starts": 50},
    }
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    pose = result.poses[0].initial
    assert pose.enumeration["certified"] and pose.enumeration["complex"] == 6
    modes = sorted((m.platform_point[0], m.platform_point[1], m.euler.phi) for m in pose.modes)
    assert np.allclose(modes, sorted(ALIAS_SOLUTIONS), atol=1e-8)


def test_a_degenerate_pose_is_not_certified_and_the_multistart_looks_too():
    """Equilateral base and platform at equal leg lengths (similar triangles): the elimination
    degenerates (det M vanishes at 4 roots), which the record says; the multi-start runs and
    its modes are merged, none lost against the oracle's real poses."""
    r_b, r_p = 10.0, 3.0
    ang = np.radians([90, 210, 330])
    base = np.column_stack([r_b * np.cos(ang), r_b * np.sin(ang)])
    plat = np.column_stack([r_p * np.cos(ang + 0.4), r_p * np.sin(ang + 0.4)])
    res = solve_planar_fk(base, plat, [60.0, 60.0, 60.0])
    assert not res.certified and "degenerate" in res.message
    data = {
        "name": "symmetric_3rpr",
        "model": "planar_3rpr",
        "planar_3rpr": {"base": base.tolist(), "platform": plat.tolist()},
        "poses": [{"q": [float(np.sqrt(60.0))] * 3}],
        "assembly": {"seed": 1, "starts": 100},
    }
    pose = casadi_pm.analyze(casadi_pm.load_problem(data)).poses[0].initial
    assert pose.enumeration["method"] == "polynomial" and not pose.enumeration["certified"]
    assert pose.enumeration["multistart"]["method"] == "multi-start"
    assert len(pose.modes) >= res.n_real


def test_3rpr_error_budget_of_one_base_coordinate_is_the_oracles_derivative():
    """tolerances: on a family (the 3-RPR of ALIAS's example, one tolerance on leg 2's base
    x, the DH field M_2_A.a = -A_2x): the worst case of X, Y and the rotation is |d(x, y,
    phi)/dA_2x| tol, the derivative by central differences of the oracle's pose solver."""
    from planar_3rpr_oracle import numpy_pose

    tol = 1e-3
    data = {
        "name": "alias_budget",
        "model": "planar_3rpr",
        "planar_3rpr": {"base": BASE, "platform": PLATFORM},
        "poses": [{"q": [float(np.sqrt(v)) for v in SQUARED_LENGTHS]}],
        "assembly": {"seed": 1, "starts": 50},
        "tolerances": {"parameters": {"M_2_A.a": tol}, "monte_carlo": {"samples": 50, "seed": 0}},
    }
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    m = result.poses[0].initial.selected
    start = (m.platform_point[0], m.platform_point[1], m.euler.phi)
    h = 1e-6
    moved = []
    for step in (h, -h):
        base = np.array(BASE, float)
        base[1, 0] += step
        moved.append(numpy_pose(np.asarray(SQUARED_LENGTHS), start, base, PLATFORM))
    derivative = (moved[0] - moved[1]) / (2 * h)
    budget = result.precision["initial"].poses[0].worst_case_geometric
    assert budget["X"] == pytest.approx(abs(derivative[0]) * tol, rel=1e-6)
    assert budget["Y"] == pytest.approx(abs(derivative[1]) * tol, rel=1e-6)
    assert budget["rz"] == pytest.approx(abs(derivative[2]) * tol, rel=1e-6)
