"""Fixtures of the search tests: the tiny one-leg problem (fast solves) as a mapping, and
Dask clusters of separate processes (``dask scheduler``, ``dask worker`` on 127.0.0.1)."""

from pathlib import Path

import pytest
import yaml
from dask_cluster import start_cluster, stop_cluster

TINY = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"


@pytest.fixture
def tiny_mapping():
    """tests/tiny_valid.yaml with a cheaper mode enumeration (40 starts find its 2 to 4 modes)."""
    mapping = yaml.safe_load(TINY.read_text())
    mapping["assembly"] = {"starts": 40, "seed": 0}
    return mapping


@pytest.fixture(autouse=True)
def no_compile(monkeypatch):
    """The tiny problem runs as fast on CasADi's VM: no gcc in this process nor in the Dask
    workers it starts (they inherit the environment, the tests' private cache included)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    monkeypatch.setenv("PYTHONWARNINGS", "ignore")


@pytest.fixture
def dask_cluster(tmp_path):
    """``start(n_workers)`` -> (address, procs, worker pids); every process stopped after the test."""
    started = []

    def start(n_workers):
        address, procs, pids = start_cluster(tmp_path, n_workers)
        started.extend(procs)
        return address, procs, pids

    yield start
    stop_cluster(started)
