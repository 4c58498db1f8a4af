"""Progress from inside IPOPT (design/heartbeat.py): under --quiet a line per interval
(CASADI_PM_PROGRESS_INTERVAL; 60 s by default, so a short run prints none), each naming its
iteration, with as many lines as IPOPT iterations when the interval is 0; without --quiet a
casadi_pm line says what is solved before IPOPT's own output."""

import json
import os
import re
import subprocess
import sys


def _run(tmp_path, *args, interval=None):
    env = dict(os.environ)
    env.pop("CASADI_PM_PROGRESS_INTERVAL", None)
    if interval is not None:
        env["CASADI_PM_PROGRESS_INTERVAL"] = str(interval)
    out = tmp_path / "out"
    run = subprocess.run(
        [sys.executable, "-m", "casadi_pm.cli", "problems/paper_example.yaml", "-o", str(out), "--no-plots", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert run.returncode == 0, run.stderr
    with open(out / "result.json") as fh:
        return run, json.load(fh)


def test_quiet_run_prints_a_heartbeat_per_interval(tmp_path):
    run, result = _run(tmp_path, "--quiet", interval=0)
    beats = re.findall(r"casadi_pm: paper_example: IPOPT iteration (\d+), ", run.stderr)
    # interval 0: one line per IPOPT iteration callback, iteration 0 (the start) included
    assert [int(b) for b in beats] == list(range(result["solver"]["iterations"] + 1))
    assert "objective (epigraph t)" in run.stderr and "max constraint violation" in run.stderr


def test_short_quiet_run_is_quiet_and_verbose_run_says_what_it_solves(tmp_path):
    run, _ = _run(tmp_path, "--quiet")
    assert "IPOPT iteration" not in run.stderr  # 60 s by default: the paper solves in about a second
    run, result = _run(tmp_path)
    line = "casadi_pm: paper_example: solving the design NLP with IPOPT:"
    assert line in run.stderr and "1 pose(s)" in run.stderr
