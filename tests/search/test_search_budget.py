"""The per-task budget (search/budget.py): a task over the budget is stopped and recorded,
one whose stopped iterate is near the best is run again without it; the distinctness
rule is relative; the search figure's axis labels carry the file's units."""

import statistics
from pathlib import Path

import pytest

import casadi_pm
from casadi_pm.search import aggregate, budget, engine, run_search
from casadi_pm.search.tasks import TaskRecord, run_task

H811 = Path(__file__).resolve().parents[1] / "problems" / "h811_mm.yaml"


@pytest.fixture
def iteration_budget(monkeypatch):
    """A budget that bites on the tiny problem: 1.5x the median converged iterations; no
    wall-time limit below the file's (no timed behaviour)."""
    monkeypatch.setattr(budget, "ITERATION_FACTOR", 1.5)
    monkeypatch.setattr(budget, "MIN_ITERATIONS", 1)
    monkeypatch.setattr(budget, "FACTOR", 1e9)
    # the budget alone: no basin stops (search/basin.py, tests/search/test_search_basin.py)
    monkeypatch.setattr(engine, "basins_from", lambda tasks: [])


def _expected_limits(tasks):
    """The iteration limit each task had, recomputed from the tasks run before it (in
    process they run in (start, mode) order, the order of the records)."""
    out, done = [], []
    for t in tasks:
        ok = [u.iterations for u in done if u.success]
        out.append(None if len(ok) < 3 else max(1, int(round(1.5 * statistics.median(ok)))))
        done.append(t)
    return out


def test_a_task_over_budget_is_stopped_and_recorded(tiny_mapping, iteration_budget, monkeypatch):
    monkeypatch.setattr(budget, "NEAR_BEST_RTOL", -1.0)  # never near the best: nothing run again
    problem = casadi_pm.load_problem(tiny_mapping)
    # every task in (start, mode) order, the order _expected_limits replays (no start skipped)
    summary, _ = run_search(problem, starts=3, seed=1, workers=1, mlsl=False)
    limits = _expected_limits(summary.tasks)
    assert limits[:3] == [None] * 3 and all(t.budget is None for t in summary.tasks[:3])
    assert [t.budget and t.budget["iterations"] for t in summary.tasks[3:]] == limits[3:]
    stopped = [t for t in summary.tasks if t.stopped]
    assert stopped and summary.tasks_stopped == len(stopped)
    for t, limit in zip(summary.tasks, limits):
        if t.stopped:
            assert t.status == "Maximum_Iterations_Exceeded" and t.iterations == limit and not t.success
            assert (
                t.stopped.startswith("stopped: over budget (") and "1.5x the median converged iterations" in t.stopped
            )
            # without the budget the same task converges, after more iterations than its limit
            free = run_task(problem, t.start, list(t.start_design.values()), _mode(problem, t), None)
            assert free.success and free.iterations > limit
        elif t.success and limit is not None:
            assert t.iterations <= limit
    assert summary.tasks_failed >= len(stopped)
    md = aggregate.render_markdown(summary, problem.name)
    assert stopped[0].stopped in md and f"{len(stopped)} of them stopped over budget" in md
    record = summary.to_dict()["tasks"]
    assert [r.get("stopped") for r in record] == [t.stopped for t in summary.tasks]


def _mode(problem, t):
    from casadi_pm.search.tasks import plan_start

    plan = plan_start(problem, t.start, list(t.start_design.values()))
    return next(m for m in plan.modes if m["mode"] == t.mode)


def test_a_stopped_task_near_the_best_is_run_again_without_budget(tiny_mapping, iteration_budget, monkeypatch):
    monkeypatch.setattr(budget, "NEAR_BEST_RTOL", 1e9)  # every stopped iterate counts as near the best
    problem = casadi_pm.load_problem(tiny_mapping)
    lines = []
    summary, _ = run_search(problem, starts=3, seed=1, workers=1, progress=lines.append, mlsl=False)
    again = [t for t in summary.tasks if t.budget and t.budget.get("rerun_after")]
    assert again and summary.tasks_stopped == 0
    for t in again:
        assert t.budget["rerun_after"].startswith("stopped: over budget") and t.budget["iterations"] is None
        free = run_task(problem, t.start, list(t.start_design.values()), _mode(problem, t), None)
        assert t.success and t.iterations == free.iterations and t.objective == pytest.approx(free.objective)
        assert t.wall_s > t.budget["first_attempt_s"]
    assert sum("run again without budget" in line for line in lines) == len(again)
    assert sum(line.startswith("task ") for line in lines) == summary.tasks_run  # one line per record


