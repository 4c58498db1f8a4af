"""``constraints.min_frequency`` from a start below it (casadi_pm/design/frequency_start.py and
the minors of casadi_pm/precision/frequency.py), every frequency checked by scipy.linalg.eigh of
the NumPy virtual-work K and M (tests/oracles/test_frequency.py)."""

import numpy as np
import pytest

import casadi_pm
from casadi_pm.design.frequency_start import STEPS, continuation_bounds, frequency_reach
from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from tests.oracles.test_frequency import _design_problem, _scipy_frequencies
from tests.oracles.test_stiffness import modes
from tests.support import solve


def _start_frequency(data):
    probe = casadi_pm.analyze(casadi_pm.load_problem(data))
    firsts = [_scipy_frequencies(data, m)[0] for m in modes(probe)]
    return min(firsts), int(np.argmin(firsts)) + 1


def _case(data, f_min, continuation=True):
    return {**data, "constraints": {"min_frequency": f_min}, "solver": {"frequency_continuation": continuation}}


def _final_first(case, result):
    return min(_scipy_frequencies(case, m)[0] for m in modes(result, "final"))


def test_a_start_below_converges_with_the_minors():
    """f_min 5 % above the start's first frequency (31.71 Hz): the rows as LDL pivots ended at
    IPOPT's 300-iteration limit here (0.967 f_min reached); as leading minors it converges at
    once, binding (scipy's lowest first frequency within 1e-5 above f_min), no continuation."""
    data = _design_problem()
    start, _ = _start_frequency(data)
    case = _case(data, 1.05 * start)
    result, _ = solve(casadi_pm.load_problem(case))
    assert result.solver.success
    assert result.solver.continuation is None
    first = _final_first(case, result)
    assert 1.05 * start * (1 - 1e-8) <= first <= 1.05 * start * (1 + 1e-5)


def test_the_continuation_solves_what_the_direct_solve_does_not():
    """f_min 10 % above the start: the direct solve from the start stops (IPOPT: infeasible);
    the continuation (bound 1e-3 below the start's frequency, raised in 3 steps) converges at
    every step and at f_min, where scipy's first frequency binds; its steps are recorded."""
    data = _design_problem()
    start, _ = _start_frequency(data)
    f_min = 1.10 * start
    direct, _ = solve(casadi_pm.load_problem(_case(data, f_min, continuation=False)))
    assert not direct.solver.success
    case = _case(data, f_min)
    result, _ = solve(casadi_pm.load_problem(case))
    assert result.solver.success
    steps = result.solver.continuation
    assert [s["min_frequency"] for s in steps] == pytest.approx(continuation_bounds(start, f_min), rel=1e-9)
    assert len(steps) == STEPS and all(s["carried_on"] for s in steps)
    assert steps[0]["min_frequency"] == pytest.approx(start * (1 - 1e-3), rel=1e-9)
    first = _final_first(case, result)
    assert f_min * (1 - 1e-8) <= first <= f_min * (1 + 1e-5)
    assert not [v for v in result.diagnostics.final_violations if v.kind == "min_frequency"]


def test_the_check_before_the_solve():
    """The check's start frequency and pose are scipy's; with f_min twice the start no sampled
    design meets it and the notice says so, naming the best sampled design, whose frequency
    scipy recomputes; a reachable f_min (0.5 Hz above; the best sampled has 32.70 Hz) is said to
    be met by a sampled design."""
    data = _design_problem()
    start, pose = _start_frequency(data)
    problem = casadi_pm.load_problem(_case(data, 2 * start))
    analyzer = Analyzer(problem)
    reach = frequency_reach(problem, analyzer, analyzer.analyze_design(np.asarray(problem.design_initial, float)))
    assert reach.start == pytest.approx(start, rel=1e-9)
    assert reach.start_pose == pose
    assert not reach.reachable
    text = "\n".join(reach.lines())
    assert "none of" in text and f"{start:.6g} Hz (pose {pose})" in text
    best = casadi_pm.analyze(problem.with_design(reach.best_design))
    assert min(_scipy_frequencies(data, m)[0] for m in modes(best)) == pytest.approx(reach.best, rel=1e-9)
    assert reach.sampled + reach.failed == 2**3 + 16
    near = casadi_pm.load_problem(_case(data, start + 0.5))
    near_reach = frequency_reach(near, analyzer, analyzer.analyze_design(np.asarray(near.design_initial, float)))
    assert near_reach.best >= start + 0.5 and near_reach.reachable  # the sample has a better design
    low = casadi_pm.load_problem(_case(data, 0.9 * start))  # the start meets it: nothing said, nothing sampled
    low_reach = frequency_reach(low, analyzer, analyzer.analyze_design(np.asarray(low.design_initial, float)))
    assert low_reach.lines() == [] and low_reach.sampled == 0


def test_bad_continuation_key():
    data = _case(_design_problem(), 30.0)
    data["solver"] = {"frequency_continuation": "yes"}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == "solver.frequency_continuation"


def test_an_unreachable_bound_reports_the_last_solve_and_keeps_the_last_converged_design():
    """f_min 12 % above the start: the steps converge, the solve at f_min does not.  The run
    reports that last solve (its status and iterations, not the direct solve's: a new user's
    trial read a 300-iteration iterate under "the solver line above is the last solve"), and
    records each converged step's design, which scipy's first frequency shows meeting its bound."""
    data = _design_problem()
    start, _ = _start_frequency(data)
    case = _case(data, 1.12 * start)
    result, _ = solve(casadi_pm.load_problem(case))
    steps = result.solver.continuation
    assert steps and not result.solver.success
    assert steps[-1]["status"] == result.solver.status and steps[-1]["iterations"] == result.solver.iterations
    reached = [s for s in steps if s.get("design")]
    assert reached and all(s["carried_on"] for s in reached)
    last = reached[-1]
    fixed = {**data, "design": {k: {"initial": v} for k, v in last["design"].items()}}
    at = casadi_pm.analyze(casadi_pm.load_problem(fixed))
    first = min(_scipy_frequencies(fixed, m)[0] for m in modes(at))
    assert first >= last["min_frequency"] * (1 - 1e-6)
    from casadi_pm.output.report import render

    assert f"meets min_frequency {last['min_frequency']:.6g} Hz" in render(result)
