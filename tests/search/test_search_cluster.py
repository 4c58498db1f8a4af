"""The search through ``--scheduler`` on a cluster of separate processes (``dask scheduler``
and two ``dask worker`` on 127.0.0.1), and a worker killed in the middle of a search."""

import os
import signal
import time

import pytest
from dask_cluster import start_cluster, stop_cluster

import casadi_pm
from casadi_pm.cli import optimize as cli
from casadi_pm.search import run_search


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers (no nanny: a killed worker stays dead)."""
    address, procs, pids = start_cluster(tmp_path_factory.mktemp("dask"), 2)
    try:
        yield address, procs, pids
    finally:
        stop_cluster(procs)


@pytest.fixture
def wide(tiny_mapping):
    tiny_mapping["design"]["d1"]["upper"] = 5.0
    return tiny_mapping


def test_search_through_a_scheduler_gives_the_in_process_optima(cluster, wide, tmp_path, capsys):
    import json

    import yaml

    address, _, pids = cluster
    here, _ = run_search(casadi_pm.load_problem(wide), starts=6, seed=1, workers=1)
    path = tmp_path / "wide.yaml"
    path.write_text(yaml.safe_dump(wide))
    out = tmp_path / "out"
    rc = cli.main([str(path), "--starts", "6", "--seed", "1", "--scheduler", address, "--no-plots", "-o", str(out)])
    assert rc == 0
    assert f"on Dask scheduler {address}" in capsys.readouterr().out
    there = json.loads((out / "result.json").read_text())["search"]
    assert there["engine"] == f"Dask scheduler {address}" and there["workers"] == 2
    assert [(round(o.objective, 7), o.tasks, o.members) for o in here.optima] == [
        (round(o["objective"], 7), o["tasks"], o["members"]) for o in there["optima"]
    ]
    assert {t["worker"].split(":")[1] for t in there["tasks"]} <= {str(p) for p in pids.values()}
    assert there["starts_without_assembly"] == here.starts_without_assembly >= 1


def test_a_worker_killed_mid_search_does_not_stop_it(cluster, wide):
    """Runs last in this module: it kills one of the cluster's two workers."""
    address, procs, _ = cluster
    problem = casadi_pm.load_problem(wide)
    reference, _ = run_search(problem, starts=10, seed=2, workers=1)
    victim = procs[1]
    seen = []

    def progress(line):
        seen.append(line)
        if line.startswith("task ") and victim.poll() is None:
            os.kill(victim.pid, signal.SIGKILL)  # the first finished task: kill a worker while the others run
            victim.wait(timeout=10)
            seen.append("killed")

    t0 = time.perf_counter()
    summary, _ = run_search(problem, starts=10, seed=2, scheduler=address, progress=progress)
    assert "killed" in seen and seen.index("killed") < len(seen) - 1  # tasks finished after the kill
    assert summary.tasks_run == reference.tasks_run and summary.tasks_failed == reference.tasks_failed
    assert [(round(o.objective, 7), o.members) for o in summary.optima] == [
        (round(o.objective, 7), o.members) for o in reference.optima
    ]
    assert time.perf_counter() - t0 < 60
