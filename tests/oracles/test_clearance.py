"""Leg-body clearance (constraints.leg_clearance): the smoothed segment distance against the
NumPy reference and brute force, non-consecutive legs kept apart at an optimum, the
cylinder/rod split, and the input checks."""

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

from casadi_pm import api
from casadi_pm.design import clearance as C
from casadi_pm.design.pose_block import PoseBlock
from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import load_problem, problem_from_dict
from casadi_pm.spec.schema import LegClearance, default_pairs
from support import semi_regular_hexapod, solve

TESTS = Path(__file__).resolve().parents[1]
NON_CONSECUTIVE = TESTS / "problems" / "clearance_non_consecutive.yaml"


@pytest.fixture(autouse=True)
def _no_codegen(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")  # small problems: compiled C is not under test here


def brute_force_distance(p0, p1, q0, q1, n=101, zooms=8):
    """Segment distance by an (s, t) grid zoomed in around its best cell a few times: no formula at all."""
    lo, hi = np.zeros(2), np.ones(2)
    best = np.inf
    for _ in range(zooms):
        s, t = np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)
        P, Q = p0 + s[:, None] * (p1 - p0), q0 + t[:, None] * (q1 - q0)
        d = np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2)
        i, j = np.unravel_index(np.argmin(d), d.shape)
        best = min(best, float(d[i, j]))
        half = 8 * (hi - lo) / (n - 1)  # a window of 16 cells around the best one (long valleys of shallow angles)
        lo, hi = np.maximum(np.array([s[i], t[j]]) - half, 0), np.minimum(np.array([s[i], t[j]]) + half, 1)
    return best


def random_segments(rng, count):
    """Generic, parallel, nearly parallel, crossing and end-to-end segment pairs."""
    out = []
    for i in range(count):
        p0, p1, q0, q1 = rng.normal(size=(4, 3))
        kind = i % 5
        if kind == 1:  # parallel, offset along and across
            q1 = q0 + (p1 - p0) * rng.uniform(0.2, 2)
        elif kind == 2:  # nearly parallel
            q1 = q0 + (p1 - p0) * 0.8 + 1e-4 * rng.normal(size=3)
        elif kind == 3:  # crossing: both pass through one point
            m = p0 + 0.4 * (p1 - p0)
            q0, q1 = m - 0.3 * (q1 - q0), m + 0.6 * (q1 - q0)
        elif kind == 4:  # closest points at the ends (a segment beyond the other)
            q0 = p1 + 0.1 * rng.normal(size=3) + (p1 - p0)
        out.append((p0, p1, q0, q1))
    return out


def test_numpy_reference_against_brute_force():
    rng = np.random.default_rng(11)
    segs = random_segments(rng, 60)
    got = C.segment_distance(*(np.array(x) for x in zip(*segs)))  # vectorised over the 60 pairs
    for (p0, p1, q0, q1), d in zip(segs, got):
        assert d == pytest.approx(brute_force_distance(p0, p1, q0, q1), abs=1e-4)
        assert d <= brute_force_distance(p0, p1, q0, q1) + 1e-12  # the exact minimum is never above a sample


def test_smoothed_distance_within_its_documented_bound():
    """|D - d| <= delta for D = sqrt(d_smooth^2 + (delta/16)^2): the margin the NLP row adds."""
    y, delta = ca.SX.sym("y", 12), ca.SX.sym("delta")
    dist = ca.Function(
        "D", [y, delta], [ca.sqrt(C.smooth_distance2(y[0:3], y[3:6], y[6:9], y[9:12], delta) + (delta / 16) ** 2)]
    )
    rng = np.random.default_rng(5)
    segs = random_segments(rng, 3000)
    exact = C.segment_distance(*(np.array(x) for x in zip(*segs)))
    worst = 0.0
    for (p0, p1, q0, q1), d in zip(segs, exact):
        for dl in (1e-3, 1e-2, 1e-1):
            err = abs(float(dist(np.concatenate([p0, p1, q0, q1]), dl)) - d)
            worst = max(worst, err / dl)
    assert worst <= 1.0
    assert worst > 0.05  # the bound is not vacuous: the smoothing does move the distance near the ends


