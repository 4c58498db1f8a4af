"""A doubtful calibration says so (casadi_pm/precision/calibration/plausibility.py ``fit_warnings``,
``suspect_rows``): the shipped measurements give no warning; one gross outlier is named by
its file line; angles written in degrees, or the wrong problem file, are called out; and
calibrated.yaml carries the warnings in its header."""

import math
from pathlib import Path

import pytest

import casadi_pm
from support import edited_csv

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "hexapod_calibration.yaml"
CSV = ROOT / "problems" / "hexapod_calibration_measurements.csv"


@pytest.fixture(autouse=True)
def _no_compiled_code(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def _edited(tmp_path, edit) -> tuple:
    """A copy of the shipped CSV with ``edit(fields, header, k)`` applied to data row k;
    returns (path, the 1-based file line of data row 7)."""
    return edited_csv(CSV, tmp_path, edit, 7)


def test_shipped_measurements_raise_no_warning():
    result = casadi_pm.calibrate(PROBLEM, CSV)
    assert result.converged and result.warnings == () and result.outliers == ()


def test_one_outlier_is_named_by_its_line(tmp_path):
    def shift(fields, header, k):
        if k == 7:  # 1 mm on x: 1000 times the 1 um noise of the file
            fields[header.index("x")] = repr(float(fields[header.index("x")]) + 1e-3)

    path, line7 = _edited(tmp_path, shift)
    result = casadi_pm.calibrate(PROBLEM, path, outdir=tmp_path / "out")
    assert [line for line, _ in result.outliers] == [line7]
    assert any(f"line {line7}" in w for w in result.warnings)
    head = (tmp_path / "out" / "calibrated.yaml").read_text().splitlines()[:3]
    assert head[1].startswith("# WARNING: this calibration is doubtful")
    assert "## Warnings" in (tmp_path / "out" / "calibration.md").read_text()


def test_degrees_and_wrong_problem_are_called_out(tmp_path):
    def degrees(fields, header, k):
        for name in ("phi", "psi", "theta"):
            fields[header.index(name)] = repr(math.degrees(float(fields[header.index(name)])))

    path, _ = _edited(tmp_path, degrees)
    words = " ".join(casadi_pm.calibrate(PROBLEM, path).warnings)
    assert "were these degrees" in words and "times the stated noise" in words and "implausibly large" in words
    # the workspace hexapod has no tolerances: the deviations are judged against its size
    wrong = casadi_pm.calibrate(ROOT / "problems" / "hexapod_workspace.yaml", CSV)
    assert any("of the machine's size" in w for w in wrong.warnings)