def test_budget_rule_from_the_converged_tasks():
    def rec(it, wall, success=True):
        return TaskRecord(0, 0, {}, success=success, iterations=it, wall_s=wall)

    assert budget.budget_from([rec(10, 1.0), rec(20, 2.0)], 300, 600.0) is None  # two converged: none yet
    tasks = [rec(10, 4.0), rec(30, 2.0), rec(20, 10.0), rec(400, 500.0, success=False)]
    b = budget.budget_from(tasks, 300, 600.0)
    assert b["median_wall_s"] == 4.0 and b["median_iterations"] == 20
    assert b["wall_s"] == pytest.approx(3 * 4.0) and b["iterations"] == min(300, 10 * 20)
    assert budget.budget_from(tasks, 150, 5.0)["wall_s"] == 5.0  # never above the file's limits
    assert budget.budget_from(tasks, 150, 5.0)["iterations"] == 150
    stopped = TaskRecord(0, 0, {}, status="Maximum_WallTime_Exceeded", iterations=7, wall_s=12.5)
    assert budget.over_budget(stopped, b, 300, 600.0) and not budget.over_budget(stopped, b, 300, 12.0)
    assert not budget.over_budget(stopped, None, 300, 600.0)


def test_the_objective_rule_is_relative_at_every_scale(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)

    def rec(start, obj, d1=0.5):
        return TaskRecord(start, 0, {"d1": 0.3}, final_design={"d1": d1}, objective=obj, success=True)

    small = [rec(0, 1.0e-5), rec(1, 1.0e-5 + 1e-10), rec(2, 1.0e-5 * (1 + 1e-9))]  # 1e-5 relative apart: two
    assert [o.tasks for o in aggregate.cluster_optima(problem, small)] == [2, 1]
    large = [rec(0, 1.0e4), rec(1, 1.0e4 * (1 + 5e-7)), rec(2, 1.0e4 * (1 + 5e-6))]
    assert [o.tasks for o in aggregate.cluster_optima(problem, large)] == [2, 1]


def test_search_figure_labels_carry_the_units():
    import yaml

    mapping = yaml.safe_load(H811.read_text())  # lengths written in mm, without a units: section (metres)
    assert aggregate.design_labels(casadi_pm.load_problem(mapping))[0] == "platform_radius [m]"
    mapping["units"] = {"length": "mm"}
    problem = casadi_pm.load_problem(mapping)
    assert aggregate.design_labels(problem) == ["platform_radius [mm]", "base_spacing [rad]", "platform_spacing [rad]"]
    assert aggregate.objective_label(problem) == "objective: max |dX/dq| [mm/mm]"


def test_optima_on_a_bound_are_marked():
    """search.md marks an optimum's design value that sits on a bound (the trials' optima at
    base_spacing = 110 = its upper bound were unmarked)."""
    problem = casadi_pm.load_problem(Path(__file__).resolve().parents[1] / "tiny_valid.yaml")
    (d,) = problem.design
    mk = {"start_design": {d.name: d.lower}, "success": True, "iterations": 5, "wall_s": 0.1}
    on = TaskRecord(start=0, mode=0, final_design={d.name: d.upper}, objective=1.0, **mk)
    inside = TaskRecord(start=1, mode=0, final_design={d.name: 0.5 * (d.lower + d.upper)}, objective=2.0, **mk)
    optima = aggregate.cluster_optima(problem, [on, inside])
    assert optima[0].on_bounds == [f"{d.name} upper"] and optima[1].on_bounds == []
    assert aggregate._bound_mark(optima[0], d.name) == " (on its upper bound)"
    assert aggregate._bound_mark(optima[1], d.name) == ""
