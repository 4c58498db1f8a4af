"""Measurement rows that are no measurements (casadi_pm/precision/calibration_inputs.py):
non-finite or absurd values, judged against the machine's size, are refused with their
file:line:column before anything is computed; exact copies of rows are warned about, on
stderr, in calibration.md and calibration.json, as making the standard deviations
meaningless."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.cli.calibrate import main
from casadi_pm.errors import ProblemError
from casadi_pm.precision.calibration_inputs import check_magnitudes
from casadi_pm.spec.measurements import read_measurements

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "hexapod_calibration.yaml"
CSV = ROOT / "problems" / "hexapod_calibration_measurements.csv"
SIZE = 0.5  # the shipped hexapod's base radius, the largest joint-centre distance from its frame's origin


@pytest.fixture(autouse=True)
def _no_compiled_code(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def shipped_lines():
    lines = CSV.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("q1,"))
    return lines[: header + 1], lines[header + 1 :], lines[header].split(",")


def with_field(tmp_path, column, value, row=3):
    """The shipped CSV with ``column`` of data row ``row`` (1-based) set to ``value``;
    (path, file line, 1-based character column of the field)."""
    head, rows, names = shipped_lines()
    fields = rows[row - 1].split(",")
    fields[names.index(column)] = value
    rows[row - 1] = ",".join(fields)
    path = tmp_path / "m.csv"
    path.write_text("\n".join(head + rows) + "\n")
    column_at = len(",".join(fields[: names.index(column)])) + 2
    return path, len(head) + row, column_at


@pytest.mark.parametrize(
    "column, value, expected",
    [
        ("q2", "1e200", "q2: expected |value| <= 1000 S (the machine's size S = 0.5"),
        ("q2", "600", "q2: expected |value| <= 1000 S"),  # 600 m of leg on a 0.5 m machine
        ("z", "-1e12", "z: expected |coordinate| <= 1000 S"),
        ("theta", "5000", "theta: expected |angle| <= 1000 rad"),
        ("sigma", "1e200", "sigma: expected 0 or a standard deviation between 1e-15 S and S"),
        ("sigma", "1e-160", "sigma: expected 0 or a standard deviation between 1e-15 S and S"),
        ("sigma_q", "0.6", "sigma_q: expected 0 or a standard deviation between 1e-15 S and S"),
        ("sigma_angle", "2", "sigma_angle: expected 0 or between 1e-15 and 1 rad"),
        ("sigma_angle", "1e-16", "sigma_angle: expected 0 or between 1e-15 and 1 rad"),
    ],
)
def test_absurd_values_are_refused_with_file_line_column(tmp_path, capsys, column, value, expected):
    """Before: a huge q gave exit 0, "converged", residual RMS inf and every deviation
    "0 +- inf"; huge sigmas gave "0 +- 0"."""
    path, line, col = with_field(tmp_path, column, value)
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{path}:{line}:{col}: {expected}" in err
    assert "no measurement of this machine" in err
    assert not (tmp_path / "out" / "calibration.json").exists()


def test_the_bounds_are_the_stated_rule():
    """1000 S passes, just above is refused (S = 0.5 m here); likewise the sigmas' bounds."""
    problem = casadi_pm.load_problem(PROBLEM)
    meas = read_measurements(CSV, problem.actuators, problem.platform.euler)
    acts = problem.actuators
    for field, index, edge in [("q", (0, 1), 1e3 * SIZE), ("point", (2, 0), -1e3 * SIZE), ("euler", (1, 2), 1e3)]:
        values = getattr(meas, field).copy()
        values[index] = edge
        check_magnitudes(replace(meas, **{field: values}), SIZE, acts)
        values[index] = edge * (1 + 1e-9)
        with pytest.raises(ProblemError, match="no measurement of this machine"):
            check_magnitudes(replace(meas, **{field: values}), SIZE, acts)
    # sigma, sigma_angle, sigma_q: 0 (exact), or between 1e-15 S (1e-15 rad) and S (1 rad)
    for k, low, high in [(0, 1e-15 * SIZE, SIZE), (1, 1e-15, 1.0), (2, 1e-15 * SIZE, SIZE)]:
        for inside, outside in [(0.0, None), (low, low * (1 - 1e-9)), (high, high * (1 + 1e-9))]:
            sigma = meas.sigma.copy()
            sigma[5, k] = inside
            check_magnitudes(replace(meas, sigma=sigma), SIZE, acts)
            if outside is not None:
                sigma[5, k] = outside
                with pytest.raises(ProblemError, match=":55:"):
                    check_magnitudes(replace(meas, sigma=sigma), SIZE, acts)