def test_bound_holds_where_the_line_solution_is_regularised():
    """The regularised line solution costs at most 3 delta/8 of the 15 delta/16 (module docstring):
    check 0 <= d_smooth - d <= 15 delta/16 (NumPy reference) on 40,000 near-parallel pairs at
    angles around sqrt(kappa) = 1.5 delta/|d1| where that cost peaks, crossing points of the
    lines before, on and beyond P, offsets along the common normal from none to 150 delta."""
    y, dl = ca.SX.sym("y", 12), ca.SX.sym("delta")
    dist = ca.Function("d", [y, dl], [ca.sqrt(C.smooth_distance2(y[0:3], y[3:6], y[6:9], y[9:12], dl))])
    rng = np.random.default_rng(3)
    n = 20000
    for delta in (1e-3, 1e-2):
        l1, l2 = rng.uniform(0.3, 2, n), rng.uniform(0.3, 2, n)
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        v = rng.normal(size=(n, 3))
        v -= np.einsum("ij,ij->i", v, u)[:, None] * u
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        th = 1.5 * delta / l1 * np.exp(rng.uniform(-3, 3, n)) * rng.choice([-1, 1], n)
        u2 = np.cos(th)[:, None] * u + np.sin(th)[:, None] * v
        cross = rng.uniform(-2, 3, n)[:, None] * l1[:, None] * u  # where the lines cross (projected)
        normal = delta * np.exp(rng.uniform(-4, 5, n)) * rng.choice([0, 1], n)
        q0 = cross + normal[:, None] * np.cross(u, v) + (rng.uniform(-1.5, 0.5, n) * l2)[:, None] * u2
        p0, p1, q1 = np.zeros((n, 3)), l1[:, None] * u, q0 + l2[:, None] * u2
        exact = C.segment_distance(p0, p1, q0, q1)
        smooth = np.asarray(dist.map(n)(np.concatenate([p0, p1, q0, q1], axis=1).T, delta)).ravel()
        err = (smooth - exact) / delta
        assert err.min() >= -1e-9 and err.max() <= 15 / 16
        assert err.max() > 0.2  # the cases do reach into the band where the bound is spent


def test_rows_conservative_and_split_bodies():
    """Block rows >= 0 imply the NumPy gaps >= clearance, for the cylinder/rod split (4 rows per
    pair), and the split's bodies are where the docstring says."""
    lc = LegClearance(0.01, ((0, 1), (0, 3)), 0.002, cylinder_length=0.7, cylinder_radius=0.03, rod_radius=0.015)
    b, c = np.array([[1.0, 0, 0]]), np.array([[0.2, 0.1, 1.3]])
    (n1, a0, a1, r1), (n2, e0, e1, r2) = C.bodies(lc, b, c)
    assert (n1, n2, r1, r2) == ("cylinder", "rod", 0.03, 0.015)
    assert np.allclose(a1, e0) and np.linalg.norm(a1 - b) == pytest.approx(0.7) and np.allclose(e1, c)
    data = semi_regular_hexapod(
        poses=[{"point": [0.05 * k, -0.03 * k, 1.0 + 0.1 * k], "euler": [2.0 + 0.2 * k, 0, 0]} for k in range(4)],
        constraints={
            "leg_clearance": {
                "cylinder": {"length": 0.7, "radius": 0.03},
                "rod": {"radius": 0.015},
                "clearance": 0.01,
                "pairs": [[1, 2], [1, 4], [2, 4], [4, 6]],
                "smoothing": 0.002,
            }
        },
    )
    problem = problem_from_dict(data)
    an = Analyzer(problem, codegen=False)
    block = PoseBlock(problem, an.functions)
    assert block.n_clearance == 16
    lcp = problem.constraints.leg_clearance
    for r in (0.3, 0.5):
        p = np.array([r])
        for pa, pose in zip(an.analyze_design(p), problem.poses):
            conf = pa.configuration
            _, rot, _, base, plat = an.kin.pose(conf.theta, conf.q, p)
            z = np.concatenate([conf.theta, conf.q, np.zeros(block.nz - len(conf.theta) - len(conf.q))])
            target = np.concatenate([pose.point, np.asarray(rot).ravel(order="F")])
            g = np.asarray(block.constraints(p, z, 0.0, target)).ravel()[block.clearance_rows]
            gaps, labels = C.pair_gaps(lcp, base[None], plat[None])
            assert labels == block.clearance_labels
            need = lcp.clearance + lcp.smoothing  # outside the smoothing, the row's zero is at this gap
            assert np.all(gaps[0][g >= 0] >= lcp.clearance)  # conservative
            # the row is 1 - exp(1 - D/(R + delta)): invert it and compare with the reference distance
            radii = np.array(
                [{"cylinder": 0.03, "rod": 0.015}[a] + {"cylinder": 0.03, "rod": 0.015}[b] for *_, a, b in labels]
            )
            dist = (1 - np.log(1 - g)) * (radii + need)
            assert np.allclose(dist, gaps[0] + radii, atol=lcp.smoothing)


