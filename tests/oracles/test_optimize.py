"""Optimum synthesis (section 3 and 4 of the paper), checked by independent paths."""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from casadi_pm import api
from casadi_pm.design.interference import paper_rule
from casadi_pm.design.objectives import objective_entries
from casadi_pm.spec import load_problem
from support import mode_position_jacobian, solve

TESTS = Path(__file__).resolve().parents[1]


def test_kkt_and_feasibility(paper_run):
    _, result, outcome = paper_run
    sol, nlp = outcome.solution, outcome.nlp
    assert sol.kkt_stationarity < 1e-8
    assert sol.max_violation < 1e-10
    # complementarity, recomputed from g(x) and IPOPT's multipliers: a row carries a
    # multiplier only where it sits on the bound the multiplier's sign names (CasADi's
    # convention: lam_g > 0 presses on ubg, lam_g < 0 on lbg); the slack on the other
    # side times |lam_g| is the complementarity residual, which must vanish
    g = np.asarray(ca.Function("g_at_x", [nlp.x], [nlp.g])(sol.x)).ravel()
    lam = np.asarray(sol.lam_g).ravel()
    slack = np.where(lam > 0, nlp.ubg - g, g - nlp.lbg)
    assert np.max(np.abs(lam) * np.abs(np.where(np.isfinite(slack), slack, 0.0))) < 1e-7
    assert not np.any((np.abs(lam) > 1e-6) & ~np.isfinite(slack))  # no multiplier on a missing bound
    # the epigraph's t (the last variable, f = t) is held by its active rows: the t-row of
    # the Lagrangian's gradient, 1 + lam_g . dg/dt + lam_x(t) = 0, with dg/dt derived here
    dg_dt = np.asarray(ca.Function("dg_dt", [nlp.x], [ca.jacobian(nlp.g, nlp.x)[:, -1]])(sol.x)).ravel()
    assert 1.0 + lam @ dg_dt + np.asarray(sol.lam_x).ravel()[-1] == pytest.approx(0.0, abs=1e-8)
    assert np.count_nonzero(np.abs(lam * dg_dt) > 1e-6) == len(result.objective.active_entries)


def test_true_max_equals_independent_recomputation(paper_run):
    _, result, _ = paper_run
    mode = result.poses[0].final.selected
    assert mode.closure_residual < 1e-10
    independent = np.max(np.abs(mode_position_jacobian(mode)))
    assert result.objective.final == pytest.approx(independent, rel=1e-8)
    assert result.objective.final_epigraph_t == pytest.approx(independent, rel=1e-8)
    assert result.objective.active_entries


def test_local_optimality(paper_run, paper_problem):
    analyzer, result, outcome = paper_run
    sol = outcome.solution
    p_star = np.array(list(result.design.final.values()))
    lo = np.array([d.lower for d in paper_problem.design])
    hi = np.array([d.upper for d in paper_problem.design])
    best = result.objective.final
    d_min = paper_problem.constraints.interference.d_min
    rng = np.random.default_rng(0)
    theta = sol.thetas[0]
    q = np.asarray(paper_problem.poses[0].q)
    tried = 0
    for _ in range(40):
        p = np.clip(p_star + rng.uniform(-1e-3, 1e-3, 3), lo, hi)
        conf = analyzer.kin.solve_fk(q, p, theta)
        _, _, _, base, plat = analyzer.kin.pose(conf.theta, conf.q, p)
        feasible = all(
            not ap or d >= d_min
            for d, ap in (
                paper_rule(base[a], plat[a], base[b], plat[b]) for a, b in paper_problem.constraints.interference.pairs
            )
        )
        if feasible:
            tried += 1
            jac = analyzer.kin.jacobian(conf.theta, conf.q, p)
            value = np.max(np.abs(objective_entries(jac, paper_problem.objective, paper_problem.load)))
            assert value >= best * (1 - 1e-9)
    assert tried >= 10


def test_interference_constraint_active_when_needed():
    on, _ = solve(load_problem(TESTS / "problems" / "interference_active.yaml"))
    off, _ = solve(load_problem(TESTS / "problems" / "interference_active_off.yaml"))
    assert on.converged and off.converged
    # without the constraint some pair violates the paper's rule; with it none does and one is active
    viol = [r for r in off.constraints.interference.final[0] if r.rule_applies and r.distance < 0.1]
    assert viol
    rows = on.constraints.interference.final[0]
    assert all(r.satisfied for r in rows)
    assert any(r.rule_applies and abs(r.distance - 0.1) < 1e-7 for r in rows)
    assert on.objective.final > off.objective.final + 1e-3


def test_force_objective_against_statics():
    """max |F_i| equals an independent static balance of the legs (section 3, eq. 7)."""
    problem = load_problem(TESTS / "problems" / "force_objective.yaml")
    result, _ = solve(problem)
    assert result.converged
    for tag in ("initial", "final"):
        mode = getattr(result.poses[0], tag).selected
        base, plat = np.asarray(mode.joint_centres.base), np.asarray(mode.joint_centres.platform)
        point = np.asarray(mode.platform_point)
        q = np.array(list(mode.actuators.values()))
        # leg k pushes the platform with f_k u_k; equilibrium with the load W at P:
        # sum f_k u_k + W = 0, sum (c_k - P) x f_k u_k = 0
        u = (plat - base) / np.linalg.norm(plat - base, axis=1)[:, None]
        a = np.vstack([u.T, np.cross(plat - point, u).T])
        f = np.linalg.solve(a, -np.array([-1.0, 0, 0, 0, 0, 0]))
        # virtual work on the platform: sum f_k dL_k + W . dP = 0 with dL_k = sign(q_k) dq_k, and
        # eq. (7) reads sum F_k dq_k + W . dP = 0, hence F_k = sign(q_k) f_k
        forces = np.sign(q) * f
        assert np.allclose(mode.driving_forces, forces, atol=1e-10)
        assert mode.objective == pytest.approx(np.max(np.abs(forces)), rel=1e-10)
    assert result.objective.final < result.objective.initial


def test_orientation_rows_scaled_by_characteristic_length(tmp_path):
    """objective.rows with orientation rows: entries are L * d(angle)/dq next to dX/dq."""
    path = tmp_path / "rows.yaml"
    path.write_text(
        f"extends: {TESTS.parent / 'problems' / 'paper_example.yaml'}\n"
        "objective: {rows: [X, Y, Z, phi, psi, theta], characteristic_length: 2.0}\n"
    )
    result = api.analyze(path)
    jac = np.asarray(result.poses[0].initial.selected.jacobian)
    expected = max(np.max(np.abs(jac[:3])), 2.0 * np.max(np.abs(jac[3:])))
    assert result.objective.initial == pytest.approx(expected, rel=1e-12)
    assert expected > np.max(np.abs(jac[:3]))  # the orientation rows do matter here
