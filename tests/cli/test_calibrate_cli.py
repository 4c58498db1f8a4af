"""``pm-calibrate``: the shipped example, pose selection, exit codes, and bad measurement
files named by file:line:column like bad problem files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.cli.calibrate import main
from casadi_pm.errors import ProblemError
from casadi_pm.spec import measurements as measurements_module
from casadi_pm.spec.measurements import read_measurements


@pytest.fixture(autouse=True)
def _no_compiled_code(monkeypatch):
    """Nothing here is compiled C (set per test: a module-level setting would leak into
    the other test files of the same process)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "hexapod_calibration.yaml"
MEASUREMENTS = ROOT / "problems" / "hexapod_calibration_measurements.csv"
HEADER = "q1,q2,q3,q4,q5,q6,x,y,z,phi,psi,theta"
ROW = "0.62,0.66,0.66,0.64,0.64,0.62,0.0,0.0,0.6,0.0,0.1,0.0"


def test_shipped_example(tmp_path, capsys):
    """The README's command: converges, the residual drops to the noise level the file states,
    the platform-frame shift is flagged on stderr, the three files are written."""
    assert main([str(PROBLEM), str(MEASUREMENTS), "-o", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert "calibration of hexapod_calibration: 50 full poses (300 equations)" in out
    assert "identifiable combinations: 42" in out and "converged" in out
    assert err.count("warning: not identifiable") == 3 and "shift of the platform frame" in err
    data = json.loads((tmp_path / "calibration.json").read_text())
    assert data["converged"] and data["identifiability"]["rank"] == 42
    assert 0.6 < data["variance_factor"] < 1.5  # the sigma columns are the simulated noise
    assert data["residuals"]["before"]["weighted_rms"] > 10 * data["residuals"]["after"]["weighted_rms"]
    calibrated = casadi_pm.load_problem(tmp_path / "calibrated.yaml")
    assert calibrated.name == "hexapod_calibration_calibrated" and len(calibrated.mechanism.legs) == 6
    assert "## Not identifiable" in (tmp_path / "calibration.md").read_text()


def test_true_deviations_of_the_shipped_file_are_recovered(tmp_path):
    """The shipped CSV's header states the deviations it was simulated with: every identifiable
    combination of them is recovered within 3 sigma of the reported covariance."""
    true = {}
    for line in MEASUREMENTS.read_text().splitlines():
        if line.startswith("#   ") and " = " in line:
            name, value = line[1:].split(" = ")
            true[name.strip()] = float(value)
    res = casadi_pm.calibrate(PROBLEM, MEASUREMENTS)
    e_true = np.array([true[n] for n in res.parameters])
    v, s = res.identifiable_basis, res.scale
    z_err = v.T @ ((res.estimate - e_true) / s)
    cov_z = v.T @ (res.covariance / np.outer(s, s)) @ v
    assert np.all(np.abs(z_err) < 3 * np.sqrt(np.diag(cov_z)))


def test_select_poses_writes_a_measurement_file_template(tmp_path, capsys):
    assert main([str(PROBLEM), "--select-poses", "12", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "selected 12 of 189 workspace poses" in out and "O1 = " in out
    m = read_measurements(tmp_path / "calibration_poses.csv", casadi_pm.load_problem(PROBLEM).actuators)
    assert m.kind == "pose" and m.n == 12
    assert "Borm and Menq" in (tmp_path / "calibration_poses.md").read_text()


def test_console_script_exists():
    exe = Path(sys.executable).with_name("pm-calibrate")
    r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--select-poses" in r.stdout


def write(tmp_path, text, name="m.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, where, message",
    [
        ("q1,q2,q4,q5,q6,x,y,z\n" + "1,1,1,1,1,0,0,1\n", ":1:1:", "misses the column(s) q3"),
        (HEADER + "\n" + ROW.replace("0.66,", "abc,", 1) + "\n", ":2:6:", "q2: expected a finite number, found 'abc'"),
        (HEADER + "\n" + ROW.replace("0.66,", "nan,", 1) + "\n", ":2:6:", "q2: expected a finite number, found 'nan'"),
        (HEADER + "\n" + ROW.replace("0.66,", "1e999,", 1) + "\n", ":2:6:", "q2: expected a finite number"),
        (HEADER + "\n" + ROW.replace("0.66,", "1_0,", 1) + "\n", ":2:6:", "q2: expected a finite number"),
        (HEADER + "\n" + ROW + ",\n", ":2:1:", "expected 12 fields"),
        (
            "# comment\n" + HEADER + "\n" + ROW + ",1.0\n",
            ":3:1:",
            "expected 12 fields (as the header on line 2), found 13",
        ),
        (HEADER + ",colour\n" + ROW + ",1\n", f":1:{len(HEADER) + 2}:", "unknown column 'colour'"),
        (HEADER + ",x\n", f":1:{len(HEADER) + 2}:", "column 'x' is given twice"),
        ("q1,q2,q3,q4,q5,q6,x,y,z,phi\n", ":1:1:", "a full pose needs all three angles"),
        (HEADER + ",sigma\n" + ROW + ",-1\n", f":2:{len(ROW) + 2}:", "sigma: expected a standard deviation >= 0"),
        (ROW + "\n", ":1:1:", "a number: is the header line missing?"),
        (HEADER + "\n", ":2:1:", "expected measurement rows after the header"),
        # a spreadsheet's classic-Mac export: one line of hundreds of fields before ("expected at most 64 columns")
        ((HEADER + "\r" + ROW + "\r") * 60, f":1:{len(HEADER) + 1}:", "CR-only (classic Mac) line ends"),
        (HEADER + "\n" + ROW[:8] + "\r" + ROW[8:] + "\n", ":2:9:", "a carriage return (CR) not followed by a line"),
    ],
)
def test_bad_measurement_files_exit_2_with_file_line_column(tmp_path, capsys, text, where, message):
    path = write(tmp_path, text)
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"{path}{where}" in err and message in err
    assert not (tmp_path / "out" / "calibration.json").exists()


def test_carriage_returns_ending_lines_are_line_ends(tmp_path):
    for ending in ("\r\n", "\r\r\n"):
        path = write(tmp_path, HEADER + ending + (ROW + ending) * 2 + ROW + "\r")
        assert read_measurements(path, [f"q{k}" for k in range(1, 7)]).n == 3


def test_too_many_rows_is_refused_before_reading_them_all(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(measurements_module, "MAX_ROWS", 5)
    path = write(tmp_path, HEADER + "\n" + (ROW + "\n") * 8)
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}:7:1: more than 5 measurement rows" in err


def test_too_few_measurements_and_other_bad_input(tmp_path, capsys):
    path = write(tmp_path, HEADER + "\n" + (ROW + "\n") * 3)
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 2
    assert "3 measurements give 18 equations for 45 parameters; measure at least 8" in capsys.readouterr().err
    assert main([str(PROBLEM), "-o", str(tmp_path / "out")]) == 2
    assert "give a measurement file, or --select-poses N" in capsys.readouterr().err
    assert main([str(PROBLEM), str(tmp_path / "missing.csv"), "-o", str(tmp_path / "out")]) == 2
    assert "cannot read the measurement file" in capsys.readouterr().err
    assert main([str(PROBLEM), str(MEASUREMENTS), "--parameters", "nothing_*", "-o", str(tmp_path / "o")]) == 2
    assert "'nothing_*' matches no geometric constant" in capsys.readouterr().err


def test_unwritable_output_exits_4(tmp_path, capsys):
    blocker = write(tmp_path, "a file, not a folder", name="blocker")
    assert main([str(PROBLEM), str(MEASUREMENTS), "-o", str(blocker / "out")]) == 4
    assert "cannot write" in capsys.readouterr().err


def test_not_utf8_is_named_by_line_and_column(tmp_path, capsys):
    path = tmp_path / "m.csv"
    path.write_bytes((HEADER + "\n" + ROW[:10]).encode() + b"\xff" + ROW[10:].encode() + b"\n")
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 2
    assert f"{path}:2:11: not UTF-8 text" in capsys.readouterr().err


def test_dh_model_and_unassemblable_points(tmp_path, capsys):
    """A DH-loop problem is calibrated, so a hexapod's measurement file is refused for its
    columns (exit 2), not for the model; a point measurement whose actuator values do not
    assemble the machine is a kinematics error (exit 3) naming its line."""
    assert main([str(ROOT / "problems" / "paper_example.yaml"), str(MEASUREMENTS), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "unknown column 'q1'" in err and "calibration is implemented" not in err
    rows = [",".join(["0.62"] * 6 + ["0.0", "0.0", "0.6"])] * 20 + [",".join(["0.05"] * 6 + ["0.0", "0.0", "0.6"])]
    path = write(tmp_path, "q1,q2,q3,q4,q5,q6,x,y,z\n" + "\n".join(rows) + "\n")
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "o")]) == 3
    assert "direct kinematics at the measurement on line 22" in capsys.readouterr().err


def test_select_all_usable_poses(tmp_path, capsys):
    """--select-poses 189 (every usable pose of the shipped example): exit 70 before (max() of an
    empty sequence in the exchange pass); now all of them, O1 that of all candidates."""
    assert main([str(PROBLEM), "--select-poses", "189", "-o", str(tmp_path)]) == 0
    assert "selected 189 of 189 workspace poses" in capsys.readouterr().out
    sel = casadi_pm.select_calibration_poses(PROBLEM, 189)
    assert sorted(sel.indices) == list(range(189)) and sel.index == sel.index_all


def test_select_poses_is_checked_before_the_calibration_runs(tmp_path, capsys):
    assert main([str(PROBLEM), str(MEASUREMENTS), "--select-poses", "500", "-o", str(tmp_path / "o")]) == 2
    captured = capsys.readouterr()
    assert "--select-poses: expected N between 7" in captured.err and "found 500" in captured.err
    assert "calibration of" not in captured.out and not (tmp_path / "o" / "calibration.json").exists()
    # both asked for and both fine: the calibration and the selection are written
    assert main([str(PROBLEM), str(MEASUREMENTS), "--select-poses", "10", "-o", str(tmp_path / "p")]) == 0
    assert (tmp_path / "p" / "calibration.json").exists() and (tmp_path / "p" / "calibration_poses.csv").exists()


@pytest.mark.parametrize("value", [float("nan"), 2, -1, 0, 1, float("inf"), True, "0.1"])
def test_python_api_refuses_the_thresholds_the_cli_refuses(value, capsys):
    """calibrate(threshold=nan | 2 | -1 | 0) returned a result before (rank 0, or 45 with estimates up
    to 7e8 m); now the CLI's check and message."""
    with pytest.raises(ProblemError, match=r"threshold: expected a number in \(0, 1\), found"):
        casadi_pm.calibrate(PROBLEM, MEASUREMENTS, threshold=value)
    if not isinstance(value, (bool, str)):
        with pytest.raises(SystemExit) as exit_info:
            main([str(PROBLEM), str(MEASUREMENTS), "--threshold", str(value)])
        assert exit_info.value.code == 2
        assert f"--threshold: expected a number in (0, 1), found {float(value)!r}" in capsys.readouterr().err


@pytest.mark.parametrize("value", [42, ["base_joint_*", 3], {"a": 1}])
def test_python_api_refuses_parameters_that_are_not_patterns(value):
    for call in (
        lambda: casadi_pm.calibrate(PROBLEM, MEASUREMENTS, parameters=value),
        lambda: casadi_pm.select_calibration_poses(PROBLEM, 10, parameters=value),
    ):
        with pytest.raises(ProblemError, match="parameters: expected glob patterns of the deviations to identify"):
            call()
