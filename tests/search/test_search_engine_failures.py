"""Issue 20: a search whose engine fails says so.  A lost scheduler ends the run as
"incomplete" with exit 4 (it exited 0 with the cancelled tasks counted as failed solves);
a wait without a finished task is reported, and a cluster left without workers ends the
run; a Ctrl-C of a LocalCluster search is one line and exit 130 (it printed a traceback
from every worker); ``--workers`` above the cores starts as many workers as cores."""

import json
import os
import re
import select
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

import casadi_pm
from casadi_pm.search import engine, run_search

CLI = [sys.executable, "-m", "casadi_pm.cli.optimize"]


@pytest.fixture
def wide(tiny_mapping, tmp_path):
    tiny_mapping["design"]["d1"]["upper"] = 5.0
    path = tmp_path / "wide.yaml"
    path.write_text(yaml.safe_dump(tiny_mapping))
    return tiny_mapping, path


def _cli(args, tmp_path, **popen):
    env = dict(os.environ, PYTHONUNBUFFERED="1", CASADI_PM_CODEGEN="0", CASADI_PM_CACHE=str(tmp_path / "cache"))
    return subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, **popen)


def _read_until(proc, needle, timeout):
    """stderr of ``proc`` until ``needle`` shows (the progress lines go there)."""
    seen, end = b"", time.monotonic() + timeout
    while needle.encode() not in seen:
        if time.monotonic() > end or proc.poll() is not None:
            proc.kill()
            out, err = proc.communicate()
            pytest.fail(f"{needle!r} not seen: {(seen + err).decode(errors='replace')[-3000:]}")
        ready, _, _ = select.select([proc.stderr], [], [], 0.5)
        if ready:
            seen += os.read(proc.stderr.fileno(), 65536)
    return seen.decode(errors="replace")


def test_a_killed_scheduler_makes_the_search_incomplete(dask_cluster, wide, tmp_path):
    address, procs, _ = dask_cluster(1)
    proc = _cli(
        [
            str(wide[1]),
            "--starts",
            "24",
            "--seed",
            "1",
            "--scheduler",
            address,
            "-o",
            str(tmp_path / "out"),
            "--no-plots",
        ],
        tmp_path,
    )
    try:
        seen = _read_until(proc, "task 1:", timeout=90)
        procs[0].kill()  # the scheduler
        t0 = time.monotonic()
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = seen + err.decode(errors="replace")
    assert proc.returncode == 4, err
    assert time.monotonic() - t0 < 30
    assert "pm-optimize: error: search incomplete: the connection to the Dask scheduler was lost" in err, err[-3000:]
    assert "Traceback" not in err
    search = json.loads((tmp_path / "out" / "result.json").read_text())["search"]
    assert search["incomplete"].startswith("the connection to the Dask scheduler was lost")
    assert "search incomplete" in out.decode()
    assert search["tasks_run"] == len(search["tasks"]) >= 1  # the tasks finished before the loss, none invented


def test_a_cluster_without_workers_is_reported_then_ends_the_search(dask_cluster, wide, monkeypatch):
    """The only worker is killed at the first finished task: the wait is reported, and the
    search stops as incomplete (it waited without a word)."""
    address, procs, _ = dask_cluster(1)
    monkeypatch.setattr(engine, "STALL_REPORT_S", 1.0, raising=False)
    monkeypatch.setattr(engine, "NO_WORKERS_GIVE_UP_S", 2.0, raising=False)
    problem = casadi_pm.load_problem(wide[0])
    seen, outcome, killed = [], {}, threading.Event()

    def progress(line):
        seen.append(line)
        if line.startswith("task ") and procs[1].poll() is None:
            procs[1].kill()
            procs[1].wait(timeout=10)
            killed.set()

    def search():
        outcome["summary"] = run_search(problem, starts=24, seed=1, scheduler=address, progress=progress)[0]

    runner = threading.Thread(target=search, daemon=True)
    runner.start()
    # the bound is on the wait after the worker's death (the give-up is 2 s here), not on the
    # first task, which took 50-57 s on a machine loaded 10x over its cores
    while runner.is_alive() and not killed.wait(timeout=1.0):
        pass
    runner.join(timeout=60)
    assert not runner.is_alive(), "the search still waits:\n" + "\n".join(seen[-5:])
    summary = outcome["summary"]
    assert any(line.startswith("search: no task finished for") and "0 workers" in line for line in seen), seen
    assert summary.incomplete.startswith("the Dask scheduler has had no worker for")
    assert summary.tasks_run >= 1


def _python_children(pid):
    out = []
    for status in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = status.read_text().rsplit(")", 1)[1].split()
            cmd = (status.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z" and b"python" in cmd:
            out.append(int(status.parent.name))
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_ctrl_c_of_a_local_cluster_search_and_the_worker_cap(wide, tmp_path):
    """``--workers 999``: as many worker processes as cores, said so; then a Ctrl-C sent to
    the process group (as a terminal does) gives one line and exit 130."""
    cores = len(os.sched_getaffinity(0))  # the cores this process may use
    proc = _cli(
        # 200 starts: the search is surely still running at the Ctrl-C (24 could finish first,
        # then the Ctrl-C lands in the shutdown, which exits 130 without a line by design)
        # --no-mlsl: the tasks start as their starts are planned (best-first waits for every plan)
        [str(wide[1]), "--starts", "200", "--workers", "999", "-o", str(tmp_path / "out"), "--no-plots", "--no-mlsl"],
        tmp_path,
        start_new_session=True,
    )
    try:
        seen = _read_until(proc, "task 1:", timeout=120)
        workers = _python_children(proc.pid)  # the LocalCluster's worker processes (and its resource tracker)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    err = seen + err.decode(errors="replace")
    assert f"search: 999 workers asked for, {cores} started (the cores of this machine)" in err
    assert len(workers) <= cores + 1, workers
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    # the Dask workers share this stderr (the Ctrl-C reaches the whole group) and, unbuffered,
    # may write a message and its newline in two writes: the CLI's one line can then follow
    # another process's half line, so it is looked for anywhere in a line, not only at its start
    assert re.findall(r"pm-optimize: [^\n]*", err) == ["pm-optimize: interrupted"], err[-3000:]
