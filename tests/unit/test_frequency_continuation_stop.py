"""min_frequency's continuation stops at the first relaxed bound it cannot reach
(design/optimize.py _continued): a new user's 2000 Hz from a 67 Hz start solved two more
failing steps and the file's bound, 200 iterations each, 11.5 min in all (trial 12).  The
solves are stand-ins here: which bounds are tried, and what is reported, is under test."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np

import casadi_pm
from casadi_pm.design import optimize as opt

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "hexapod_payload.yaml"


def test_a_failed_step_ends_the_continuation_and_is_the_last_solve(monkeypatch):
    problem = casadi_pm.load_problem(PROBLEM)
    tried = []

    def solve(p, analyzer, poses, quiet, max_iter, stop_when):
        f = p.constraints.min_frequency
        tried.append(f)
        ok = f < 40.0  # the stand-in reaches 30 Hz, not 50
        sol = SimpleNamespace(
            success=ok, status="Solve_Succeeded" if ok else "Maximum_Iterations_Exceeded", iterations=7
        )
        return SimpleNamespace(solution=sol, final_poses=[] if ok else None, design=np.asarray(p.design_initial))

    monkeypatch.setattr(opt, "_solve", solve)
    out = opt._continued(problem, None, [], [30.0, 50.0, 70.0], None, True, None, None)
    assert tried == [30.0, 50.0]  # not 70 Hz, nor the file's bound
    assert out.solution.status == "Maximum_Iterations_Exceeded" and out.continuation[-1]["min_frequency"] == 50.0
    assert out.continuation[-1].get("stopped_here") and out.continuation[0]["carried_on"]
    assert "design" in out.continuation[0]  # the last converged step's design is kept for the report