def test_non_finite_values_given_to_the_python_api_are_refused():
    problem = casadi_pm.load_problem(PROBLEM)
    meas = read_measurements(CSV, problem.actuators, problem.platform.euler)
    q = meas.q.copy()
    q[4, 2] = np.nan
    with pytest.raises(ProblemError, match=r"hexapod_calibration_measurements.csv:54:\d+: q3: expected a finite"):
        casadi_pm.calibrate(PROBLEM, replace(meas, q=q))
    bare = replace(meas, q=q, field_columns=None)  # built in Python, no file columns: the line and the column's name
    with pytest.raises(ProblemError, match="line 54, column q3: q3: expected a finite number, found nan"):
        casadi_pm.calibrate(PROBLEM, bare)


def test_copies_of_one_row_are_warned_about_everywhere(tmp_path, capsys):
    """50 copies of one row: 6 "identified" deviations with a standard deviation of 1e-17 m
    and no warning before."""
    head, rows, _ = shipped_lines()
    path = tmp_path / "copies.csv"
    path.write_text("\n".join(head + [rows[0]] * 50) + "\n")
    out = tmp_path / "out"
    assert main([str(PROBLEM), str(path), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    first = len(head) + 1
    expected = f"49 of the 50 rows are exact copies of earlier rows (line {first + 1} = line {first}"
    assert expected in err and "every standard deviation are not meaningful" in err
    data = json.loads((out / "calibration.json").read_text())
    assert data["identifiability"]["rank"] == 6
    assert any(expected in w and "not meaningful" in w for w in data["warnings"])
    md = (out / "calibration.md").read_text()
    assert md.index("## Warnings") < md.index(expected)


def test_one_copied_row_among_distinct_ones(tmp_path):
    head, rows, _ = shipped_lines()
    path = tmp_path / "m.csv"
    path.write_text("\n".join(head + rows + [rows[9]]) + "\n")
    (words,) = [w for w in casadi_pm.calibrate(PROBLEM, path).warnings if "exact copies" in w]
    last = len(head) + len(rows) + 1
    assert f"1 of the 51 rows are exact copies of earlier rows (line {last} = line {len(head) + 10})" in words
    assert "the standard deviations are too small and not meaningful" in words


def test_residuals_beyond_floating_point_are_an_error_not_a_fit(tmp_path, monkeypatch, capsys):
    """Behind the bounds, the fit itself refuses overflowed residuals: with the lower sigma bound
    lifted, sigma 1e-160 made "converged" with every standard deviation nan; now exit 3 naming a row."""
    from casadi_pm.precision import calibration_inputs

    monkeypatch.setattr(calibration_inputs, "EXACT_SIGMA", 0.0)
    head, rows, names = shipped_lines()
    tiny = []
    for row in rows:
        fields = row.split(",")
        for s in ("sigma", "sigma_q", "sigma_angle"):
            fields[names.index(s)] = "1e-160"
        tiny.append(",".join(fields))
    path = tmp_path / "m.csv"
    path.write_text("\n".join(head + tiny) + "\n")
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 3
    err = capsys.readouterr().err
    assert "the whitened residuals overflow (largest on line" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "calibration.json").exists()
