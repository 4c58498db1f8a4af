"""The exchange (active-pose) solve (casadi_pm/design/exchange.py) finds the full NLP's optimum.

Oracles: the full NLP on every pose (``solver.exchange: never``), and the objective
recomputed in plain NumPy from the leg geometry: for a UPS hexapod with q_k the leg
length, dq_k = u_k . (dP + dw x r_k) (u_k the unit leg vector, r_k the platform joint
relative to P), so the rows X, Y, Z of dX/dq are the first three rows of the inverse of
the 6 x 6 matrix of rows [u_k, r_k x u_k]; this does not touch the CasADi Jacobian.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm.api import load_problem
from casadi_pm.design import exchange
from casadi_pm.design.optimize import optimize_design
from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import problem_from_dict

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "problems" / "hexapod_workspace.yaml"


def _with_exchange(problem, mode):
    return dataclasses.replace(problem, solver=dataclasses.replace(problem.solver, exchange=mode))


def _solve(problem):
    analyzer = Analyzer(problem)
    initial = analyzer.analyze_design(np.asarray(problem.design_initial, float))
    return analyzer, optimize_design(problem, analyzer, initial, quiet=True)


def _numpy_objective(problem, analyzer, outcome):
    """max over every pose of |dX/dq|, |dY/dq|, |dZ/dq| from the leg geometry alone."""
    assert tuple(problem.objective.rows) == ("X", "Y", "Z")
    design = outcome.design
    worst = 0.0
    for pa, pose in zip(outcome.final_poses, problem.poses):
        conf = pa.configuration
        _, _, _, base, plat = analyzer.kin.pose(conf.theta, conf.q, design)
        base, plat = np.asarray(base, float), np.asarray(plat, float)
        legs = plat - base
        u = legs / np.linalg.norm(legs, axis=1)[:, None]
        np.testing.assert_allclose(np.linalg.norm(legs, axis=1), conf.q, atol=1e-9)  # q is the leg length
        r = plat - np.asarray(pose.point, float)
        inverse = np.hstack([u, np.cross(r, u)])
        worst = max(worst, float(np.max(np.abs(np.linalg.inv(inverse)[:3]))))
    return worst


def _same_mechanism(d1, d2, rtol):
    """Designs equal, or equal modulo the semi-regular layout's mirror s -> 2 pi / 3 - s."""
    mirrored = np.array([d2[0], 2 * math.pi / 3 - d2[1], 2 * math.pi / 3 - d2[2]])
    return np.allclose(d1, d2, rtol=rtol, atol=rtol) or np.allclose(d1, mirrored, rtol=rtol, atol=rtol)


def _orientation_grid(constrained=False):
    """3 x 3 x 2 points x 8 orientations (every Euler angle +-0.1 rad) = 144 poses, bare:
    the start's worst poses are not all the optimum's, so the exchange needs rounds.
    ``constrained``: with every constraint kind of the shipped file (cones, clearance,
    interference, strokes), cones and strokes widened to 50 deg and [0.8, 2.0] m: at the
    shipped 40 deg and [0.9, 1.9] m no design of a 4 x 5 x 5 grid over the design box
    meets the orientation workspace's cones and strokes (best: cones 12 %, strokes 6 %
    beyond), and IPOPT says Infeasible_Problem_Detected."""
    with open(SHIPPED) as fh:
        data = yaml.safe_load(fh)
    a = (-0.1, 0.1)
    ors = [[x, y, z] for x in a for y in a for z in a]
    data["workspace"] = {"grid": {"x": [-0.2, 0.2, 3], "y": [-0.2, 0.2, 3], "z": [1.0, 1.3, 2]}, "orientations": ors}
    if constrained:
        data["constraints"]["stroke"] = [[0.8, 2.0]] * 6
        for end in ("base", "platform"):
            data["constraints"]["joint_cones"][end]["max_angle_deg"] = 50
    else:
        for key in ("joint_cones", "leg_clearance"):
            data["constraints"].pop(key, None)
    data["name"] = "orientations_144" + ("_constrained" if constrained else "")
    return problem_from_dict(data)


