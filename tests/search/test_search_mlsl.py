"""The order and skip rule of the search (search/mlsl.py): MLSL's critical distance against
its closed forms, the rule on hand-made starts, and a search whose skipped tasks are
recorded with their reason and whose best optimum is the one of the search without skips."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

import casadi_pm
from casadi_pm.search import aggregate, mlsl, run_search
from casadi_pm.search.early_plans import EarlyPlans
from casadi_pm.search.starts import design_starts
from casadi_pm.search.tasks import plan_start


def test_critical_distance_against_its_closed_forms():
    # n = 1: Gamma(3/2) = sqrt(pi)/2, so r = sigma ln N / (2 N); n = 2: Gamma(2) = 1, r = sqrt(sigma ln N / (pi N))
    for n_starts in (2, 16, 200):
        assert mlsl.critical_distance(1, n_starts, 4.0) == pytest.approx(4.0 * math.log(n_starts) / (2 * n_starts))
        assert mlsl.critical_distance(2, n_starts, 3.0) == pytest.approx(
            math.sqrt(3.0 * math.log(n_starts) / (math.pi * n_starts))
        )
    assert mlsl.critical_distance(3, 1) == 0.0 and mlsl.critical_distance(0, 16) == 0.0
    assert mlsl.critical_distance(3, 16) > mlsl.critical_distance(3, 200)  # more starts, a finer cover


def _box():
    """One design variable on [0, 10]: unit-box coordinates are the values / 10."""
    return SimpleNamespace(design=[SimpleNamespace(lower=0.0, upper=10.0)])


def _feasible(objective):
    return {"violation": 0.0, "objective": objective}


# (start, mode, design, merit); the radius below is 0.25 of the box (2.5 in design units)
CANDIDATES = [
    (0, 0, [0.0], _feasible(1.0)),  # A: the best
    (1, 0, [1.0], _feasible(2.0)),  # B: 0.1 from A
    (2, 0, [9.0], _feasible(1.5)),  # C: far from every other
    (3, 1, [0.5], _feasible(3.0)),  # D: near A, but of another mode index
    (4, 0, [2.0], {"violation": 0.1, "objective": 0.5}),  # E: infeasible, 0.2 from A, 0.1 from B
]
SIGMA = 0.25 * 2 * 5 / math.log(5)  # r = sigma ln N / (2 N) = 0.25 for N = 5 starts in one variable


def _schedule(enabled=True):
    s = mlsl.Schedule(_box(), 5, enabled=enabled, sigma=SIGMA)
    s.add(CANDIDATES)
    return s


def test_best_first_and_a_task_waits_for_the_better_start_near_it():
    s = _schedule()
    assert s.radius == pytest.approx(0.25)
    assert s.pending == [(0, 0), (2, 0), (1, 0), (3, 1), (4, 0)]  # feasible by objective, then the infeasible
    run, skipped = s.take(10)
    assert run == [(0, 0), (2, 0), (3, 1)] and skipped == []  # B and E wait for A (E also for B)
    s.finished((0, 0), converged=True)
    run, skipped = s.take(10)
    assert run == []
    assert [(k, d.near) for k, d in skipped] == [((1, 0), (0, 0)), ((4, 0), (0, 0))]
    reason = skipped[1][1].reason
    assert "start 0 mode 0" in reason and "0.2 away" in reason and "critical distance 0.25" in reason
    assert "objective 1, feasible against objective 0.5, violating 0.1" in reason


def test_a_better_start_that_did_not_converge_skips_nobody():
    s = _schedule()
    s.take(10)
    s.finished((0, 0), converged=False)
    run, skipped = s.take(10)
    assert run == [(1, 0)] and skipped == []  # E still waits for B
    s.finished((1, 0), converged=True)
    run, skipped = s.take(10)
    assert run == [] and [(k, d.near) for k, d in skipped] == [((4, 0), (1, 0))]
    assert "0.1 away" in skipped[0][1].reason


def test_the_decisions_do_not_depend_on_how_many_tasks_run_at_once():
    converges = {(0, 0): True, (1, 0): True, (2, 0): False, (3, 1): True, (4, 0): True}

    def play(limit):
        s, ran, skips = _schedule(), [], []
        while s.pending:
            run, skipped = s.take(limit)
            skips += [k for k, _ in skipped]
            ran += run
            for k in run:  # every task taken finishes before the next take
                s.finished(k, converges[k])
        return sorted(ran), sorted(skips)

    assert play(1) == play(2) == play(10) == ([(0, 0), (2, 0), (3, 1)], [(1, 0), (4, 0)])


def test_without_the_rule_every_task_runs_in_start_order():
    s = _schedule(enabled=False)
    assert s.radius == 0.0 and s.pending == [(0, 0), (1, 0), (2, 0), (3, 1), (4, 0)]
    assert s.take(10) == ([(0, 0), (1, 0), (2, 0), (3, 1), (4, 0)], [])
    assert s.describe().startswith("off")


def test_skipped_tasks_are_recorded_and_the_best_is_unchanged(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)
    lines = []
    on, _ = run_search(problem, starts=8, seed=1, workers=1, progress=lines.append)
    off, _ = run_search(problem, starts=8, seed=1, workers=1, mlsl=False)
    assert on.tasks_skipped == len(on.skipped) > 0 and off.tasks_skipped == 0
    assert on.tasks_run + on.tasks_skipped == off.tasks_run
    assert {(t.start, t.mode) for t in on.tasks + on.skipped} == {(t.start, t.mode) for t in off.tasks}
    best_on, best_off = on.optima[0].objective, off.optima[0].objective
    assert abs(best_on - best_off) <= aggregate.OBJECTIVE_TOL * abs(best_off)
    (d,) = problem.design
    radius = 4.0 * math.log(8) / (2 * 8)  # n = 1 closed form, sigma 4, 8 starts
    ran = {(t.start, t.mode): t for t in on.tasks}
    for t in on.skipped:
        near = ran[tuple(t.near)]
        assert near.success or near.basin is not None  # it converged
        assert near.mode == t.mode and t.status is None and t.iterations is None and t.skipped.startswith("skipped")
        assert (near.merit["violation"], near.merit["objective"]) < (t.merit["violation"], t.merit["objective"])
        distance = abs(t.start_design[d.name] - near.start_design[d.name]) / (d.upper - d.lower)
        assert distance <= radius + 1e-12 and f"{distance:.3g} away" in t.skipped
    md = aggregate.render_markdown(on, problem.name)
    assert all(t.skipped in md for t in on.skipped) and f"{on.tasks_skipped} not run" in md
    assert [r["skipped"] for r in on.to_dict()["skipped"]] == [t.skipped for t in on.skipped]
    assert sum(line.startswith("search: start ") and "skipped" in line for line in lines) == on.tasks_skipped
    assert sum(r.skipped for r in on.start_records) == on.tasks_skipped


def test_each_task_says_where_its_wall_went(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)
    summary, _ = run_search(problem, starts=3, seed=1, workers=1, mlsl=False)
    previous_end = -np.inf
    for t in sorted(summary.tasks, key=lambda t: t.timing["ran_s"][0]):
        tm = t.timing
        assert tm["setup_s"] + tm["ipopt_s"] + tm["rest_s"] == pytest.approx(t.wall_s, abs=2e-4)
        start, end = tm["ran_s"]
        assert end - start == pytest.approx(t.wall_s, abs=2e-3)
        assert start >= previous_end - 2e-3  # in process the tasks run one after another
        previous_end = end
    assert set(summary.timing) == {"tasks_s"}


def test_plans_made_in_this_process_are_the_workers_plans(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)
    designs = design_starts(problem, 3, seed=1)
    early = EarlyPlans(problem, designs)
    early._run()  # the thread's loop, run here to the end
    assert [p.to_dict() | {"wall_s": 0} for p in early.plans] == [
        plan_start(problem, i, list(map(float, d))).to_dict() | {"wall_s": 0} for i, d in enumerate(designs)
    ]
    with EarlyPlans(problem, designs) as started:
        made = started.stop()
    assert [p.start for p in made] == list(range(len(made)))  # a prefix of the starts, in order