def _gaps(problem, result, tag):
    recs = [getattr(r, tag).selected for r in result.poses]
    base = np.array([m.joint_centres.base for m in recs])
    plat = np.array([m.joint_centres.platform for m in recs])
    gaps, labels = C.pair_gaps(problem.constraints.leg_clearance, base, plat)
    return gaps.min(axis=0), [(k, l) for k, l, *_ in labels]


def test_non_consecutive_legs_kept_apart():
    """Without clearance the optimum (r on its lower bound) overlaps the bodies of legs 4-6, 2-4 and
    2-6; the paper's consecutive pairs do not see it.  With clearance the optimum keeps every pair
    at least 5 mm apart (NumPy reference) and the binding pair is non-consecutive, 4-6."""
    problem = load_problem(NON_CONSECUTIVE)
    consecutive = {frozenset(p) for p in default_pairs(6)}
    free = dataclasses.replace(problem, constraints=dataclasses.replace(problem.constraints, leg_clearance=None))
    res_free, _ = solve(free)
    assert res_free.converged and res_free.design.final["r"] == pytest.approx(0.2, abs=1e-8)
    gap_free, pairs = _gaps(problem, res_free, "final")
    overlapping = {frozenset((k + 1, l + 1)) for (k, l), g in zip(pairs, gap_free) if g < 0}
    assert overlapping == {frozenset((4, 6)), frozenset((2, 4)), frozenset((2, 6))}
    assert not overlapping & {frozenset((k + 1, l + 1)) for k, l in default_pairs(6)}
    assert min(gap_free) == pytest.approx(-0.006454, abs=1e-5)  # 6.5 mm of overlap
    assert all(g > 0.02 for (k, l), g in zip(pairs, gap_free) if frozenset((k, l)) in consecutive)

    res, outcome = solve(problem)
    assert res.converged and outcome.solution.max_violation < 1e-9
    gap, _ = _gaps(problem, res, "final")
    lc = problem.constraints.leg_clearance
    assert np.all(gap >= lc.clearance)  # kept apart, by the independent reference
    worst = int(np.argmin(gap))
    assert {pairs[worst][0] + 1, pairs[worst][1] + 1} == {4, 6}
    # active: the closest points lie inside both legs, where the row is exact up to its margin
    assert gap[worst] == pytest.approx(lc.clearance + lc.smoothing, abs=1e-6)
    assert res.design.final["r"] == pytest.approx(0.5029266, abs=1e-6)
    assert res.objective.final > res_free.objective.final
    # the report's records: the active pairs, their gap, nothing violated
    rec = {tuple(c.pair): c for c in res.constraints.leg_clearance.final.pairs}
    assert rec[(4, 6)].smallest_gap == pytest.approx(gap[worst], abs=1e-12) and rec[(4, 6)].active_poses
    assert {k for k, c in rec.items() if c.active_poses} == {(2, 4), (2, 6), (4, 6)}
    assert not any(c.violated_poses for c in rec.values())
    # the unconstrained optimum as a start is flagged by the diagnostics
    flagged = dataclasses.replace(problem, design=tuple(dataclasses.replace(d, initial=0.2) for d in problem.design))
    diag = api.analyze(flagged).diagnostics
    bad = {v.what for v in diag.initial_violations if v.kind == "clearance"}
    assert bad == {"2-4", "2-6", "4-6"}