@pytest.mark.parametrize("which", ["shipped", "orientations", "orientations_constrained"])
def test_exchange_finds_the_full_optimum(which):
    if which == "shipped":
        problem = load_problem(SHIPPED)
    else:
        problem = _orientation_grid(constrained=which == "orientations_constrained")
    analyzer, ex = _solve(_with_exchange(problem, "always"))
    _, full = _solve(_with_exchange(problem, "never"))
    assert ex.solution.success and full.solution.success, (ex.solution.status, full.solution.status)
    assert ex.exchange and full.exchange is None
    if which == "orientations_constrained":
        # two local optima (measured: 1.02169 by exchange, 1.03902 whole): the exchange's is
        # at least as good and feasible at every pose by the checks report.md makes
        from casadi_pm.results.start_check import start_violations

        assert ex.objective <= full.objective * (1 + 1e-6), (ex.objective, full.objective)
        assert start_violations(problem, analyzer, ex.final_poses, ex.design) == []
    else:
        assert abs(ex.objective - full.objective) <= 1e-6 * full.objective, (ex.objective, full.objective)
        assert _same_mechanism(ex.design, full.design, 1e-5), (ex.design, full.design)
    # the reported objective is the max over EVERY pose, recomputed independently
    assert abs(_numpy_objective(problem, analyzer, ex) - ex.objective) <= 1e-9 * ex.objective
    assert len(ex.final_poses) == problem.n_poses
    assert ex.solution.iterations == sum(r.iterations for r in ex.exchange)
    last = ex.exchange[-1]
    assert last.added == [] and last.poses < problem.n_poses
    if which == "orientations":  # the start's worst poses were not all: a second round was needed
        assert len(ex.exchange) >= 2 and ex.exchange[0].added
        assert ex.exchange[1].poses == ex.exchange[0].poses + len(ex.exchange[0].added)


def test_rounds_reach_result_json_and_report(tmp_path):
    import json

    import casadi_pm

    result = casadi_pm.optimize(load_problem(SHIPPED), outdir=tmp_path / "out", quiet=True, plots=False)
    assert result.converged
    saved = json.loads((tmp_path / "out" / "result.json").read_text())
    rounds = saved["solver"]["exchange"]
    assert rounds and rounds[-1]["added"] == []
    assert saved["solver"]["iterations"] == sum(r["iterations"] for r in rounds)
    assert "Solved by exchange" in (tmp_path / "out" / "report.md").read_text()


def test_a_pose_outside_the_subset_violating_its_stroke_is_added():
    """A subset of the ten poses with the shortest longest leg; the stroke's upper limit is
    lowered between the longest leg of the outside poses and the next longest: those poses
    violate their stroke and the candidates put them first."""
    from casadi_pm.design.pose_block import PoseBlock

    problem = load_problem(SHIPPED)
    analyzer = Analyzer(problem)
    p0 = np.asarray(problem.design_initial, float)
    poses = analyzer.analyze_design(p0)
    block = PoseBlock(problem, analyzer.functions)
    longest = np.array([np.max(pa.configuration.q) for pa in poses])
    by_length = list(np.argsort(longest))
    subset = sorted(int(k) for k in by_length[:10])
    top = longest[by_length[-1]]
    runner_up = max(v for v in longest if v < top - 1e-6)  # the grid's mirror images tie for the longest
    upper = (top + runner_up) / 2
    violators = {int(k) for k in np.where(longest > upper)[0]}
    assert violators and not violators & set(subset)
    stroke = tuple((lo, upper) for lo, _ in problem.constraints.stroke)
    tight = dataclasses.replace(problem, constraints=dataclasses.replace(problem.constraints, stroke=stroke))
    order, *_ = exchange._candidates(tight, analyzer, block, p0, poses, subset, exchange.EXCHANGE_RTOL)
    assert set(order[: len(violators)]) == violators, (order[:5], violators)
    # with the shipped stroke it violates nothing: it comes (if at all) only by its objective entries
    ent = exchange.pose_maxima(problem, analyzer, block, p0, poses).max(axis=1)
    order, *_ = exchange._candidates(problem, analyzer, block, p0, poses, subset, exchange.EXCHANGE_RTOL)
    beating = [k for k in np.argsort(-ent) if k not in subset and ent[k] > ent[subset].max() * (1 + 1e-4)]
    assert set(order) == {int(k) for k in beating}
    assert np.all(np.diff(ent[order]) <= 0)  # the worst first


