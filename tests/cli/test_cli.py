"""The command line: exit codes, printed summaries, and outputs written (or not)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import paper_pins
import pytest

from casadi_pm.cli.optimize import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "problems" / "paper_example.yaml"


def test_analyze_only_success_prints_the_modes(tmp_path, capsys):
    assert main([str(PAPER), "--analyze-only", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "6 assembly modes: every solution by homotopy (40 complex, 6 real" in out and "count certified" in out
    assert f"objective (initial design): {paper_pins.INITIAL_OBJECTIVE:.6f}" in out
    r = json.loads((tmp_path / "result.json").read_text())
    assert r["schema_version"] == 3 and r["evaluation"]["nlp"].startswith("none")


def test_optimize_success_exit_0(tmp_path, capsys):
    assert main([str(PAPER), "-o", str(tmp_path), "--quiet", "--no-plots"]) == 0
    out = capsys.readouterr().out
    moved = f"objective: {paper_pins.INITIAL_OBJECTIVE:.6f} -> {paper_pins.FINAL_OBJECTIVE:.6f}"
    assert "IPOPT: Solve_Succeeded" in out and moved in out
    assert (tmp_path / "report.md").exists() and not (tmp_path / "designs.png").exists()


def test_solver_failure_exits_1_and_writes_results(tmp_path):
    code = main([str(PAPER), "-o", str(tmp_path), "--quiet", "--max-iter", "2"])
    assert code == 1
    r = json.loads((tmp_path / "result.json").read_text())
    assert r["solver"]["success"] is False
    assert r["solver"]["status"] == "Maximum_Iterations_Exceeded"
    assert r["solver"]["iterations"] == 2
    assert "max_constraint_violation" in r["solver"] and "last_iterate" in r["solver"]
    assert (tmp_path / "report.md").exists() and (tmp_path / "designs.png").exists()


def test_unassemblable_pose_exits_3(tmp_path, capsys):
    path = tmp_path / "far.yaml"
    path.write_text(f"extends: {PAPER}\nposes: [{{q: [20, -20, -20, -20, -20, -20]}}]\nassembly: {{starts: 40}}\n")
    assert main([str(path), "--analyze-only", "-o", str(tmp_path / "out")]) == 3
    err = capsys.readouterr().err
    assert "no assembly mode found" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "result.json").exists()


def test_unwritable_output_exits_4_before_any_work(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = main([str(PAPER), "--analyze-only", "-o", str(blocker / "x")])
    err = capsys.readouterr().err
    assert code == 4 and "cannot write" in err and "Traceback" not in err


@pytest.mark.parametrize("value", ["-5", "abc"])
def test_bad_max_iter_is_refused(value, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(PAPER), "--max-iter", value])
    assert exc.value.code == 2 and "non-negative integer" in capsys.readouterr().err


def test_fixed_geometry_analyses_and_refuses_optimisation(tmp_path, capsys):
    """No design variables: analysis works, optimisation is refused with a clear message."""
    text = (ROOT / "tests" / "tiny_valid.yaml").read_text().replace("a: d1", "a: 0.3")
    text = text.replace("design:\n  d1: {initial: 0.3, lower: 0.1, upper: 1.0}\n", "")
    path = tmp_path / "fixed.yaml"
    path.write_text(text)
    assert main([str(path), "--analyze-only", "-o", str(tmp_path / "a")]) == 0
    assert "(fixed geometry)" in capsys.readouterr().out
    assert main([str(path), "-o", str(tmp_path / "b"), "--quiet"]) == 2
    assert "no design variables" in capsys.readouterr().err


def test_module_entry_point_runs(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "casadi_pm.cli.optimize", str(PAPER), "--analyze-only", "-o", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "result.json").exists()


def test_blas_threads_default_to_one_and_a_user_setting_is_kept(monkeypatch):
    from casadi_pm.cli import optimize as cli

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    cli.single_threaded_blas()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    cli.single_threaded_blas()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2"