@pytest.mark.parametrize(
    "lc, message",
    [
        ({"radius": 0.02}, "constraints.leg_clearance.clearance: required key is missing"),
        ({"radius": 0.02, "clearance": -1}, "constraints.leg_clearance.clearance: expected a distance >= 0"),
        ({"clearance": 0.01}, "constraints.leg_clearance: give exactly one of radius"),
        ({"radius": 0.02, "rod": {"radius": 0.01}, "clearance": 0.01}, "constraints.leg_clearance: give exactly one"),
        ({"rod": {"radius": 0.01}, "clearance": 0.01}, "constraints.leg_clearance.cylinder: required key is missing"),
        (
            {"cylinder": {"length": 0.5}, "rod": {"radius": 0.01}, "clearance": 0.01},
            "constraints.leg_clearance.cylinder.radius: required key is missing",
        ),
        ({"radius": 0, "clearance": 0.01}, "constraints.leg_clearance.radius: expected a positive number"),
        ({"radius": 0.02, "clearance": 0.01, "pairs": "some"}, "constraints.leg_clearance.pairs: expected all or"),
        ({"radius": 0.02, "clearance": 0.01, "pairs": [[1, 1]]}, "constraints.leg_clearance.pairs[0]: expected two"),
        ({"radius": 0.02, "clearance": 0.01, "pairs": [[1, 7]]}, "constraints.leg_clearance.pairs[0]: expected two"),
        (
            {"radius": 0.02, "clearance": 0.01, "pairs": [[1, 2], [2, 1]]},
            "constraints.leg_clearance.pairs[1]: the pair [2, 1] is listed twice",
        ),
        (
            {"radius": 0.02, "clearance": 0.01, "smoothing": 0},
            "constraints.leg_clearance.smoothing: expected a positive",
        ),
    ],
)
def test_bad_clearance_names_the_key_path(lc, message):
    with pytest.raises(ProblemError) as err:
        problem_from_dict(semi_regular_hexapod(poses=[{"q": [1.2] * 6}], constraints={"leg_clearance": lc}))
    assert str(err.value).startswith(message)


def test_defaults():
    p = problem_from_dict(
        semi_regular_hexapod(
            poses=[{"q": [1.2] * 6}], constraints={"leg_clearance": {"radius": 0.02, "clearance": 0.01}}
        )
    )
    lc = p.constraints.leg_clearance
    assert len(lc.pairs) == 15 and not lc.split  # every pair of the six legs
    assert lc.smoothing == pytest.approx(0.02 * (2 * 0.02 + 0.01))


def test_cylinder_and_rod_bodies_at_the_optimum():
    """The same twisted legs as cylinder (12 mm, 0.5 long from the base joint) and rod (8 mm): the
    thinner rods cross, so r needs to grow less than with the 10 mm capsule (0.503), and the binding
    bodies are the rods of legs 4 and 6 (NumPy reference)."""
    data = yaml.safe_load(NON_CONSECUTIVE.read_text())
    data["constraints"]["leg_clearance"] = {
        "cylinder": {"length": 0.5, "radius": 0.012},
        "rod": {"radius": 0.008},
        "clearance": 0.005,
    }
    problem = problem_from_dict(data)
    res, _ = solve(problem)
    assert res.converged
    recs = [r.final.selected for r in res.poses]
    base = np.array([m.joint_centres.base for m in recs])
    plat = np.array([m.joint_centres.platform for m in recs])
    gaps, labels = C.pair_gaps(problem.constraints.leg_clearance, base, plat)
    smallest = gaps.min(axis=0)
    j = int(np.argmin(smallest))
    lc = problem.constraints.leg_clearance
    assert labels[j] == (3, 5, "rod", "rod")
    assert smallest[j] == pytest.approx(lc.clearance + lc.smoothing, abs=1e-6)
    assert np.all(smallest >= lc.clearance)
    assert 0.2 < res.design.final["r"] < 0.5
    assert res.design.final["r"] == pytest.approx(0.3764258, abs=1e-6)
    rec = {tuple(c.pair): c for c in res.constraints.leg_clearance.final.pairs}
    assert rec[(4, 6)].bodies == ["rod", "rod"] and rec[(4, 6)].active_poses


