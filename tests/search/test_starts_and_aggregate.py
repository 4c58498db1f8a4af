"""Start designs, the search section of the problem file, and clustering of optima (no Dask)."""

import numpy as np
import pytest

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.search import settings
from casadi_pm.search.aggregate import cluster_optima
from casadi_pm.search.starts import design_starts
from casadi_pm.search.tasks import TaskRecord


def test_start_zero_is_the_initial_design_and_the_others_fill_the_box(tiny_mapping):
    tiny_mapping["design"]["d1"]["upper"] = 5.0
    problem = casadi_pm.load_problem(tiny_mapping)
    starts = design_starts(problem, 8, seed=3)
    assert starts.shape == (8, 1)
    assert starts[0, 0] == pytest.approx(0.3)
    assert np.all((starts >= 0.1) & (starts <= 5.0))
    assert len(np.unique(np.round(starts[1:, 0], 12))) == 7
    np.testing.assert_array_equal(starts, design_starts(problem, 8, seed=3))  # seeded
    np.testing.assert_array_equal(starts[:5], design_starts(problem, 5, seed=3))  # more starts extend the list
    assert not np.allclose(starts, design_starts(problem, 8, seed=4))


def test_search_section_is_read_and_checked(tiny_mapping):
    tiny_mapping["search"] = {"starts": 5, "seed": 2, "modes_per_start": 1}
    problem = casadi_pm.load_problem(tiny_mapping)
    assert settings(problem) == {"starts": 5, "seed": 2, "modes_per_start": 1, "workers": None, "mlsl": True}
    assert settings(problem, mlsl=False)["mlsl"] is False
    assert settings(problem, starts=3, workers=1)["starts"] == 3
    tiny_mapping["search"] = {"starts": 5, "typo": 1}
    with pytest.raises(ProblemError, match="search"):
        casadi_pm.load_problem(tiny_mapping)
    tiny_mapping["search"] = {"workers": 0}
    with pytest.raises(ProblemError, match="search.workers"):
        casadi_pm.load_problem(tiny_mapping)
    tiny_mapping["search"] = {"mlsl": False}
    assert casadi_pm.load_problem(tiny_mapping).search.mlsl is False
    tiny_mapping["search"] = {"mlsl": "no"}
    with pytest.raises(ProblemError, match="search.mlsl"):
        casadi_pm.load_problem(tiny_mapping)


def test_optima_are_clustered_by_design_and_objective(tiny_mapping):
    problem = casadi_pm.load_problem(tiny_mapping)

    def rec(start, mode, d1, obj, success=True):
        return TaskRecord(start, mode, {"d1": 0.3}, final_design={"d1": d1}, objective=obj, success=success)

    tasks = [
        rec(0, 0, 0.5, 2.0),
        rec(0, 1, 0.5 + 1e-6, 2.0 + 1e-9),
        rec(1, 0, 0.8, 1.0),
        rec(2, 0, 0.5, 1.5),
        rec(3, 0, 0.9, 0.1, success=False),
    ]
    optima = cluster_optima(problem, tasks)
    assert [(o.objective, o.tasks) for o in optima] == [(1.0, 1), (1.5, 1), (2.0, 2)]
    assert optima[2].members == [[0, 0], [0, 1]]
    assert [t.optimum for t in tasks] == [2, 2, 0, 1, None]
