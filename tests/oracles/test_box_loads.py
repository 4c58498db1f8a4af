"""Load constraints over a workspace box (casadi_pm/design/box_loads.py, box_exchange.py):
max_leg_force, max_deflection and min_frequency in the box search and the exchange.

Oracles: the DH-chain analysis (closure equations and Newton, numeric/analysis.py) and its
load records (precision/stiffness.py through results/, tested against NumPy virtual work in
test_stiffness.py) at poses the search did not choose, and the same limit on the box's centre
and corners solved as an ordinary pose problem."""

import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm.api import load_problem
from casadi_pm.design.box_exchange import BoxSearch, solve_box
from casadi_pm.design.optimize import optimize_design
from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from tests.oracles.test_box_exchange import analysed_maxima

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "problems" / "hexapod_workspace.yaml"
RANGE = {"x": [-0.2, 0.2], "y": [-0.2, 0.2], "z": [1.0, 1.3]}
PAYLOAD = {"mass": 100.0, "center_of_mass": [0, 0, 0.2], "inertia": [5, 5, 8, 0, 0, 0]}


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def _data(box, limits, **more):
    data = yaml.safe_load(SHIPPED.read_text())
    data["workspace"] = {"box": box, "box_search": {"samples": 256, **more}}
    data["stiffness"] = {"leg": {"k": 2e7}}
    data["payload"] = dict(PAYLOAD)
    data["constraints"] = {"stroke": data["constraints"]["stroke"], **limits}
    return data


def test_the_box_search_load_slacks_are_the_dh_analysis():
    """At random poses of a box with rotations, the box search's slacks of the three load limits
    (closed-form maps, J = A^-1) are the DH-chain analysis's (constraint_margins), with E A / L
    legs, joints in series and legs as bodies; a local search of each slack goes down from its start."""
    box = {**RANGE, "phi": [-0.05, 0.05], "theta": [-0.04, 0.06]}
    data = _data(box, {"max_leg_force": 400.0, "max_deflection": 3e-5, "min_frequency": 30.0})
    data["stiffness"] = {"leg": {"E": 2.1e11, "area": 1e-4}, "joints": {"k": 3e8}}
    data["payload"]["leg_mass"] = {"cylinder": {"mass": 6.0, "length": 0.6}, "piston": {"mass": 3.0, "length": 0.5}}
    problem = load_problem(data)
    search = BoxSearch(problem)
    design = np.asarray(problem.design_initial, float)
    rng = np.random.default_rng(22)
    lo, hi = search.lo, search.hi
    xs = lo + rng.uniform(size=(12, 6)) * (hi - lo)
    _, slack = search.evaluate(design, xs)
    for kind in ("max_leg_force", "max_deflection", "min_frequency"):
        ours = slack[kind]
        # one pose per analysis (analysed_maxima crosses points with orientations)
        theirs = np.array([analysed_maxima(problem, design, [x[:3]], [x[3:]])[1][kind][0] for x in xs])
        assert ours == pytest.approx(theirs, rel=1e-9, abs=1e-11), kind
        i = int(np.argmin(ours))
        down = search.refine(kind, design, xs[i])
        assert search.evaluate(design, down[None])[1][kind][0] <= ours[i] + 1e-12


def test_a_deflection_limit_off_the_pose_set_is_found_and_met():
    """max_deflection 1.45e-5 m (below the free optimum's 1.48e-5), the exchange started from the
    box's centre alone: the search finds the corners violating it, and the converged design keeps
    the deflection within it over a dense grid the DH chains analyse (within 1e-7 relative), at the
    objective of the same limit on the centre and corners solved as an ordinary pose problem."""
    data = _data(RANGE, {"max_deflection": 1.45e-5})
    problem = load_problem(data)
    centre_only = dataclasses.replace(problem, poses=problem.poses[:1])
    box = solve_box(centre_only, Analyzer(centre_only), quiet=True)
    assert box.converged
    first = box.rounds[0]
    assert first.worst_slack["max_deflection"] < -0.01 and first.violating > 0
    assert box.rounds[-1].worst_slack["max_deflection"] > -1e-7
    axes = [np.linspace(lo, hi, 6) for lo, hi in RANGE.values()]
    points = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    _, slack = analysed_maxima(problem, box.outcome.design, points)
    assert -1e-7 <= slack["max_deflection"].min() <= 1e-6  # met, and binding: the limit is active
    grid = dict(data)
    del grid["workspace"]
    grid["poses"] = [{"point": [0, 0, 1.15]}] + [{"point": list(p)} for p in itertools.product(*RANGE.values())]
    grid_problem = load_problem(grid)
    analyzer = Analyzer(grid_problem)
    start = analyzer.analyze_design(np.asarray(grid_problem.design_initial, float))
    outcome = optimize_design(grid_problem, analyzer, start, quiet=True)
    assert box.outcome.objective == pytest.approx(outcome.objective, rel=1e-6)


def test_result_and_report_say_the_loads_are_not_certified(tmp_path):
    """result.json and report.md say which properties the certificate proves and that the load
    limit is checked at the pose set and the search's poses only; the CLI's line too."""
    from casadi_pm.api import optimize

    data = _data(RANGE, {"max_leg_force": 400.0}, certify_seconds=20)
    optimize(load_problem(data), outdir=tmp_path / "r", plots=False, quiet=True)
    out = json.loads((tmp_path / "r" / "result.json").read_text())
    assert out["workspace_box"]["checked_at_found_poses_only"] == ["max_leg_force"]
    assert "max_leg_force" in out["workspace_box"]["certificate"]["not_certified"]
    assert out["certificate"]["not_covered"] == ["max_leg_force"]
    report = (tmp_path / "r" / "report.md").read_text()
    assert "Load constraints (max_leg_force): met at the pose set's poses" in report
    assert "**not certified** over the box" in report
    assert "Not covered by the certificate (checked by the box search only): max_leg_force" in report
    if out["certificate"]["certified"]:
        assert "(the properties it covers; not max_leg_force: see below)" in report


def test_a_box_still_refuses_the_compliance_objective():
    """The compliance objective over a box would need its entries in the closed-form maps and the
    certificate: refused with the key, one line."""
    data = _data(RANGE, {})
    data["objective"] = {"kind": "compliance"}
    with pytest.raises(ProblemError) as err:
        load_problem(data)
    assert err.value.path == "objective.kind"
    assert "\n" not in str(err.value)
