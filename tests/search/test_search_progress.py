"""Progress lines of a search: ``search: task k of N finished, best ..., elapsed, ~left``,
one per task on the command line, at most one per interval under --quiet."""

import json
import os
import re
import subprocess
import sys

import yaml

from casadi_pm.cli import optimize as cli
from casadi_pm.search.progress import Progress
from casadi_pm.search.tasks import TaskRecord

LINE = re.compile(r"search: task (\d+) of (at least )?(\d+) finished, best (\S+), .* elapsed")


def test_the_estimate_is_the_mean_task_time_over_the_workers():
    lines = []
    prog = Progress(starts=3, workers=2, say=lines.append)
    prog.planned_start(4)
    prog.planned_start(2)
    ok = TaskRecord(0, 0, {}, success=True, objective=2.5, wall_s=20.0)
    prog.finished(ok)
    # one start not planned yet: at least 6 tasks; 5 left, 3 rounds of 2 workers of 20 s
    assert lines[-1].startswith("search: task 1 of at least 6 finished (2 of 3 starts planned), best 2.5, ")
    assert lines[-1].endswith("at least ~1 min left")
    prog.planned_start(0)
    prog.finished(TaskRecord(0, 1, {}, success=False, wall_s=40.0))
    # 4 left, mean 30 s, 2 rounds: 60 s
    assert lines[-1].startswith("search: task 2 of 6 finished, best 2.5, ") and lines[-1].endswith(", ~1 min left")
    for _ in range(4):
        prog.finished(TaskRecord(0, 2, {}, success=True, objective=1.25, wall_s=1.0))
    assert lines[-1].startswith("search: task 6 of 6 finished, best 1.25, ") and "left" not in lines[-1]


def _tiny(tiny_mapping, tmp_path, starts):
    tiny_mapping["search"] = {"starts": starts, "seed": 1}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_mapping))
    return path


def test_a_line_per_task_with_k_of_n(tiny_mapping, tmp_path, capsys):
    path = _tiny(tiny_mapping, tmp_path, 2)
    out = tmp_path / "out"
    # every task run (no start skipped: search/mlsl.py), so the lines count the records
    assert cli.main([str(path), "--workers", "1", "--no-plots", "--no-mlsl", "-o", str(out)]) == 0
    found = [LINE.search(line) for line in capsys.readouterr().err.splitlines()]
    found = [m for m in found if m]
    tasks = json.loads((out / "result.json").read_text())["search"]["tasks"]
    best = min(t["objective"] for t in tasks if t["success"])
    assert [int(m[1]) for m in found] == list(range(1, len(tasks) + 1))
    assert {int(m[3]) for m in found} == {len(tasks)} and not any(m[2] for m in found)  # planned first in process
    assert float(found[-1][4]) == float(f"{best:.6g}")


def test_quiet_lines_on_stderr_at_the_interval(tiny_mapping, tmp_path):
    path = _tiny(tiny_mapping, tmp_path, 2)
    out = tmp_path / "out"
    env = dict(os.environ, CASADI_PM_PROGRESS_INTERVAL="0.001", CASADI_PM_CACHE=str(tmp_path / "cache"))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "casadi_pm.cli.optimize",
            str(path),
            "--quiet",
            "--workers",
            "1",
            "--no-plots",
            "--no-mlsl",
        ]
        + ["-o", str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    tasks = json.loads((out / "result.json").read_text())["search"]["tasks"]
    lines = [line for line in proc.stderr.splitlines() if line.startswith("casadi_pm: search: task ")]
    assert [int(LINE.search(line)[1]) for line in lines] == list(range(1, len(tasks) + 1))
    assert all(f" of {len(tasks)} finished" in line for line in lines)


def test_quiet_lines_at_most_once_per_interval(monkeypatch, capsys):
    from casadi_pm.search import progress

    class Clock:
        now = 100.0

        def monotonic(self):
            return self.now

    clock = Clock()
    monkeypatch.setattr(progress, "time", clock)
    monkeypatch.setenv("CASADI_PM_PROGRESS_INTERVAL", "60")
    prog = progress.Progress(starts=1, workers=1, say=None)
    prog.planned_start(5)
    for dt in (10, 20, 40, 5, 100):  # at 110, 130, 170 (due), 175, 275 (due)
        clock.now += dt
        prog.finished(TaskRecord(0, 0, {}, success=True, objective=1.0, wall_s=dt))
    clock.now += 61
    prog.tick()  # no task finished for an interval: the count again
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("casadi_pm: search:")]
    assert err[0].startswith("casadi_pm: search: task 3 of 5 finished, best 1, 1 min 10 s elapsed")
    assert err[1].startswith("casadi_pm: search: task 5 of 5 finished, best 1, 2 min 55 s elapsed")
    assert err[2].startswith("casadi_pm: search: 5 of 5 tasks finished, best 1, 3 min 56 s elapsed")
    assert len(err) == 3


def test_the_report_of_a_search_says_whose_start_initial_is(tiny_mapping, tmp_path, capsys):
    """The best task is re-run from its own start (a point of the search): report.md says so
    instead of "worse than the start" against that point (the trial compared 0.73 -> 1.22
    with a file start at 4.44)."""
    path = _tiny(tiny_mapping, tmp_path, 2)
    out = tmp_path / "out"
    assert cli.main([str(path), "--workers", "1", "--no-plots", "-o", str(out)]) == 0
    report = (out / "report.md").read_text()
    data = json.loads((out / "result.json").read_text())
    assert "is the start of the search's best task" in report and data["search"]["final"] in report
    assert "worse than the start" not in report
