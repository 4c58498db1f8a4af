"""The Pareto front (design/pareto.py, search/pareto_run.py, api.pareto) on an 8-pose
hexapod with a load (tests/problems/pareto_small.yaml): its points against independent
paths (the anchors against ``optimize`` with that objective kind alone, every point's
objectives against ``analyze`` of its design, feasibility by the report's own re-checks),
the front's order, its bounds, the same front on two Dask workers, and the geometry
helpers on hand-made fronts."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.design import pareto as front
from casadi_pm.search.pareto_run import run_front

SMALL = Path(__file__).resolve().parents[1] / "problems" / "pareto_small.yaml"
KINDS = ("precision", "force")


@pytest.fixture(autouse=True)
def no_compile(monkeypatch):
    """8 poses run as fast on CasADi's VM (no gcc here nor in the Dask workers started)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


@pytest.fixture(scope="module")
def problem():
    return casadi_pm.load_problem(SMALL)


@pytest.fixture(scope="module")
def result(problem):
    with pytest.MonkeyPatch.context() as mp:  # a module fixture runs before the function's monkeypatch
        mp.setenv("CASADI_PM_CODEGEN", "0")
        yield casadi_pm.api.pareto(problem, "precision,force", 5)


def _kind(problem, kind):
    return dataclasses.replace(problem, objective=dataclasses.replace(problem.objective, kind=kind))


def test_anchors_are_the_single_objective_optima(problem, result):
    pts = result.pareto.points
    for point, kind in ((pts[0], "precision"), (pts[-1], "force")):
        alone = casadi_pm.optimize(_kind(problem, kind), quiet=True)
        assert alone.converged and point.success
        assert point.objectives[kind] == pytest.approx(alone.objective.final, rel=1e-7)
        for name, value in alone.design.final.items():
            assert point.design[name] == pytest.approx(value, abs=1e-6)


def test_front_is_monotone_bounded_feasible_and_recomputed(problem, result):
    pf = result.pareto
    pts = pf.points
    assert [p.index for p in pts] == list(range(5)) and all(p.success for p in pts)
    eps = [p.eps for p in pts[1:-1]]
    # eps falls from anchor 1's force to anchor 2's, evenly
    assert eps == pytest.approx(list(np.linspace(pts[0].objectives["force"], pts[-1].objectives["force"], 5)[1:-1]))
    f1 = [p.objectives["precision"] for p in pts]
    f2 = [p.objectives["force"] for p in pts]
    # as eps grows (towards point 0) the least precision objective can only fall: f1 rises along the index
    assert all(b >= a - 1e-9 for a, b in zip(f1, f1[1:])) and f1[-1] > f1[0] * 1.01
    assert all(b <= a + 1e-9 for a, b in zip(f2, f2[1:])) and f2[0] > f2[-1] * 1.01
    for p in pts[1:-1]:
        assert p.bound_met and p.objectives["force"] <= p.eps * (1 + 1e-6)
    for p in pts:
        assert p.violations == []  # the report's independent re-checks at every pose
        assert p.max_violation < 1e-8 and p.kkt_stationarity < 1e-6
        # both objectives again by the analysis of the point's design (another path than the solve's)
        for kind in KINDS:
            again = casadi_pm.analyze(_kind(problem, kind).with_design(_inside(problem, p.design)))
            assert again.objective.initial == pytest.approx(p.objectives[kind], rel=1e-7)
    assert not any(p.dominated for p in pts)
    # the main result is the knee's design
    assert pf.knee is not None and pts[pf.knee].knee and "knee" in pf.main
    assert result.converged and result.objective.final == pytest.approx(pts[pf.knee].objectives["precision"], rel=1e-7)


def _loaded(data):
    """A problem from a mapping with ``extends`` (resolved by the file loader: written to a
    temporary file beside nothing else)."""
    import tempfile

    import yaml

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "problem.yaml"
        path.write_text(yaml.safe_dump(data))
        return casadi_pm.load_problem(path)


