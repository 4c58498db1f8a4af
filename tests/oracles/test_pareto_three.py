"""Three-objective fronts (``--pareto a,b,c --pareto-method nbi``: the simplex lattice of beta,
design/nbi.py) on the 8-pose hexapod with a load, leg stiffness and a payload: every point's
objectives by ``analyze`` of its design, the bounds F <= F* + Phi beta + t n recomputed in NumPy
from the anchors, the epsilon constraint at each point's own objectives 2 and 3 reaching no
lower objective 1 (an independent solve), and the combinations that cannot be computed refused
before any solve (exit 2)."""

from pathlib import Path

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.search.pareto_run import Job, run_front, solve_point

SMALL = Path(__file__).resolve().parents[1] / "problems" / "pareto_small.yaml"
KINDS = ("precision", "force", "compliance")


@pytest.fixture(autouse=True)
def no_compile(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def _path(tmp_path):
    data = yaml.safe_load(SMALL.read_text())
    data["extends"] = str(SMALL.parent / data["extends"])
    data["stiffness"] = {"leg": {"E": 2.1e11, "area": 1.0e-4}}
    data["payload"] = {"mass": 50.0, "center_of_mass": [0.0, 0.0, 0.1], "inertia": [1, 1, 1.5, 0, 0, 0]}
    path = tmp_path / "three.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _kind(problem, kind):
    import dataclasses

    return dataclasses.replace(problem, objective=dataclasses.replace(problem.objective, kind=kind))


def test_a_three_objective_front_on_its_simplex(tmp_path):
    problem = casadi_pm.load_problem(_path(tmp_path))
    run = run_front(problem, KINDS, 7, method="nbi")  # 6 points: 2 divisions
    pts = run.points
    assert len(pts) == 6 and all(p.success for p in pts)
    assert [p.role for p in pts] == ["anchor 1", "nbi", "anchor 2", "nbi", "nbi", "anchor 3"]
    f = np.array([[p.objectives[k] for k in KINDS] for p in pts])
    anchors = f[[0, 2, 5]]  # anchors[j] minimises objective j
    for j in range(3):
        assert anchors[j, j] == pytest.approx(f[:, j].min(), rel=1e-6)
    f_star = np.diag(anchors)
    phi = anchors.T - f_star[:, None]
    normal = -phi.sum(axis=1)
    for i, p in enumerate(pts):
        for k in KINDS:  # another path: the analysis of the point's design
            design = {d.name: min(max(p.design[d.name], d.lower), d.upper) for d in problem.design}
            again = casadi_pm.analyze(_kind(problem, k).with_design(design))
            assert again.objective.initial == pytest.approx(p.objectives[k], rel=1e-7)
        if p.beta is None:
            continue
        assert p.violations == [] and p.kkt_stationarity < 1e-6 and p.max_violation < 1e-8 and p.bound_met
        goal = f_star + phi @ np.array(p.beta) + p.nbi_t * normal  # F* + Phi beta + t n, in NumPy
        assert np.all(f[i] <= goal * (1 + 1e-6) + 1e-12)
        # the epsilon constraint at this point's objectives 2 and 3 finds no better objective 1
        job = Job(p.index, "eps", f[i, 1] * (1 + 1e-9), 0.0, None, None, f[i, 2] * (1 + 1e-9), 0.0)
        eps = solve_point(problem, KINDS, job, list(p.design.values()))[0]
        assert eps.success and eps.objectives["precision"] >= f[i, 0] * (1 - 1e-6) - 1e-12


def test_cli_writes_a_three_objective_front(tmp_path):
    from casadi_pm.cli import optimize as cli

    out = tmp_path / "front"
    argv = [str(_path(tmp_path)), "--pareto", ",".join(KINDS), "--points", "3", "--pareto-method", "nbi"]
    assert cli.main(argv + ["-o", str(out), "--quiet"]) == 0
    md = (out / "pareto.md").read_text()
    assert "| point | role | bound on force | bound on compliance | precision | force | compliance |" in md
    assert "three objectives: 3 points" in md and (out / "pareto.png").is_file()
    # its text is the three-objective NBI's, not the two-objective epsilon method's (trial 12)
    assert "all three objectives recomputed" in md and "- normal boundary intersection: point k" in md
    assert "the interior points are epsilon-constraint solves" not in md
    assert "objective 3 bounded likewise" in md and "[N]" in md


@pytest.mark.parametrize(
    "kinds, method, says",
    [
        ("precision,force,compliance", None, "three objectives are computed by normal boundary intersection only"),
        ("precision,force,force", "nbi", "three objectives must be three different kinds"),
        ("precision,force,compliance,dynamic_force", "nbi", "expected two or three objective kinds"),
    ],
)
def test_three_objective_combinations_that_cannot_be_computed_are_refused(tmp_path, capsys, kinds, method, says):
    from casadi_pm.cli import optimize as cli

    argv = [str(_path(tmp_path)), "--pareto", kinds, "-o", str(tmp_path / "x"), "--quiet"]
    code = cli.main(argv + (["--pareto-method", method] if method else []))
    err = capsys.readouterr().err
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x" / "result.json").exists()
