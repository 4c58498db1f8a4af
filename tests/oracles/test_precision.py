"""Geometric tolerances: the sensitivity Function against finite differences of the exact
kinematics (both front ends), and the first-order error budget against a seeded Monte
Carlo on the exact kinematics, with where the linearisation stops holding.

Measured (semi-regular hexapod, pose P = (0.1, 0.05, 1.1), every constant and the actuator
resolution at f x the mean leg length 1.30, 4000 uniform samples, seed 0):

    f      max |std/sigma - 1|   max nonlinearity   max |vertex/worst - 1|   failed
    1e-5   1.2 %                 0.006 %            0.004 %                  0
    1e-3   1.2 %                 0.57 %             0.44 %                   0
    1e-2   1.2 %                 5.7 %  (Z)         4.0 %                    0
    1e-1   6.9 %                 60 %   (Z)         - (vertices fail)        181

(std/sigma carries the sampling error, ~1/sqrt(2N) = 1.1 %, the same at every f since the
samples are the same standardised draws; the nonlinearity, rms(exact - linear) / sigma on
the same samples, is free of it and grows as f.)  The linearisation stops holding (beyond
5 %) at f = 1e-2 of the leg length.
"""

import numpy as np
import pytest

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model.geometric_errors import error_names
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.numeric.kinematics import Kinematics
from casadi_pm.precision.budget import ErrorBudget
from casadi_pm.precision.montecarlo import MonteCarlo, rotation_vector
from casadi_pm.precision.sensitivity import GeometricSensitivity, geometric_sensitivity_function
from casadi_pm.spec.tolerances import Tolerances, deviation_names
from support import semi_regular_hexapod

POINT = [0.1, 0.05, 1.1]


def _hexapod(**extra):
    return casadi_pm.load_problem(semi_regular_hexapod(poses=[{"point": POINT, "euler": [0.1, 0.0, 0.05]}], **extra))


def _nominal(problem):
    an = Analyzer(problem, codegen=False)
    return an.analyze_design(np.asarray(problem.design_initial, float))[0].configuration


# ----------------------------------------------------------------------------- the problem file


def test_tolerances_section_classes_parameters_and_names():
    p = _hexapod(
        tolerances={
            "classes": {"joint_centres": 2e-5, "platform_joints": 3e-5, "leg_offsets": 1e-5},
            "parameters": {"base_joint_q3.x": 5e-5},
            "distribution": "normal",
            "monte_carlo": {"samples": 10, "seed": 3, "poses": [1]},
        }
    )
    tol = p.tolerances
    assert tol.value("base_joint_q3.x") == 5e-5  # its own entry
    assert tol.value("base_joint_q3.y") == 2e-5  # joint_centres
    assert tol.value("platform_joint_q1.z") == 3e-5  # the more specific class
    assert tol.value("leg_offset_q6") == 1e-5
    assert tol.value("platform_point.x") == 0.0  # no class given
    assert tol.sigma(3e-5) == pytest.approx(1e-5)  # normal: tol = 3 sigma
    assert tol.monte_carlo.poses == (0,) and tol.monte_carlo.seed == 3
    assert len(deviation_names(p.mechanism)) == 6 * 3 * 2 + 6 + 3  # joint centres, leg offsets, P


@pytest.mark.parametrize(
    "section, path, words",
    [
        ({"parameters": {"base_joint_q7.x": 1e-5}}, "tolerances.parameters.base_joint_q7.x", "leg_offset_<k>"),
        ({"classes": {"dh_a": 1e-5}}, "tolerances.classes.dh_a", "base_joints"),
        ({"classes": {"leg_offsets": -1}}, "tolerances.classes.leg_offsets", ">= 0"),
        ({"distribution": "triangular"}, "tolerances.distribution", "uniform or normal"),
        ({"monte_carlo": {"poses": [2]}}, "tolerances.monte_carlo.poses[0]", "1..1"),
        ({"sigma": 1}, "tolerances.sigma", "allowed here"),
    ],
)
def test_tolerances_errors_name_the_key(section, path, words):
    with pytest.raises(ProblemError) as exc:
        _hexapod(tolerances=section)
    assert exc.value.path == path and words in str(exc.value)


def test_robust_objective_needs_tolerances():
    with pytest.raises(ProblemError) as exc:
        _hexapod(objective={"kind": "robust"})
    assert exc.value.path == "objective.kind"


# ----------------------------------------------------------------------------- dX/de by finite differences


