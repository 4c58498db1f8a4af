"""The certified accuracy map over a box (certify/region_map.py) against an independent plain
NumPy evaluation of max |dP/dq| (the one of test_certificate_soundness.py): in every (x, y)
cell, the certified bound is at least the largest value of dense seeded poses of that cell's
slab plus local maximisation from the best of them, and where the map says a cell is within
its tolerance, the bound is at most (1 + rtol) times the value it says is reached there."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import minimize

from casadi_pm import api
from casadi_pm.certify import certify_box
from casadi_pm.design.pose_map import PoseMap
from casadi_pm.errors import ProblemError
from casadi_pm.output.region_figure import region_figure
from support import numpy_max_entry

ROOT = Path(__file__).resolve().parents[2]
LO = np.array([-0.2, -0.2, 1.0, -0.05, 0.0, -0.05])
HI = np.array([0.2, 0.2, 1.3, 0.05, 0.0, 0.05])


def _grid(rows):
    return np.array([[np.nan if v is None else v for v in row] for row in rows], float)


def _cell_maxima(problem, design, edges_x, edges_y, per_cell=300):
    b, c = (np.asarray(v).T for v in PoseMap(problem).joints(design, np.zeros(6)))
    rng = np.random.default_rng(3)
    out = np.zeros((len(edges_y) - 1, len(edges_x) - 1))
    for j in range(len(edges_y) - 1):
        for i in range(len(edges_x) - 1):
            lo, hi = LO.copy(), HI.copy()
            lo[:2], hi[:2] = (edges_x[i], edges_y[j]), (edges_x[i + 1], edges_y[j + 1])
            width = np.where(hi > lo, hi - lo, 1.0)
            xs = lo + rng.uniform(0, 1, (per_cell, 6)) * (hi - lo)
            vals = np.array([numpy_max_entry(b, c, x) for x in xs])
            best = float(vals.max())
            x0 = xs[int(np.argmax(vals))]
            res = minimize(
                lambda u, lo=lo, hi=hi: -numpy_max_entry(b, c, lo + u * (hi - lo)),
                (x0 - lo) / width,
                method="L-BFGS-B",
                bounds=[(0, 1)] * 6,
            )
            out[j, i] = max(best, -float(res.fun))
    return out


def test_every_cell_bound_holds_and_is_within_its_tolerance():
    problem = api.load_problem(ROOT / "problems" / "hexapod_workspace.yaml")
    design = np.asarray(problem.design_initial, float)
    cert = certify_box(problem, design, LO, HI, rtol=1e-2, region_cells=4, region_rtol=0.03, region_seconds=60)
    m = cert.region
    bound, reached = _grid(m["certified"]), _grid(m["reached"])
    assert bound.shape == (4, 4) and m["cells_within_rtol"] == 16
    true = _cell_maxima(problem, design, m["x_edges"], m["y_edges"])
    assert np.all(bound >= true * (1 - 1e-9)), (bound - true).min()
    assert np.all(bound <= (1 + 0.03) * reached * (1 + 1e-12))
    # never looser than the whole box's bound, but for the grid's 6 digits rounded up
    # (a capped cell at 1.193016715 is printed 1.19302)
    digit = 10.0 ** (np.floor(np.log10(cert.bound)) - 5)
    assert np.all(bound <= cert.bound + digit)
    # the certificate's worst pose is in its cell (six digits, rounded down)
    assert np.nanmax(reached) >= cert.reached * (1 - 2e-6)
    # the map is not one colour: the cells differ by more than its tolerance
    assert bound.max() / bound.min() > 1.03


def test_the_figure_draws_the_two_grids_of_the_result(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = yaml.safe_load((ROOT / "problems" / "hexapod_workspace.yaml").read_text())
    data["workspace"] = {
        "box": {"x": [-0.1, 0.1], "y": [-0.1, 0.1], "z": [1.0, 1.2], "phi": [-0.02, 0.02]},
        "box_search": {"samples": 128, "map_cells": 3, "map_rtol": 0.002, "map_seconds": 20},
    }
    result = api.analyze(api.load_problem(data), plots=False)
    m = result.workspace_box.certificate.region_map
    fig = region_figure(result, "t")
    meshes = [ax.collections[0].get_array() for ax in fig.axes if ax.get_title()]  # the panels, not colour bars
    np.testing.assert_allclose(np.ma.filled(meshes[0], np.nan).ravel(), _grid(m["reached"]).ravel())
    np.testing.assert_allclose(np.ma.filled(meshes[1], np.nan).ravel(), _grid(m["certified"]).ravel())
    assert m["cells_within_rtol"] == 9 and len(set(np.ravel(m["certified"]))) > 1


@pytest.mark.parametrize(
    "key, value, says",
    [("map_cells", 33, "0 (no map) .. 32"), ("map_rtol", 1.5, "below 1"), ("map_seconds", -1, "0 .. 86400")],
)
def test_bad_map_settings_are_refused_with_their_key(key, value, says):
    data = yaml.safe_load((ROOT / "problems" / "hexapod_region.yaml").read_text())
    data["workspace"].setdefault("box_search", {})[key] = value
    with pytest.raises(ProblemError) as err:
        api.load_problem(data)
    assert err.value.path == f"workspace.box_search.{key}" and says in str(err.value)
