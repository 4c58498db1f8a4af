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
        [
            sys.executable,
            "-m",
            "casadi_pm.cli.optimize",
            "problems/paper_example.yaml",
            "-o",
            str(out),
            "--no-plots",
            *args,
        ],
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
    # the analyses before and after the solve: a line per pose (casadi_pm/progress.py), one pose here
    assert "casadi_pm: analysis (assembly modes): 1 of 1 poses, " in run.stderr
    assert "casadi_pm: analysis (direct kinematics): 1 of 1 poses, " in run.stderr  # the final design, tracked


def test_short_quiet_run_is_quiet_and_verbose_run_says_what_it_solves(tmp_path):
    run, _ = _run(tmp_path, "--quiet")
    assert "IPOPT iteration" not in run.stderr  # 60 s by default: the paper solves in about a second
    assert "casadi_pm: analysis" not in run.stderr  # nor a progress line of its analyses
    run, result = _run(tmp_path)
    line = "casadi_pm: paper_example: solving the design NLP with IPOPT:"
    assert line in run.stderr and "1 pose(s)" in run.stderr


def test_an_iteration_longer_than_the_interval_is_said_by_the_watch(capsys):
    """No callback for longer than the interval (one iteration's linear algebra taking
    minutes): the watch thread says the solve is still in that iteration."""
    import time

    from casadi_pm.design.heartbeat import Heartbeat

    beat = Heartbeat(2, 1, [0.0], [1.0], "slow", interval=0.2)
    with beat:
        time.sleep(0.9)
    err = capsys.readouterr().err
    assert "casadi_pm: slow: IPOPT still in iteration 0" in err and beat.lines >= 2
    with beat:  # stopped: nothing more once the solve returned
        pass
    time.sleep(0.3)
    assert "still in" not in capsys.readouterr().err
