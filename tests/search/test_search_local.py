"""The search in-process and on a 2-worker Dask LocalCluster: the same optima, starts
without assembly counted, a failing task recorded, the CLI outputs."""

import json
from pathlib import Path

import pytest

import casadi_pm
from casadi_pm.cli import optimize as cli
from casadi_pm.search import run_search
from casadi_pm.search.tasks import run_task

TINY = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"


def _optima(summary):
    return [(round(o.objective, 7), o.tasks, sorted(map(tuple, o.members))) for o in summary.optima]


@pytest.fixture
def wide_problem(tiny_mapping):
    """d1 up to 5: starts above about 1.8 do not assemble at q = 1.5."""
    tiny_mapping["design"]["d1"]["upper"] = 5.0
    return casadi_pm.load_problem(tiny_mapping)


def test_same_optima_in_process_and_on_two_dask_workers(wide_problem):
    lines = []
    one, best1 = run_search(wide_problem, starts=6, seed=1, workers=1, progress=lines.append)
    two, best2 = run_search(wide_problem, starts=6, seed=1, workers=2)
    assert one.engine.startswith("in-process") and "LocalCluster" in two.engine and two.workers == 2
    assert _optima(one) == _optima(two) and len(one.optima) >= 2
    assert [(t.start, t.mode) for t in one.tasks] == [(t.start, t.mode) for t in two.tasks]
    assert [(t.start, t.mode, t.near) for t in one.skipped] == [(t.start, t.mode, t.near) for t in two.skipped]
    assert (best1.start, best1.mode) == (best2.start, best2.mode)
    assert len({t.worker for t in two.tasks}) == 2  # both workers took tasks
    # starts that do not assemble are counted and named, not dropped
    bare = [r for r in one.start_records if r.tasks == 0 and r.skipped == 0]
    assert one.starts_without_assembly == len(bare) >= 1
    assert all("no assembly mode" in r.reason and r.design["d1"] > 1.5 for r in bare)
    assert sum(line.startswith("task ") for line in lines) == one.tasks_run
    assert sum(line.startswith("start ") for line in lines) == len(bare)


def test_a_task_that_raises_is_recorded(wide_problem):
    rec = run_task(wide_problem, 0, [0.3], {"mode": 0, "theta": [0.0, 0.0]})  # wrong length of theta
    assert not rec.success and rec.error and rec.objective is None


def test_cli_search_writes_the_search_section(tiny_mapping, tmp_path, capsys):
    import yaml

    path = tmp_path / "tiny.yaml"
    tiny_mapping["search"] = {"starts": 3, "seed": 5}
    path.write_text(yaml.safe_dump(tiny_mapping))
    out = tmp_path / "out"
    assert cli.main([str(path), "--workers", "1", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert "distinct optima" in captured.out and "task 1: start " in captured.err  # the best start first
    data = json.loads((out / "result.json").read_text())
    s = data["search"]
    assert s["starts"] == 3 and s["seed"] == 5 and len(s["tasks"]) == s["tasks_run"] >= 1
    assert len(s["skipped"]) == s["tasks_skipped"] and s["tasks_run"] + s["tasks_skipped"] >= 3
    best = s["optima"][0]
    assert data["objective"]["final"] == pytest.approx(best["objective"], rel=1e-8)
    assert data["design"]["final"]["d1"] == pytest.approx(best["design"]["d1"], rel=1e-8)
    assert (out / "search.png").stat().st_size > 1000
    assert "Global design search" in (out / "search.md").read_text()
    assert cli.main([str(path), "--quiet", "--workers", "1", "--no-plots", "--starts", "0", "-o", str(out)]) == 2


def test_a_bad_scheduler_address_is_an_environment_error(tmp_path, capsys):
    rc = cli.main([str(TINY), "--starts", "2", "--scheduler", "notaproto://x", "--no-plots", "-o", str(tmp_path)])
    assert rc == 4
    assert "cannot connect to the Dask scheduler at notaproto://x" in capsys.readouterr().err


def test_way_in_from_the_least_squares_configuration_is_recorded(wide_problem):
    summary, _ = run_search(wide_problem, starts=4, seed=1, workers=1, way_in=True)
    assert summary.starts_without_assembly >= 1
    assert sorted(t.start for t in summary.way_in) == [r.start for r in summary.start_records if r.tasks == 0]
    for t in summary.way_in:
        assert t.mode == -1 and t.way_in and (t.status is not None or t.error)
        if t.success:  # reached a design that assembles: re-analysed at every pose
            assert t.objective > 0 and t.final_design["d1"] <= 5.0
    assert all(not t.way_in for t in summary.tasks)
    assert "way_in" in summary.to_dict() and "way_in" not in run_search(wide_problem, starts=2, workers=1)[0].to_dict()
