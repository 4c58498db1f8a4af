"""``--pareto compliance,dynamic_force``: the dynamic leg force along a timed trajectory as a Pareto
objective (design/pareto.py, precision/dynamics.py), each point's dynamic force against the
plain NumPy Newton-Euler + virtual work of tests/oracles/test_dynamic_forces.py at its design;
the pairs the problem cannot carry refused before any solve (exit 2, one line)."""

import numpy as np
import pytest
import yaml

import casadi_pm
from tests.oracles.test_dynamic_forces import _design, _numpy_forces


@pytest.fixture(autouse=True)
def no_compile(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def _inside(problem, design):
    return {d.name: min(max(design[d.name], d.lower), d.upper) for d in problem.design}


def test_a_compliance_dynamic_force_front():
    """3 points on the 21-sample manoeuvre: monotone (compliance rises, the dynamic force falls),
    the interior point's dynamic force within its eps, and every point's dynamic force the NumPy
    Newton-Euler maximum at its design (analyze of that design)."""
    data = _design()
    problem = casadi_pm.load_problem(data)
    res = casadi_pm.api.pareto(problem, "compliance,dynamic_force", 3)
    pts = res.pareto.points
    assert len(pts) == 3 and all(p.success for p in pts)
    f1 = [p.objectives["compliance"] for p in pts]
    f2 = [p.objectives["dynamic_force"] for p in pts]
    assert all(b >= a - 1e-12 for a, b in zip(f1, f1[1:])) and all(b <= a + 1e-9 for a, b in zip(f2, f2[1:]))
    assert f2[0] > 1.01 * f2[-1]  # the two objectives do trade
    assert pts[1].objectives["dynamic_force"] <= pts[1].eps * (1 + 1e-6)
    for p in pts:
        again = casadi_pm.analyze(problem.with_design(_inside(problem, p.design)))
        ref = np.abs(_numpy_forces(data, again, "initial")).max()
        assert p.objectives["dynamic_force"] == pytest.approx(ref, rel=1e-7)


@pytest.mark.parametrize(
    "drop, says",
    [
        ("duration", "pareto: compliance,dynamic_force: dynamic_force is the leg forces along a timed trajectory"),
        ("payload", "pareto: compliance,dynamic_force: dynamic_force needs the moving mass"),
    ],
)
def test_incompatible_pairs_are_refused(tmp_path, capsys, drop, says):
    from casadi_pm.cli import optimize as cli

    data = _design()
    if drop == "duration":
        del data["workspace"]["trajectory"]["duration"]
    else:
        del data["payload"]
        data["load"] = {"force": [0, 0, -100]}
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "never"
    assert cli.main([str(path), "-o", str(out), "--pareto", "compliance,dynamic_force"]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
    assert not out.exists()


def test_unknown_kind_lists_dynamic_force(tmp_path, capsys):
    from casadi_pm.cli import optimize as cli

    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(_design()))
    assert cli.main([str(path), "-o", str(tmp_path / "x"), "--pareto", "precision,stiffness"]) == 2
    err = capsys.readouterr().err
    assert "unknown objective kind 'stiffness'; expected one of precision, force, compliance, dynamic_force" in err