def _inside(problem, design):
    return {d.name: min(max(design[d.name], d.lower), d.upper) for d in problem.design}


def test_same_kinds_give_one_point(problem):
    res = casadi_pm.api.pareto(problem, ["precision", "precision"], 7)
    pf = res.pareto
    assert len(pf.points) == 1 and pf.knee is None and any("one point" in n for n in pf.notes)
    alone = casadi_pm.optimize(_kind(problem, "precision"), quiet=True)
    assert pf.points[0].objectives["precision"] == pytest.approx(alone.objective.final, rel=1e-7)


def test_two_dask_workers_give_the_same_front(problem):
    local = run_front(problem, KINDS, 4)
    dask = run_front(problem, KINDS, 4, workers=2)
    assert "LocalCluster" in dask.engine and dask.workers == 2 and dask.incomplete is None
    assert [p.index for p in dask.points] == [0, 1, 2, 3]
    for a, b in zip(local.points, dask.points):
        assert b.success
        for kind in KINDS:
            assert b.objectives[kind] == pytest.approx(a.objectives[kind], rel=1e-6)
    # the chunks: point 1 from anchor 1, point 2 from anchor 2 (index 3)
    assert [p.warm_start for p in dask.points] == ["initial design", "point 0", "point 3", "initial design"]


