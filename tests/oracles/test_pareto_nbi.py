"""Normal boundary intersection on the 8-pose hexapod with a load (tests/problems/pareto_small.yaml,
whose precision / force front is not convex): every NBI point against an independent path,
the epsilon-constraint solve at the NBI point's own force (the same front, so the same
precision), on its quasi-normal (Phi beta + t n = F - F*), a KKT point of its NLP, monotone;
the same front on two Dask workers; the CLI's ``--pareto-method nbi`` and its refusals."""

import json
from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.design import nbi
from casadi_pm.search.pareto_run import Job, run_front, solve_point

SMALL = Path(__file__).resolve().parents[1] / "problems" / "pareto_small.yaml"
KINDS = ("precision", "force")


@pytest.fixture(autouse=True)
def no_compile(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


@pytest.fixture(scope="module")
def problem():
    return casadi_pm.load_problem(SMALL)


@pytest.fixture(scope="module")
def front(problem):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CASADI_PM_CODEGEN", "0")
        yield run_front(problem, KINDS, 5, method="nbi")


def test_nbi_points_are_on_the_epsilon_front_and_on_their_normals(problem, front):
    pts = front.points
    assert [p.role for p in pts] == ["anchor 1", "nbi", "nbi", "nbi", "anchor 2"] and all(p.success for p in pts)
    a1 = (pts[0].objectives["precision"], pts[0].objectives["force"])
    a2 = (pts[-1].objectives["precision"], pts[-1].objectives["force"])
    u = nbi.utopia(a1, a2)
    assert [p.beta[0] for p in pts[1:-1]] == pytest.approx([0.75, 0.5, 0.25])
    for p in pts:
        assert p.violations == [] and p.max_violation < 1e-8 and p.kkt_stationarity < 1e-6  # a KKT point
    for p in pts[1:-1]:
        f = np.array([p.objectives["precision"], p.objectives["force"]])
        t = nbi.t_of(u, p.beta, f[0])
        # on the quasi-normal through its foot: Phi beta + t n = F - F* (numbers recomputed in NumPy)
        assert np.allclose(nbi.reference(u, p.beta) + t * u.normal, f, rtol=1e-7, atol=0)
        assert p.nbi_t == pytest.approx(t) and p.normal_residual < 1e-6 and p.bound_met
        # this front is not convex: beyond the utopia line, away from the utopia point
        assert t < 0
        # another path: the epsilon constraint at the point's own force gives the same precision
        eps = solve_point(problem, KINDS, Job(p.index, "eps", f[1] * (1 + 1e-9)), list(p.design.values()))[0]
        assert eps.success and eps.objectives["precision"] == pytest.approx(f[0], rel=1e-6)
    f1 = [p.objectives["precision"] for p in pts]
    f2 = [p.objectives["force"] for p in pts]
    assert all(b > a for a, b in zip(f1, f1[1:])) and all(b < a for a, b in zip(f2, f2[1:]))


def test_two_dask_workers_give_the_same_nbi_front(problem, front):
    dask = run_front(problem, KINDS, 5, workers=2, method="nbi")
    assert "LocalCluster" in dask.engine and dask.incomplete is None
    for a, b in zip(front.points, dask.points):
        assert b.success and b.beta == a.beta
        for kind in KINDS:
            assert b.objectives[kind] == pytest.approx(a.objectives[kind], rel=1e-6)


def test_cli_nbi_writes_its_columns(tmp_path):
    from casadi_pm.cli import optimize as cli

    out = tmp_path / "front"
    argv = [str(SMALL), "--pareto", "precision,force", "--points", "3", "--pareto-method", "nbi"]
    assert cli.main(argv + ["-o", str(out), "--quiet", "--no-plots"]) == 0
    sec = json.loads((out / "result.json").read_text())["pareto"]
    assert sec["method"].startswith("normal boundary intersection") and sec["points"][1]["beta"] == [0.5, 0.5]
    md = (out / "pareto.md").read_text()
    assert "| beta | t | off normal |" in md and " + " in md.split("| 1 | nbi |")[1].split("|")[0]


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--pareto", "precision,force", "--pareto-method", "weighted"], "invalid choice: 'weighted'"),
        (["--pareto-method", "nbi"], "--pareto-method: only with --pareto"),
    ],
)
def test_cli_refuses_a_bad_method_before_any_solve(tmp_path, capsys, argv, says):
    from casadi_pm.cli import optimize as cli

    with pytest.raises(SystemExit) if "invalid" in says else _nothing():
        code = cli.main([str(SMALL), *argv, "-o", str(tmp_path / "x"), "--quiet"])
        assert code == 2
    assert says in capsys.readouterr().err
    assert not (tmp_path / "x" / "result.json").exists()


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False