def _fd_check(problem, conf, columns, h):
    """Central differences of the exact FK of the perturbed machine, one deviation (and one
    actuator) at a time, against ``geometric_sensitivity``."""
    fn, names = geometric_sensitivity_function(problem)
    assert fn.name() == "geometric_sensitivity" and fn.name_in() == ["theta", "q", "p_ext"]
    assert fn.name_out() == ["dX_de", "dX_dq"] and names == error_names(problem)
    sens = GeometricSensitivity(problem)
    kin = Kinematics(sens.functions, codegen=False)
    p0 = np.concatenate([problem.design_initial, np.zeros(len(names))])
    a, j = (np.asarray(m) for m in fn(conf.theta, conf.q, p0))

    def pose(q, p):
        c = kin.solve_fk(q, p, conf.theta)
        return kin.pose(c.theta, q, p)[:2]

    def diff(plus, minus):
        return np.concatenate([(plus[0] - minus[0]) / (2 * h), rotation_vector(plus[1] @ minus[1].T) / (2 * h)])

    for col in columns:
        dp = np.zeros_like(p0)
        dp[len(problem.design) + col] = h
        fd = diff(pose(conf.q, p0 + dp), pose(conf.q, p0 - dp))
        assert np.max(np.abs(fd - a[:, col])) < 1e-6 * max(1.0, np.max(np.abs(a[:, col]))), names[col]
    for k in range(len(conf.q)):
        dq = np.zeros_like(conf.q)
        dq[k] = h
        fd = diff(pose(conf.q + dq, p0), pose(conf.q - dq, p0))
        assert np.max(np.abs(fd - j[:, k])) < 1e-6 * max(1.0, np.max(np.abs(j[:, k])))
    return a


def test_sensitivity_matches_finite_differences_hexapod():
    p = _hexapod()
    a = _fd_check(p, _nominal(p), range(len(error_names(p))), 1e-6)
    names = error_names(p)
    # P moves one for one with a platform-point offset rotated by R (point P = t + R (p + e))
    block = a[:3, [names.index(f"platform_point.{x}") for x in "xyz"]]
    assert np.allclose(block @ block.T, np.eye(3), atol=1e-12)


def test_sensitivity_matches_finite_differences_paper_example():
    p = casadi_pm.load_problem("problems/paper_example.yaml")
    names = error_names(p)
    cols = np.random.default_rng(0).choice(len(names), 40, replace=False)  # every field kind is drawn
    assert {names[c].rsplit(".", 1)[1] for c in cols} >= {"theta", "s", "a", "alpha"}
    a = _fd_check(p, _nominal(p), cols, 1e-6)
    assert np.count_nonzero(np.abs(a) > 1e-9) > 100  # not a trivially zero sensitivity


# ----------------------------------------------------------------------------- budget against Monte Carlo

LADDER = (1e-5, 1e-3, 1e-2, 1e-1)


def _every_constant(scale):
    return Tolerances(classes={"joint_centres": scale, "leg_offsets": scale, "platform_point": scale})


def test_budget_agrees_with_monte_carlo_and_says_where_linearisation_ends():
    p = casadi_pm.load_problem(semi_regular_hexapod(poses=[{"point": POINT}]))
    conf = _nominal(p)
    leg = float(np.mean(np.abs(conf.q)))
    sens = GeometricSensitivity(p)
    table = {}
    mc = None
    for f in LADDER:
        b = ErrorBudget(p, sensitivity=sens, tolerances=_every_constant(f * leg), actuator_resolution=f * leg)
        mc = MonteCarlo(b, codegen=False) if mc is None else mc
        mc.budget = b
        r = mc.run(conf, p.design_initial, 4000, seed=0)
        table[f] = r
        print(
            f"f={f:g}: std/sigma-1 {np.round(100 * r.std_rel_error, 2)} %, nonlinearity "
            f"{np.round(100 * r.nonlinearity, 3)} %, vertex {np.round(100 * r.vertex_rel_error, 3)} %, "
            f"failed {r.failed}"
        )
    small = table[1e-5]
    # the done criterion: at 1e-5 of the leg length the linear sigma is the MC std within 5 % per axis
    assert small.failed == 0 and small.samples == 4000
    assert np.all(np.abs(small.std_rel_error) < 0.05)
    assert np.all(small.nonlinearity < 1e-3)  # the MC and the linear prediction agree sample by sample
    assert np.all(np.abs(small.vertex_rel_error) < 1e-3)  # the worst case is reached at its vertex
    assert np.all(small.max_abs <= small.budget.worst)  # no sample beyond the first-order worst case
    # the sampling error is that of the draws, the same at every scale until the nonlinearity shows
    assert np.allclose(table[1e-3].std_rel_error, small.std_rel_error, atol=2e-3)
    # the nonlinearity grows in proportion to the tolerances: ~100x from 1e-5 to 1e-3, ~10x to 1e-2
    worst_nl = {f: float(np.max(r.nonlinearity)) for f, r in table.items()}
    assert 50 < worst_nl[1e-3] / worst_nl[1e-5] < 200
    assert 5 < worst_nl[1e-2] / worst_nl[1e-3] < 20
    # where the linearisation stops holding: the first tolerance whose discrepancy exceeds 5 %
    beyond = [f for f in LADDER if worst_nl[f] > 0.05]
    assert beyond[0] == 1e-2, worst_nl
    assert worst_nl[1e-3] < 0.01  # 1e-3 of the leg length is still linear to 1 %
    assert table[1e-1].failed > 0 or worst_nl[1e-1] > 0.3  # far beyond: machines that do not assemble


