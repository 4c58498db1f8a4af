"""Shared fixtures: the paper's example (section 4) loaded, analysed and optimised once."""

import os
from pathlib import Path

import numpy as np
import pytest

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import load_problem
from extras import EXTRAS, missing
from support import solve

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
PAPER = ROOT / "problems" / "paper_example.yaml"


def pytest_addoption(parser):
    parser.addoption(
        "--require-extras",
        action="store_true",
        help="fail, not skip, a test whose optional extra (needs_mujoco, needs_browser) is missing: .ci/run "
        "installs every extra, so there a missing one is a broken install",
    )


def pytest_runtest_setup(item):
    """A test marked with an optional extra (tests/extras.py) is skipped, with the reason,
    where the extra is missing; failed instead under --require-extras."""
    for marker in sorted({m.name for m in item.iter_markers()} & set(EXTRAS)):
        reason = missing(marker)
        if reason is None:
            continue
        if item.config.getoption("--require-extras"):
            pytest.fail(f"{reason} (--require-extras)", pytrace=False)
        pytest.skip(reason)


@pytest.fixture(scope="session", autouse=True)
def figures_in_process():
    """Figures drawn in the test process (CASADI_PM_FIGURE_WORKERS=0): a forked figure worker
    imports matplotlib afresh for every run, which on two cores shared by two pytest workers
    costs more than it saves; the worker path has its own tests (tests/unit/test_figure_pool.py)."""
    old = os.environ.get("CASADI_PM_FIGURE_WORKERS")
    os.environ["CASADI_PM_FIGURE_WORKERS"] = "0"
    yield
    if old is None:
        os.environ.pop("CASADI_PM_FIGURE_WORKERS", None)
    else:
        os.environ["CASADI_PM_FIGURE_WORKERS"] = old


@pytest.fixture(scope="session", autouse=True)
def private_compile_cache(tmp_path_factory):
    """Tests write only to temporary folders: the compiled-code cache included.  Under
    pytest-xdist the workers share one (the cache is content-addressed and writes by
    rename, so two workers compiling the same code at once is safe), in the run's
    temporary root."""
    old = os.environ.get("CASADI_PM_CACHE")
    if os.environ.get("PYTEST_XDIST_WORKER"):
        cache = tmp_path_factory.getbasetemp().parent / "compile_cache"
        cache.mkdir(mode=0o700, exist_ok=True)
    else:
        cache = tmp_path_factory.mktemp("compile_cache")
    os.environ["CASADI_PM_CACHE"] = str(cache)
    yield
    if old is None:
        os.environ.pop("CASADI_PM_CACHE", None)
    else:
        os.environ["CASADI_PM_CACHE"] = old


@pytest.fixture(scope="session")
def paper_problem():
    return load_problem(PAPER)


@pytest.fixture(scope="session")
def paper_analyzer(paper_problem):
    return Analyzer(paper_problem)


@pytest.fixture(scope="session")
def paper_initial(paper_analyzer):
    """Analysis of the paper's initial design at the paper's q (section 4)."""
    p = np.asarray(paper_analyzer.problem.design_initial)
    return p, paper_analyzer.analyze_design(p)


@pytest.fixture(scope="session")
def paper_run(paper_problem, paper_analyzer):
    """(analyzer, result, outcome) of optimising the paper's example once."""
    result, outcome = solve(paper_problem, paper_analyzer)
    return paper_analyzer, result, outcome
