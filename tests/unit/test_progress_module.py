"""casadi_pm/progress.py: the words and the timing of the lines (a fake clock), the watch
when one step outlasts the interval, --quiet, a bar that a notice clears and redraws, and
the Monte Carlo's chunks (the progress steps) giving the figures of one batched call."""

import io
import threading
import time

import numpy as np

import casadi_pm
from casadi_pm import progress
from casadi_pm.notices import notice
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.precision import montecarlo
from casadi_pm.precision.budget import ErrorBudget
from casadi_pm.spec.tolerances import Tolerances
from support import semi_regular_hexapod


class Clock:
    now = 1000.0

    def monotonic(self):
        return self.now


def _lines(capsys, head):
    return [line for line in capsys.readouterr().err.splitlines() if line.startswith(f"casadi_pm: {head}")]


def test_a_line_per_interval_with_count_elapsed_and_estimate(monkeypatch, capsys):
    clock = Clock()
    monkeypatch.setattr(progress, "time", clock)
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: False)
    monkeypatch.setenv("CASADI_PM_PROGRESS_INTERVAL", "60")
    with progress.Progress("Monte Carlo", 10000, "sample") as prog:
        for dt in (20, 30, 15, 50, 10):  # at 20, 50, 65 (due), 115, 125 (due: 60 s after the last)
            clock.now += dt
            prog.step(1000)
    err = _lines(capsys, "Monte Carlo")
    # 3000 samples in 65 s: 7000 left at that mean rate is 152 s, said as 3 min; 5000 in 125 s: 125 s more
    assert err == [
        "casadi_pm: Monte Carlo: 3,000 of 10,000 samples, 1 min 05 s elapsed, ~3 min left",
        "casadi_pm: Monte Carlo: 5,000 of 10,000 samples, 2 min 05 s elapsed, ~2 min left",
    ]


def test_a_bound_has_no_estimate_and_words_follow_the_count(monkeypatch, capsys):
    clock = Clock()
    monkeypatch.setattr(progress, "time", clock)
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: False)
    monkeypatch.setenv("CASADI_PM_PROGRESS_INTERVAL", "0")  # a line per step
    with progress.Progress("calibration (Gauss-Newton)", 30, "iteration", bound=True) as prog:
        clock.now += 40
        prog.step(cost="0.00123")
        clock.now += 1
        prog.step(cost="0.001")
    assert _lines(capsys, "calibration") == [
        "casadi_pm: calibration (Gauss-Newton): 1 of <=30 iterations, cost 0.00123, 40 s elapsed",
        "casadi_pm: calibration (Gauss-Newton): 2 of <=30 iterations, cost 0.001, 41 s elapsed",
    ]


def test_short_work_says_nothing(monkeypatch, capsys):
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: False)
    monkeypatch.delenv("CASADI_PM_PROGRESS_INTERVAL", raising=False)
    with progress.Progress("analysis (assembly modes)", 3, "pose") as prog:
        for _ in range(3):
            prog.step()
    assert prog.lines == 0 and _lines(capsys, "analysis") == []


def test_a_step_longer_than_the_interval_is_said_by_the_watch(monkeypatch, capsys):
    """No step for longer than the interval: the watch thread repeats the count.  The step
    waits for the watch's lines (bounded by a generous deadline, not timed)."""
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: False)
    with progress.Progress("analysis (assembly modes)", 3, "pose", interval=0.05) as prog:
        prog.step()
        deadline = time.monotonic() + 60
        while prog.lines < 2 and time.monotonic() < deadline:
            time.sleep(0.01)  # one long step
        prog.step()
    err = _lines(capsys, "analysis")
    assert prog.lines >= 2 and err[0].startswith("casadi_pm: analysis (assembly modes): 1 of 3 poses, ")
    assert not any(t.name == "casadi_pm-progress" for t in threading.enumerate())  # the watch ended with the work


def test_quiet_turns_the_bar_into_lines(monkeypatch):
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    assert progress.Progress("x", 2, "step").bar_mode
    with progress.quiet():
        assert not progress.Progress("x", 2, "step").bar_mode
        with progress.quiet(False):  # an inner "not quiet" leaves the outer one in force
            assert progress.is_quiet()
    assert not progress.is_quiet()


def test_a_bar_on_a_terminal_is_cleared_for_a_notice(monkeypatch):
    screen = io.StringIO()
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    monkeypatch.setattr("sys.stderr", screen)
    monkeypatch.setenv("CASADI_PM_PROGRESS_INTERVAL", "0")  # the bar at once, not after 3 s
    with progress.Progress("analysis (inverse kinematics)", 4, "pose") as prog:
        prog.step(2)
        notice("a warning")
        prog.step(2)
    text = screen.getvalue()
    assert "analysis (inverse kinematics):" in text and "2/4" in text
    before, after = text.split("casadi_pm: a warning\n")
    assert before.endswith("\r") and "analysis (inverse kinematics):" in after  # cleared, then redrawn
    assert progress._bars == 0


def test_monte_carlo_chunks_give_the_figures_of_one_call(monkeypatch):
    p = casadi_pm.load_problem(semi_regular_hexapod(poses=[{"point": [0.1, 0.05, 1.1]}]))
    conf = Analyzer(p, codegen=False).analyze_design(np.asarray(p.design_initial, float))[0].configuration
    b = ErrorBudget(p, tolerances=Tolerances(classes={"joint_centres": 1e-3}), actuator_resolution=1e-4)
    mc = montecarlo.MonteCarlo(b, codegen=False)
    whole = mc.run(conf, p.design_initial, 60, seed=3)  # one chunk
    monkeypatch.setattr(montecarlo, "CHUNK", 7)
    steps = []

    class Counter:
        def step(self, n):
            steps.append(n)

    parts = mc.run(conf, p.design_initial, 60, seed=3, progress=Counter())
    assert steps == [7] * 8 + [4]
    assert whole.samples == parts.samples == 60
    np.testing.assert_array_equal(parts.errors, whole.errors)
    np.testing.assert_array_equal(parts.linear, whole.linear)


def test_a_broken_terminal_does_not_stop_the_work(monkeypatch):
    class Full(io.StringIO):
        def isatty(self):
            return True

        def write(self, text):
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    monkeypatch.setattr("sys.stderr", Full())
    monkeypatch.setenv("CASADI_PM_PROGRESS_INTERVAL", "0")
    with progress.Progress("analysis (inverse kinematics)", 3, "pose") as prog:
        for _ in range(3):
            prog.step()
    assert prog.n == 3 and not prog.bar_mode and progress._bars == 0
