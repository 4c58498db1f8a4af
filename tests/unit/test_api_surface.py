"""The top-level API a notebook meets: its names, --version, one-line reprs, help() with fields."""

import re
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import casadi_pm
from casadi_pm.cli import calibrate as calibrate_cli
from casadi_pm.cli import optimize as cli

ROOT = Path(__file__).resolve().parents[2]


def test_top_level_names_are_the_api():
    from casadi_pm import api, calibration_api, machine

    assert casadi_pm.fk is machine.fk and casadi_pm.ik is machine.ik
    assert casadi_pm.calibrate is calibration_api.calibrate and casadi_pm.pareto is api.pareto
    assert casadi_pm.jacobian_at is api.jacobian_at is machine.jacobian_at
    for name in casadi_pm.__all__:
        assert getattr(casadi_pm, name) is not None


def test_search_is_the_subpackage_and_calls_the_api(monkeypatch):
    """casadi_pm.search is the subpackage (every import idiom of its modules works) and, called,
    api.search with its signature."""
    import inspect

    import casadi_pm.search.engine as engine
    from casadi_pm import api

    assert casadi_pm.search is sys.modules["casadi_pm.search"] and casadi_pm.search.engine is engine
    assert inspect.signature(casadi_pm.search) == inspect.signature(api.search)
    seen = []
    monkeypatch.setattr(api, "search", lambda *a, **k: seen.append((a, k)) or "done")
    assert casadi_pm.search("problem.yaml", starts=3) == "done"
    assert seen == [(("problem.yaml",), {"starts": 3})]


@pytest.mark.parametrize("main, prog", [(cli.main, "pm-optimize"), (calibrate_cli.main, "pm-calibrate")])
def test_version_is_the_package_metadata(main, prog, capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    declared = re.search(r'(?m)^version = "([^"]+)"', (ROOT / "pyproject.toml").read_text()).group(1)
    out = capsys.readouterr().out.strip()
    assert version("casadi_pm") == declared
    assert re.fullmatch(rf"{prog} {re.escape(declared)} \(casadi {re.escape(version('casadi'))}\)", out), out


def test_reprs_are_one_short_line(paper_problem, paper_run):
    _, result, _ = paper_run
    assert repr(paper_problem) == (
        "Problem('paper_example': dh_loops, 6 actuators, 1 actuator pose, 3 design variables, objective precision)"
    )
    s = result.solver
    assert repr(result) == (
        f"Result('paper_example': optimisation converged ({s.status}, {s.iterations} iterations), 1 pose, "
        f"precision {result.objective.initial:.6g} -> {result.objective.final:.6g})"
    )
    mode = result.poses[0].initial.selected
    for record in (result.poses[0], mode, result.solver, result.design, result.constraints):
        text = repr(record)
        assert "\n" not in text and len(text) <= 240, text
    assert repr(mode).startswith("Mode(joints={30 keys}, actuators={6 keys}, platform_point=array(3), ")


def test_help_shows_the_fields():
    for cls in (casadi_pm.Result, casadi_pm.Problem, casadi_pm.PlatformState):
        doc = cls.__doc__ or ""
        assert "Fields:" in doc
        names = list(cls.__dataclass_fields__)
        missing = [f for f in names if not re.search(rf"\b{f}\b", doc.split("Fields:")[1])]
        assert not missing, f"{cls.__name__}: {missing}"
