"""The evaluation path of a run is chosen in one place (casadi_pm/codegen/evaluation.py) and
recorded as it ran: result.json ``evaluation`` and report.md say what the run called, read here
from an independent spy on CasADi's loader of compiled libraries (``casadi.external``)."""

import dataclasses
import json
from pathlib import Path

import casadi as ca
import pytest

import casadi_pm
from casadi_pm.codegen import cache
from casadi_pm.codegen.cache import find_compiler
from casadi_pm.codegen.evaluation import EXPAND_MAX_POSES
from casadi_pm.design.nlp import BLOCK_FUNCTIONS
from casadi_pm.memo import Memo
from casadi_pm.model.functions import HOT

ROOT = Path(__file__).resolve().parents[2]
PLANAR = ROOT / "problems" / "planar_3rpr.yaml"  # 5 poses: the pose block's path


@pytest.fixture
def loaded(monkeypatch):
    """The names of the compiled Functions the run loads (as in a new process: the libraries an
    earlier test loaded into this one are forgotten, so every load goes through casadi.external)."""
    monkeypatch.setattr(cache, "_memo", Memo("compiled_library", 64, "test"))
    names: list = []
    real = ca.external

    def spy(name, *args):
        names.append(name)
        return real(name, *args)

    monkeypatch.setattr(ca, "external", spy)
    return names


def _written(outdir):
    return json.loads((outdir / "result.json").read_text())["evaluation"], (outdir / "report.md").read_text()


def test_without_codegen_the_record_says_vm(tmp_path, monkeypatch, loaded):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    with pytest.warns(casadi_pm.ResultWarning):  # planar_3rpr ends on a bound
        casadi_pm.optimize(PLANAR, outdir=tmp_path / "out", quiet=True, plots=False)
    ev, report = _written(tmp_path / "out")
    assert loaded == []  # nothing compiled was called
    assert (ev["kinematics_path"], ev["nlp_path"]) == ("VM", "block_vm")
    assert "CASADI_PM_CODEGEN=0" in ev["kinematics"]
    assert "kinematics CasADi virtual machine (CASADI_PM_CODEGEN=0) (`VM`)" in report
    assert "(`block_vm`)" in report


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_with_codegen_the_record_says_c(tmp_path, monkeypatch, loaded):
    monkeypatch.delenv("CASADI_PM_CODEGEN", raising=False)
    with pytest.warns(casadi_pm.ResultWarning):
        casadi_pm.optimize(PLANAR, outdir=tmp_path / "out", quiet=True, plots=False)
    ev, report = _written(tmp_path / "out")
    assert set(HOT) <= set(loaded) and set(BLOCK_FUNCTIONS) <= set(loaded)
    assert (ev["kinematics_path"], ev["nlp_path"]) == ("C", "block_c")
    assert ev["kinematics"].startswith("generated C") and "(`C`)" in report and "(`block_c`)" in report


def test_few_poses_expand_and_an_analysis_has_no_nlp(tmp_path, monkeypatch, loaded):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    problem = casadi_pm.load_problem(PLANAR)
    few = dataclasses.replace(problem, poses=problem.poses[:EXPAND_MAX_POSES])
    with pytest.warns(casadi_pm.ResultWarning):
        result = casadi_pm.optimize(few, quiet=True, plots=False)
    assert (result.evaluation.kinematics_path, result.evaluation.nlp_path) == ("VM", "expanded_sx")
    analysis = casadi_pm.analyze(problem, outdir=tmp_path / "a", plots=False)
    ev, report = _written(tmp_path / "a")
    assert ev["kinematics_path"] == "VM" and "nlp_path" not in ev and analysis.evaluation.nlp_path is None
    assert loaded == []