def test_last_iterate_names_cone_and_clearance_violations():
    """IPOPT stopped early (max_iter 1) from a start that violates both: the diagnostics of its
    last iterate list them, re-evaluated from that iterate by the NumPy references."""
    data = yaml.safe_load(NON_CONSECUTIVE.read_text())
    data["design"]["r"]["initial"] = 0.2
    data["constraints"]["joint_cones"] = {"base": {"max_angle_deg": 20}}
    problem = problem_from_dict(data)
    res, outcome = solve(problem, max_iter=1)
    assert not res.solver.success
    last = res.diagnostics.last_iterate_violations
    kinds = {v.kind for v in last}
    assert {"joint_cone", "clearance"} <= kinds
    sol = outcome.solution
    kin = outcome.nlp.functions
    for v in last:
        if v.kind != "joint_cone":
            continue
        k = v.pose - 1
        point, rot, _, base, plat = (np.asarray(x) for x in kin.platform_pose(sol.thetas[k], sol.qs[k], sol.design))
        leg = int(v.what.split()[1]) - 1
        u = plat[leg] - base[leg]
        assert v.value == pytest.approx(np.degrees(np.arccos(u[2] / np.linalg.norm(u))), abs=1e-9)
        assert v.value > 20


PARALLEL = TESTS / "problems" / "clearance_parallel_legs.yaml"


def _tilted_pair_row(axis):
    """The clearance row of two exactly parallel legs 0.3 m apart (1.51 long, offset normal to
    them) as a CasADi function of the tilt phi of leg 2 about its base joint, around ``axis``;
    and the exact row (NumPy distance) of the same geometry."""
    lc = LegClearance(0.01, ((0, 1),), 0.001, radius=0.025)
    base = np.array([[0.0, 0, 0], [0, 0.3, 0]])
    u = np.array([0.2, 0, 1.5])
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    phi = ca.SX.sym("phi")
    tilted = u * ca.cos(phi) + ca.DM(np.cross(k, u)) * ca.sin(phi) + k * (k @ u) * (1 - ca.cos(phi))  # Rodrigues
    plat = ca.vertcat(ca.DM(base[0] + u).T, (ca.DM(base[1]) + tilted).T)
    (row,), _ = C.clearance_rows(lc, ca.DM(base), plat)
    f = ca.Function("row", [phi], [row, ca.gradient(row, phi), ca.hessian(row, phi)[0]])
    need = 2 * lc.radius + lc.clearance + C.margin(lc)

    def exact(x):
        t = u * np.cos(x) + np.cross(k, u) * np.sin(x) + k * (k @ u) * (1 - np.cos(x))
        d = float(C.segment_distance(base[0], base[0] + u, base[1], base[1] + t))
        return 1 - np.exp(1 - np.sqrt(d * d + (lc.smoothing / 16) ** 2) / need), d

    def smooth(x):
        return tuple(float(v) for v in f(x))

    return smooth, exact, lc


