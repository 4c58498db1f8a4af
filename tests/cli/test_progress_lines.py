"""Progress of long loops (casadi_pm/progress.py) on the command line: off a terminal a line
per interval on stderr (``CASADI_PM_PROGRESS_INTERVAL=0``: a line per step, so the counts
can be checked against what the run wrote); on a terminal (a pseudo-terminal here) a tqdm
bar instead, under ``--quiet`` the lines again; with the default 60 s a run of seconds
prints none."""

import fcntl
import json
import os
import pty
import re
import struct
import subprocess
import sys
import termios
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TOLERANCES = ROOT / "problems" / "hexapod_tolerances.yaml"
CALIBRATION = ROOT / "problems" / "hexapod_calibration.yaml"
MEASUREMENTS = ROOT / "problems" / "hexapod_calibration_measurements.csv"


def _env(tmp_path, interval):
    env = dict(os.environ)
    env.pop("CASADI_PM_PROGRESS_INTERVAL", None)
    if interval is not None:
        env["CASADI_PM_PROGRESS_INTERVAL"] = str(interval)
    return env


def _run(tmp_path, module, *args, interval=0):
    run = subprocess.run(
        [sys.executable, "-m", module, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=600,
        env=_env(tmp_path, interval),
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    return run.stderr


def _counts(err, head):
    """(count, total) of every ``casadi_pm: <head>: n of [<=]N`` line, in order."""
    pattern = re.compile(r"^casadi_pm: " + re.escape(head) + r": ([\d,]+) of (<=)?([\d,]+) ")
    found = [pattern.match(line) for line in err.splitlines()]
    return [(int(m[1].replace(",", "")), int(m[3].replace(",", ""))) for m in found if m]


def test_analysis_and_monte_carlo_lines_count_poses_and_samples(tmp_path):
    problem = tmp_path / "tol.yaml"  # 12000 samples: three chunks of at most 5000
    problem.write_text(
        f"extends: {TOLERANCES}\n"
        "tolerances:\n  distribution: uniform\n  classes: {joint_centres: 2.0e-5, leg_offsets: 1.0e-5}\n"
        "  monte_carlo: {samples: 12000, seed: 0, poses: worst}\n"
    )
    out = tmp_path / "out"
    err = _run(tmp_path, "casadi_pm.cli.optimize", problem, "--analyze-only", "--no-plots", "--quiet", "-o", out)
    result = json.loads((out / "result.json").read_text())
    n_poses = len(result["poses"])
    assert _counts(err, "analysis (inverse kinematics)") == [(k, n_poses) for k in range(1, n_poses + 1)]
    (mc,) = result["precision"]["initial"]["monte_carlo"]
    assert mc["samples"] + mc["failed"] == 12000
    assert _counts(err, "Monte Carlo") == [(5000, 12000), (10000, 12000), (12000, 12000)]
    lines = [line for line in err.splitlines() if line.startswith("casadi_pm: Monte Carlo: ")]
    assert all(f", pose {mc['pose']}, " in line for line in lines)
    assert "left" in lines[0] and "left" not in lines[-1]  # an estimate while samples remain


def test_calibration_lines_count_iterations_and_pose_choices(tmp_path):
    out = tmp_path / "cal"
    err = _run(tmp_path, "casadi_pm.cli.calibrate", CALIBRATION, MEASUREMENTS, "--select-poses", "50", "-o", out)
    cal = json.loads((out / "calibration.json").read_text())
    iterations = _counts(err, "calibration (Gauss-Newton)")
    assert iterations == [(k, 30) for k in range(1, cal["iterations"] + 1)]  # 30: the default limit, a bound
    # the last line's cost is the whitened residual sum of squares: s0^2 times the degrees of freedom
    last = [line for line in err.splitlines() if line.startswith("casadi_pm: calibration (Gauss-Newton): ")][-1]
    cost = float(re.search(r", cost (\S+), ", last)[1])
    dof = cal["n_equations"] - cal["identifiability"]["rank"]
    assert np.isclose(cost, cal["variance_factor"] * dof, rtol=1e-5)
    choices = _counts(err, "calibration pose selection")
    # 50 poses chosen one by one, then each offered for exchange in rounds of 50 (at most 5)
    assert [n for n, _ in choices] == list(range(1, len(choices) + 1)) and {t for _, t in choices} == {300}
    assert len(choices) >= 100 and (len(choices) - 50) % 50 == 0


def test_short_work_prints_no_progress_at_the_default_interval(tmp_path):
    out = tmp_path / "out"
    err = _run(tmp_path, "casadi_pm.cli.optimize", TOLERANCES, "--analyze-only", "--no-plots", "-o", out, interval=None)
    assert "casadi_pm: analysis" not in err and "Monte Carlo" not in err


def _on_a_terminal(tmp_path, *args):
    """stderr of ``pm-calibrate args`` run with a 100-column pseudo-terminal as its stderr."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen(
        [sys.executable, "-m", "casadi_pm.cli.calibrate", *map(str, args)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=slave,
        env=_env(tmp_path, 0),  # interval 0: the bar without the 3 s delay
        cwd=tmp_path,
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the child closed its end
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert proc.wait(timeout=600) == 0
    return b"".join(chunks).decode("utf-8", "replace")


def test_a_bar_on_a_terminal_and_lines_under_quiet(tmp_path):
    out = tmp_path / "cal"
    err = _on_a_terminal(tmp_path, CALIBRATION, MEASUREMENTS, "-o", out)
    iterations = json.loads((out / "calibration.json").read_text())["iterations"]
    frames = [f for f in err.split("\r") if f.startswith("calibration (Gauss-Newton), <=30 iterations: ")]
    shown = [int(re.match(r".*?: (\d+) iteration", f)[1]) for f in frames]
    # redrawn at most every 0.2 s: not every count need show, but each shown one is a count reached
    assert shown and shown == sorted(shown) and set(shown) <= set(range(iterations + 1))
    assert "casadi_pm: calibration" not in err
    err = _on_a_terminal(tmp_path, CALIBRATION, MEASUREMENTS, "-o", out, "--quiet")
    assert len(re.findall(r"casadi_pm: calibration \(Gauss-Newton\): \d+ of <=30", err)) == iterations
    assert "<=30 iterations: " not in err  # no bar
