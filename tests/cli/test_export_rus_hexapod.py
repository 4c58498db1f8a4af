"""The 6-RUS (model: rus_hexapod) and the MJCF export: the report is written; the export
refuses it (its legs' base points ride on the cranks, the export takes legs that are lines
from a base point to a platform point) by a one-line message and exit 2, and writes no
model file.  The URDF export refuses it before any work (tests/cli/test_export_urdf.py)."""

from pathlib import Path

import pytest

from casadi_pm.cli.optimize import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


@pytest.mark.parametrize(("flag", "target", "name"), [("--export-mjcf", "MuJoCo", "m.xml")])
def test_exports_refuse_the_cranks(tmp_path, capsys, flag, target, name):
    problem = tmp_path / "rus_one.yaml"
    problem.write_text(
        f"extends: {ROOT / 'problems' / 'rus_hexapod.yaml'}\nposes:\n  - q: [1.15, -3.54, -2.51, 1.09, 5.94, 4.63]\n"
    )
    out, model = tmp_path / "out", tmp_path / name
    code = main([str(problem), "--analyze-only", "-o", str(out), "--no-plots", "--quiet", flag, str(model)])
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("pm-optimize:")]
    assert code == 2 and "Traceback" not in err and len(errors) == 1
    assert errors[0].startswith(f"pm-optimize: error in problem file: {problem}: ")
    assert errors[0].endswith(
        f"legs: cannot export to {target}: the base joint centre of leg 1 (q_1) is not fixed on the base (it moves "
        "with the actuators by 40 per unit of q); only legs that are lines from a base point to a platform point "
        "can be exported"
    )
    assert not model.exists()
    assert "Pose 1: q = (1.15, -3.54, -2.51, 1.09, 5.94, 4.63) deg" in (out / "report.md").read_text()  # as written