def test_cli_writes_the_front(tmp_path):
    from casadi_pm.cli import optimize as cli

    out = tmp_path / "front"
    code = cli.main([str(SMALL), "--pareto", "force,precision", "--points", "3", "-o", str(out), "--quiet"])
    assert code == 0
    for name in ("result.json", "report.md", "pareto.md", "pareto.png"):
        assert (out / name).is_file()
    data = json.loads((out / "result.json").read_text())
    sec = data["pareto"]
    assert sec["kinds"] == ["force", "precision"] and len(sec["points"]) == 3
    assert all(set(p["objectives"]) == {"force", "precision"} and p["design"] for p in sec["points"])
    md = (out / "pareto.md").read_text()
    assert "| point | role | bound on precision | force | precision |" in md and "epsilon-constraint solves" in md


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--pareto", "precision"], "expected two or three objective kinds"),
        (["--pareto", "precision,stiffness"], "unknown objective kind 'stiffness'"),
        (["--pareto", "precision,force", "--points", "1"], "expected an integer from 2 to 200"),
        (["--pareto", "precision,force", "--points", "100000"], "expected an integer from 2 to 200"),
        (["--pareto", "precision,force", "--starts", "4"], "cannot be combined with --starts"),
        (["--points", "5"], "only with --pareto"),
        (["--pareto", "precision,force", "--analyze-only"], "cannot be combined with --analyze-only"),
    ],
)
def test_cli_refuses_bad_options_before_any_solve(tmp_path, capsys, argv, says):
    from casadi_pm.cli import optimize as cli

    out = tmp_path / "never"
    assert cli.main([str(SMALL), "-o", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
    assert not out.exists()  # refused before the output folder was made


def test_force_without_a_load_is_refused(tmp_path, capsys):
    from casadi_pm.cli import optimize as cli

    tiny = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"
    assert cli.main([str(tiny), "-o", str(tmp_path / "x"), "--pareto", "precision,force"]) == 2
    assert "load: the force objective needs a load" in capsys.readouterr().err


def test_dominance_knee_and_non_convexity_on_hand_made_fronts():
    # (f1, f2): a convex front, a dominated point (index 2: worse than index 1 in both)
    v = np.array([[0.0, 1.0], [0.2, 0.5], [0.3, 0.6], [0.6, 0.2], [1.0, 0.0]])
    assert front.dominated(v).tolist() == [False, False, True, False, False]
    usable = np.ones(5, bool)
    # distance to the line x + y = 1 in the normalised objectives: 0.3/sqrt2, 0.1/sqrt2, 0.2/sqrt2
    assert front.knee(v, usable) == 1
    assert front.non_convex(v[[0, 1, 3, 4]], np.ones(4, bool)) == []
    # a bulge: the middle point above the chord of its neighbours
    bulge = np.array([[0.0, 1.0], [0.5, 0.8], [1.0, 0.0]])
    assert front.non_convex(bulge, np.ones(3, bool)) == [1]
    # failed points (NaN) are neither dominated nor the knee
    w = v.copy()
    w[1] = np.nan
    assert not front.dominated(w)[1] and front.knee(w, np.all(np.isfinite(w), axis=1)) == 3
    assert front.epsilons(0.5, 1.0, 4) == pytest.approx([5 / 6, 4 / 6])


def test_a_load_100_times_larger_scales_the_force_bound(problem):
    """Forces are divided by the load's size in the dimensionless NLP (design/scaling.py): with
    the load x 100 (solved with forces / 100) the bound eps must be divided too.  Every force is
    linear in the load, so the front is the same with its forces x 100."""
    big = dataclasses.replace(
        problem,
        load=dataclasses.replace(
            problem.load,
            force=tuple(100 * v for v in problem.load.force),
            moment=tuple(100 * v for v in problem.load.moment),
        ),
    )
    unit, scaled = run_front(problem, KINDS, 3), run_front(big, KINDS, 3)
    assert all(p.success for p in unit.points + scaled.points)
    assert scaled.points[1].eps == pytest.approx(100 * unit.points[1].eps, rel=1e-9)
    for a, b in zip(unit.points, scaled.points):
        assert b.objectives["force"] == pytest.approx(100 * a.objectives["force"], rel=1e-6)
        assert b.objectives["precision"] == pytest.approx(a.objectives["precision"], rel=1e-6)
        assert b.bound_met is not False


def test_the_exchange_solve_carries_the_bound(problem):
    """solver.exchange: always (design/exchange.py) solves each point on a subset of the poses and
    adds the poses beyond eps like violated ones: the same front as the whole NLP."""
    exchanged = dataclasses.replace(problem, solver=dataclasses.replace(problem.solver, exchange="always"))
    whole, sub = run_front(problem, KINDS, 3), run_front(exchanged, KINDS, 3)
    for a, b in zip(whole.points, sub.points):
        assert b.success and b.violations == []
        for kind in KINDS:
            assert b.objectives[kind] == pytest.approx(a.objectives[kind], rel=1e-6)
    assert sub.points[1].bound_met


def test_a_precision_compliance_front_with_leg_stiffness():
    """The compliance kind (precision/stiffness.py) on the same 8 poses with E A / L legs and a
    payload: 3 points, monotone, the compliance bound met, each point's compliance again by
    ``analyze`` of its design with that objective."""
    import yaml

    data = yaml.safe_load(SMALL.read_text())
    data["extends"] = str(SMALL.parent / data["extends"])
    data["stiffness"] = {"leg": {"E": 2.1e11, "area": 1.0e-4}}
    data["payload"] = {"mass": 50.0, "center_of_mass": [0.0, 0.0, 0.1], "inertia": [1, 1, 1.5, 0, 0, 0]}
    problem = _loaded(data)
    res = casadi_pm.api.pareto(problem, "precision,compliance", 3)
    pts = res.pareto.points
    assert all(p.success for p in pts) and len(pts) == 3
    f1 = [p.objectives["precision"] for p in pts]
    f2 = [p.objectives["compliance"] for p in pts]
    assert all(b >= a - 1e-9 for a, b in zip(f1, f1[1:])) and all(b <= a + 1e-9 for a, b in zip(f2, f2[1:]))
    assert pts[1].objectives["compliance"] <= pts[1].eps * (1 + 1e-6)
    for p in pts:
        again = casadi_pm.analyze(_kind(problem, "compliance").with_design(_inside(problem, p.design)))
        assert again.objective.initial == pytest.approx(p.objectives["compliance"], rel=1e-7)
