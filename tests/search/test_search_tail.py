"""The best task's re-run started during the search's tail (search/tail.py): the task it
picks, its result handed over only for a task of the best optimum, and the driver's final
design from such a re-run."""

import pytest

import casadi_pm
from casadi_pm.search import driver, engine, tail
from casadi_pm.search.tasks import TaskRecord


def _rec(start, mode, objective, success=True, way_in=False):
    return TaskRecord(
        start, mode, {"d1": 0.3}, final_design={"d1": 0.5}, objective=objective, success=success, way_in=way_in
    )


def test_the_best_so_far_is_the_lowest_converged_objective():
    tasks = [_rec(0, 0, 2.0), _rec(1, 0, 1.0, success=False), _rec(2, 0, 0.5, way_in=True), _rec(3, 1, 1.5)]
    assert (tail.best_so_far(tasks).start, tail.best_so_far(tasks).mode) == (3, 1)
    assert tail.best_so_far([_rec(0, 0, 1.0), _rec(1, 0, 1.0)]).start == 0  # ties by (start, mode)
    assert tail.best_so_far([_rec(0, 0, 1.0, success=False)]) is None


def test_the_rerun_is_handed_over_only_for_its_task():
    runs = []
    t = tail.TailRerun(lambda task: runs.append((task.start, task.mode)) or f"result of {task.start}")
    t.offer([])  # nothing converged yet: nothing starts
    assert t.result_for([(0, 0)]) is None
    t.offer([_rec(4, 0, 2.0), _rec(2, 1, 1.0)])
    t.offer([_rec(5, 0, 0.1)])  # once only
    assert t.result_for([(4, 0)]) is None  # it re-ran another task
    assert t.result_for([(4, 0), (2, 1)]) == "result of 2" and runs == [(2, 1)] and t.wall_s >= 0


def test_an_error_of_the_rerun_is_raised_to_the_caller():
    def fails(task):
        raise ValueError("mode not found again")

    t = tail.TailRerun(fails)
    t.offer([_rec(1, 0, 1.0)])
    with pytest.raises(ValueError, match="mode not found again"):
        t.result_for([[1, 0]])


def test_the_final_design_from_a_rerun_of_another_member_of_the_best_optimum(tiny_mapping, monkeypatch):
    """A re-run handed over for a member of the best optimum that is not its best member: the
    final design and objective are that member's, and summary.final says so."""
    problem = casadi_pm.load_problem(tiny_mapping)
    monkeypatch.setattr(engine, "basins_from", lambda tasks: [])  # every member converges: several to pick from
    reference, _ = driver.run_search(problem, starts=6, seed=1, workers=1, mlsl=False)
    top = reference.optima[0]
    others = [m for m in top.members if m != top.best_task and m not in top.in_basin]
    assert others, top  # the tiny problem's best optimum is reached from several starts
    chosen = tuple(others[0])

    class Handed(tail.TailRerun):  # as if the engine had offered the tasks with `chosen` the best then
        def result_for(self, keys):
            assert chosen in {tuple(k) for k in keys}
            self.key, self.wall_s = chosen, 0.0
            task = next(t for t in summary_tasks() if (t.start, t.mode) == chosen)
            return self.rerun(task)

    captured = {}

    def summary_tasks():
        return captured["summary"].tasks

    real_run_search = driver.run_search

    def run_search(*args, **kwargs):
        out = real_run_search(*args, **kwargs)
        captured["summary"] = out[0]
        return out

    monkeypatch.setattr(driver, "TailRerun", Handed)
    monkeypatch.setattr(driver, "run_search", run_search)
    result = driver.search(problem, starts=6, seed=1, workers=1, mlsl=False)
    s = result.search
    member = next(t for t in s.tasks if (t.start, t.mode) == chosen)
    assert f"task (start {chosen[0]}, mode {chosen[1]}) of the best optimum" in s.final
    assert "started while the search's last tasks ran" in s.final
    assert result.objective.final == pytest.approx(member.objective, rel=1e-8)
    assert result.objective.final == pytest.approx(s.optima[0].objective, rel=1e-6)  # the distinctness rule
    assert result.design.final["d1"] == pytest.approx(member.final_design["d1"], rel=1e-8)
    assert s.timing["final_rerun_waited_s"] >= 0 and not any("differs" in n for n in s.notes)
