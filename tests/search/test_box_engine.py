"""A box workspace on the search's Dask engine (search/cluster.py): the box search's local
maximisations (design/box_workers.py) and the certificate's boxes (certify/runners.py) give
what the same work gives in this process, and a search on a box runs its exchange on the
cluster it started its tasks on."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm import api
from casadi_pm.design.box_exchange import BoxSearch
from casadi_pm.errors import ProblemError
from casadi_pm.search.cluster import Engine

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "problems" / "hexapod_workspace.yaml"
BOX = {"x": [-0.1, 0.1], "y": [-0.1, 0.1], "z": [1.0, 1.2], "phi": [-0.03, 0.03], "theta": [-0.03, 0.03]}


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


@pytest.fixture(scope="module")
def engine():
    """Worker PROCESSES, as the engine's own: with thread workers (processes=False) two IPOPT
    solves of the search ran at once in one process and aborted it now and then (Fatal Python
    error: Aborted, at the fixture's teardown, seen 2 times in ~10 runs under xdist)."""
    from distributed import Client, LocalCluster

    with pytest.MonkeyPatch.context() as mp:  # the workers inherit it: no gcc for the search's tasks
        mp.setenv("CASADI_PM_CODEGEN", "0")
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
    with cluster, Client(cluster) as client:
        yield Engine(client, None, f"Dask scheduler {cluster.scheduler_address}")


def box_problem(**search):
    data = yaml.safe_load(SHIPPED.read_text())
    data["workspace"] = {"box": BOX, "box_search": {"samples": 256, "certify_seconds": 20, **search}}
    return api.load_problem(data)


def test_the_local_maximisations_on_the_workers_find_the_same_poses(engine):
    problem = box_problem()
    design = np.asarray(problem.design_initial, float)
    here = BoxSearch(problem).worst(design, 1.0, 1e-3)
    there = BoxSearch(problem, engine).worst(design, 1.0, 1e-3)
    assert there[1][0] == pytest.approx(here[1][0], rel=1e-12)
    np.testing.assert_allclose(there[1][1], here[1][1], rtol=1e-12, atol=1e-12)
    assert [c.kind for c in there[0]] == [c.kind for c in here[0]] and len(here[0]) > 0
    assert [c.value for c in there[0]] == pytest.approx([c.value for c in here[0]], rel=1e-12)
    assert there[2] == pytest.approx(here[2])


def test_an_analysis_of_a_box_on_a_scheduler_certifies_the_same_bound(engine):
    problem = box_problem()
    here = api.analyze(problem, plots=False)
    there = api.analyze(problem, plots=False, scheduler=engine.client.scheduler.address)
    ch, ct = here.workspace_box.certificate, there.workspace_box.certificate
    assert ch.engine == "in-process" and ct.engine.startswith("Dask scheduler")
    assert ct.status == ch.status
    assert ct.bound == pytest.approx(ch.bound, rel=1e-3)
    assert there.workspace_box.largest_found == pytest.approx(here.workspace_box.largest_found, rel=1e-12)


def test_a_search_on_a_box_runs_its_exchange_on_the_search_cluster(engine, tmp_path):
    problem = box_problem()
    result = api.search(problem, starts=2, scheduler=engine.client.scheduler.address, plots=False, outdir=tmp_path)
    box = result.workspace_box
    assert "its local searches and certificate on Dask scheduler" in result.search.final, result.search.final
    assert box.converged, box.stop_reason
    assert box.certificate.engine.startswith("Dask scheduler"), box.certificate
    assert result.certificate.objective_bound >= box.largest_found * (1 - 1e-9), result.certificate


def test_an_engine_for_an_analysis_without_a_box_is_refused():
    with pytest.raises(ProblemError) as err:
        api.analyze(api.load_problem(SHIPPED), plots=False, workers=2)
    assert err.value.path == "--workers" and "workspace box" in str(err.value)