def test_the_start_subset_holds_the_pose_nearest_its_stroke():
    """Margins recomputed here: min over the legs of min(q - lo, hi - q) / (hi - lo)."""
    from casadi_pm.design.pose_block import PoseBlock

    problem = load_problem(SHIPPED)
    analyzer = Analyzer(problem)
    p0 = np.asarray(problem.design_initial, float)
    poses = analyzer.analyze_design(p0)
    subset = exchange.start_subset(problem, analyzer, PoseBlock(problem, analyzer.functions), p0, poses)
    lo, hi = np.array(problem.constraints.stroke, float).T
    q = np.array([pa.configuration.q for pa in poses])
    assert int(np.argmin(np.min(np.minimum(q - lo, hi - q) / (hi - lo), axis=1))) in subset
    assert 8 <= len(subset) <= 40, len(subset)


def test_auto_threshold_and_modes():
    problem = load_problem(SHIPPED)  # 100 poses > EXCHANGE_MIN_POSES
    assert exchange.use_exchange(problem)
    assert not exchange.use_exchange(_with_exchange(problem, "never"))
    few = dataclasses.replace(problem, poses=problem.poses[: exchange.EXCHANGE_MIN_POSES])
    assert not exchange.use_exchange(few) and exchange.use_exchange(_with_exchange(few, "always"))


def test_solver_exchange_bad_value_names_the_key():
    with open(SHIPPED) as fh:
        data = yaml.safe_load(fh)
    data["solver"] = {"exchange": "sometimes"}
    with pytest.raises(ProblemError) as err:
        problem_from_dict(data)
    assert "solver.exchange" in str(err.value) and "sometimes" in str(err.value)


def test_rounds_exhausted_is_reported_not_converged(monkeypatch):
    """One round allowed where two are needed: not converged, said, and the objective still
    the max over every pose at the last design."""
    monkeypatch.setattr(exchange, "MAX_ROUNDS", 1)
    problem = _orientation_grid()
    analyzer, out = _solve(_with_exchange(problem, "always"))
    assert out.solution.status == "Exchange_Rounds_Exceeded" and not out.solution.success
    assert len(out.exchange) == 1 and out.exchange[0].added
    assert len(out.final_poses) == problem.n_poses
    assert abs(_numpy_objective(problem, analyzer, out) - out.objective) <= 1e-9 * out.objective
    assert out.objective > out.exchange[0].objective * (1 + exchange.EXCHANGE_RTOL)  # an outside pose beats it


def test_a_stopped_round_reports_closure_errors_only_where_the_nlp_had_them():
    """Stopped by max_iter, the last iterate's closure errors are those of the subset the NLP
    solved; the poses outside were solved again at its design (the trial saw 486 closure
    'violations' of a 29-pose NLP: the outside poses kept the previous design's joints)."""
    from casadi_pm.results import diagnostics

    problem = _with_exchange(load_problem(SHIPPED), "always")
    analyzer = Analyzer(problem)
    initial = analyzer.analyze_design(np.asarray(problem.design_initial, float))
    outcome = optimize_design(problem, analyzer, initial, quiet=True, max_iter=2)
    assert not outcome.solution.success and outcome.exchange[-1].status == "Maximum_Iterations_Exceeded"
    closure = {
        v.pose
        for v in diagnostics.last_iterate_violations(problem, analyzer.kin, outcome.solution)
        if v.kind == "closure"
    }
    assert 0 < len(closure) <= outcome.exchange[-1].poses < problem.n_poses


def test_a_box_solve_says_its_exchange_paragraph_is_the_last_rounds():
    from casadi_pm.output.report import _exchange_paragraph

    rounds = [{"round": 1, "poses": 24, "iterations": 30, "objective_start": 1.0, "objective": 1.2, "added": []}]
    assert "last of the 3 box rounds" in _exchange_paragraph(rounds, 3)[0]
    assert "box rounds" not in _exchange_paragraph(rounds, 1)[0] and "box rounds" not in _exchange_paragraph(rounds)[0]