def test_normal_distribution_sigma_is_a_third():
    p = casadi_pm.load_problem(semi_regular_hexapod(poses=[{"point": POINT}]))
    conf = _nominal(p)
    tol = Tolerances(distribution="normal", classes={"joint_centres": 3e-5})
    b = ErrorBudget(p, tolerances=tol, actuator_resolution=1e-12)
    r = MonteCarlo(b, codegen=False).run(conf, p.design_initial, 4000, seed=1)
    assert np.all(np.abs(r.std_rel_error) < 0.05)
    pb = r.budget
    # normal: sigma = tol / 3 for every joint centre, nothing else uncertain (plain NumPy)
    assert np.allclose(pb.sigma_geometric, np.sqrt((pb.dX_de**2) @ ((pb.tol > 0) * 1e-5**2)), rtol=1e-12)


# ----------------------------------------------------------------------------- the result, report and figure


def test_result_report_and_figure(tmp_path, monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    tol = {"classes": {"joint_centres": 2e-5, "leg_offsets": 1e-5}, "monte_carlo": {"samples": 500, "seed": 0}}
    data = semi_regular_hexapod(
        poses=[], workspace={"grid": {"x": [-0.1, 0.1, 3], "y": [-0.1, 0.1, 3], "z": [1.1, 1.1, 1]}}, tolerances=tol
    )
    result = casadi_pm.analyze(data, outdir=tmp_path)
    pr = result.precision["initial"]
    assert len(pr.poses) == 9 and len(pr.monte_carlo) == 1
    worst = max(pr.poses, key=lambda r: max(r.worst_case[a] for a in "XYZ"))
    assert pr.monte_carlo[0].pose == worst.pose  # the Monte Carlo runs at the worst pose
    # the contributors add up to the worst case and the ranking is by size
    for ax, cons in pr.contributors.items():
        assert [c.worst_case for c in cons] == sorted((c.worst_case for c in cons), reverse=True)
    x = pr.worst_pose["X"]
    assert sum(pr.class_shares["X"].values()) == pytest.approx(1.0)
    row = next(r for r in pr.poses if r.pose == x.pose)
    assert row.worst_case["X"] == pytest.approx(row.worst_case_geometric["X"] + row.worst_case_actuator["X"])
    assert set(pr.tolerances) == {n for n in error_names(casadi_pm.load_problem(data)) if "point" not in n}
    text = (tmp_path / "report.md").read_text()
    assert "## Error budget" in text and "Monte Carlo, initial design" in text
    assert (tmp_path / "precision.png").stat().st_size > 10_000
    import json

    js = json.loads((tmp_path / "result.json").read_text())
    assert js["precision"]["initial"]["monte_carlo"][0]["samples"] == 500


@pytest.mark.parametrize("tol, warned", [(2e-5, False), (2e-2, True)])
def test_diagnostics_say_where_the_first_order_budget_fails(monkeypatch, tol, warned):
    """Joint centres at +-20 um: the Monte Carlo agrees, nothing is said; at +-20 mm (about
    1.5 % of the leg length, beyond the 1e-2 where test_budget_agrees_with_monte_carlo_and_says_where_linearisation_ends
    finds more than 5 % nonlinearity) the diagnostics and report.md say not to trust the first order."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = semi_regular_hexapod(
        poses=[{"point": POINT, "euler": [0.1, 0.0, 0.05]}],
        tolerances={"classes": {"joint_centres": tol}, "monte_carlo": {"samples": 400, "seed": 0}},
    )
    result = casadi_pm.analyze(data)
    mc = result.precision["initial"].monte_carlo[0]
    worst = max(mc.nonlinearity.values())
    lines = result.diagnostics.precision_warnings or []
    assert bool(lines) == warned and (worst > 0.05 or mc.failed > 0) == warned
    if warned:
        assert "first-order budget is off by" in " ".join(lines) or "did not assemble" in " ".join(lines)
        from casadi_pm.output import report

        assert "**Error budget:**" in report.render(result, [])
