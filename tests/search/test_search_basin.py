"""The basin stop (search/basin.py): the predicate's rule on hand-made iterates, and a
search whose later tasks settle in the basin of an optimum already found: they stop there,
are recorded for it, and the best optimum is the one the search finds without the stop."""

import numpy as np

import casadi_pm
from casadi_pm.search import basin, engine, run_search


def test_the_rule_needs_design_objective_feasibility_and_consecutive_iterations(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)
    (d,) = problem.design
    width = d.upper - d.lower
    known = [{"design": {d.name: 0.5}, "objective": 2.0, "task": [3, 1]}]
    near = 0.5 + 0.5 * basin.BASIN_DESIGN_TOL * width
    far = 0.5 + 2.0 * basin.BASIN_DESIGN_TOL * width
    stop = basin.BasinStop(problem, known)
    assert stop([near], 2.0, 0.0) is None  # one iteration is not enough
    assert stop([far], 2.0, 0.0) is None  # out of the radius: the run restarts
    assert stop([near], 2.0 * (1 + 2 * basin.BASIN_OBJECTIVE_RTOL), 0.0) is None  # objective too far
    assert stop([near], 2.0, 10 * basin.BASIN_VIOLATION) is None  # infeasible
    assert stop([near], 2.0, 0.0) is None
    reason = stop([near], 2.0, 0.0)
    assert reason and "task (3, 1)" in reason and stop.hit is known[0]


def test_tasks_in_a_known_basin_stop_and_count_for_it(tiny_mapping, monkeypatch):
    problem = casadi_pm.load_problem(tiny_mapping)
    with_stop, _ = run_search(problem, starts=6, seed=1, workers=1)
    monkeypatch.setattr(engine, "basins_from", lambda tasks: [])
    without, _ = run_search(problem, starts=6, seed=1, workers=1)
    assert without.tasks_in_basins == 0 and all(t.basin is None for t in without.tasks)
    stopped = [t for t in with_stop.tasks if t.basin is not None]
    assert stopped, [(t.start, t.mode, t.status, t.iterations) for t in with_stop.tasks]
    assert with_stop.tasks_in_basins == len(stopped)
    by_task = {(t.start, t.mode): t for t in with_stop.tasks}
    for t in stopped:
        found = by_task[tuple(t.basin)]
        assert found.success and t.status == "User_Requested_Stop" and "in the basin of the optimum" in t.stopped
        # the stopped design is the optimum's, to the basin's radius, and so is its objective
        lo, hi = problem.design[0].lower, problem.design[0].upper
        x = np.array(list(t.final_design.values()))
        y = np.array(list(found.final_design.values()))
        assert np.max(np.abs(x - y)) <= basin.BASIN_DESIGN_TOL * (hi - lo) * 1.01
        same = without.tasks[[(u.start, u.mode) for u in without.tasks].index((t.start, t.mode))]
        assert same.success and t.iterations <= same.iterations
    saved = sum(u.iterations for u in without.tasks) - sum(t.iterations for t in with_stop.tasks)
    assert saved > 0  # measured on this problem: 13 of 15 tasks stopped, 1-2 iterations of 6-17 each
    assert abs(with_stop.optima[0].objective - without.optima[0].objective) <= 1e-9 * without.optima[0].objective


def test_basin_tasks_count_for_their_optimum_not_as_failures(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)
    summary, _ = run_search(problem, starts=6, seed=1, workers=1)
    in_basin = [t for t in summary.tasks if t.basin is not None]
    assert in_basin
    assert summary.tasks_failed == sum(not t.success and t.basin is None for t in summary.tasks)
    assert summary.tasks_succeeded + summary.tasks_in_basins + summary.tasks_failed == summary.tasks_run
    for o in summary.optima:  # members: the converged and the basin-stopped tasks of that optimum
        assert o.tasks == len(o.members)
        assert all(m in o.members for m in o.in_basin)
    by_task = {(t.start, t.mode): t for t in summary.tasks}
    for t in in_basin:
        owner = summary.optima[by_task[tuple(t.basin)].optimum]
        assert [t.start, t.mode] in owner.in_basin and t.optimum == by_task[tuple(t.basin)].optimum
    assert sum(o.tasks for o in summary.optima) == summary.tasks_succeeded + summary.tasks_in_basins