@pytest.mark.parametrize("axis", [[0, 1, 0], [1, 0, 0], [0, 0, 1]], ids=["sideways", "towards", "twist"])
def test_row_derivatives_bounded_through_parallel_legs(axis):
    """Exactly parallel legs (issue 20): the old line solution (b f - c e)/(a e - b^2 + 1e-12 a e)
    gave the right row value but a gradient ~1e5-1e6 and a Hessian ~1e19-1e21 w.r.t. a tilt of one
    leg.  Now the row's gradient and Hessian at phi = 0 match central differences of the row
    itself, equal those 1e-10 rad off parallel on either side (continuous), and away from
    parallelism the gradient is that of the exact distance (NumPy, finite differences)."""
    smooth, exact, lc = _tilted_pair_row(axis)
    g0, grad0, hess0 = smooth(0.0)
    assert np.isfinite([g0, grad0, hess0]).all()
    h = 1e-8
    assert grad0 == pytest.approx((smooth(h)[0] - smooth(-h)[0]) / (2 * h), rel=1e-3, abs=1e-6)
    assert hess0 == pytest.approx((smooth(h)[1] - smooth(-h)[1]) / (2 * h), rel=1e-3, abs=1e-3)
    for x in (1e-10, -1e-10):  # continuity through parallelism
        _, grad, hess = smooth(x)
        assert grad == pytest.approx(grad0, rel=1e-3, abs=1e-7)
        assert hess == pytest.approx(hess0, rel=1e-3, abs=1e-3)
    # the value keeps its documented bound at and near parallel
    need = 2 * lc.radius + lc.clearance + C.margin(lc)
    for x in (0.0, 1e-6, -1e-6, 1e-3, -1e-3):
        dist_smooth = (1 - np.log(1 - smooth(x)[0])) * need
        assert abs(dist_smooth - exact(x)[1]) <= lc.smoothing
    # outside the smoothing band the slope is the exact distance's (central differences), up to
    # the smoothing's own 1e-5 (the exact row's slopes here are 0 or ~0.5)
    for x in (3e-3, -3e-3):
        fd = (exact(x + 1e-6)[0] - exact(x - 1e-6)[0]) / 2e-6
        assert smooth(x)[1] == pytest.approx(fd, rel=1e-3, abs=1e-4)


def test_towards_tilt_smooths_the_kink_of_parallel_legs():
    """Tilting leg 2 towards leg 1 moves the closest points from the base ends (phi < 0, distance
    0.3) to the platform ends (phi > 0, distance 0.3 - 1.51 sin(phi)...): the exact row has a kink
    at parallel.  The smoothed slope at phi = 0 lies between the two one-sided exact slopes, and
    across the band the gradient changes by the exact slope jump."""
    smooth, exact, _ = _tilted_pair_row([1, 0, 0])
    h = 1e-7
    left = (exact(0.0)[0] - exact(-h)[0]) / h
    right = (exact(h)[0] - exact(0.0)[0]) / h
    assert abs(left) < 1e-6 and right < -0.4  # the kink
    grad0 = smooth(0.0)[1]
    assert right < grad0 < left
    jump = smooth(2e-3)[1] - smooth(-2e-3)[1]
    exact_jump = (exact(2e-3 + h)[0] - exact(2e-3 - h)[0] - exact(-2e-3 + h)[0] + exact(-2e-3 - h)[0]) / (2 * h)
    assert jump == pytest.approx(exact_jump, rel=0.01)


def test_parallel_legs_design_converges():
    """problems/clearance_parallel_legs.yaml: legs 1-2, 3-4, 5-6 are parallel at every pose for
    every design (checked at the optimum from the joint centres), the clearance has 0.24 m of
    margin; the old row stopped IPOPT at its iteration limit (300).  Now IPOPT succeeds, at the
    design and objective of the same problem without leg_clearance, every gap >= clearance."""
    problem = load_problem(PARALLEL)
    res, outcome = solve(problem)
    assert res.solver.status == "Solve_Succeeded" and res.converged
    free = dataclasses.replace(problem, constraints=dataclasses.replace(problem.constraints, leg_clearance=None))
    res_free, _ = solve(free)
    assert res_free.converged
    assert res.design.final["platform_spacing"] == pytest.approx(res_free.design.final["platform_spacing"], abs=1e-8)
    assert res.objective.final == pytest.approx(res_free.objective.final, rel=1e-9)
    recs = [r.final.selected for r in res.poses]
    base = np.array([m.joint_centres.base for m in recs])
    plat = np.array([m.joint_centres.platform for m in recs])
    legs = plat - base
    for k in (0, 2, 4):
        assert np.abs(legs[:, k] - legs[:, k + 1]).max() < 1e-12  # parallel and equal
    gap, _ = _gaps(problem, res, "final")
    assert np.all(gap >= problem.constraints.leg_clearance.clearance + 0.2)
