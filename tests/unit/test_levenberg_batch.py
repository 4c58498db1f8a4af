"""Issue 20: ``assembly.starts: 20000`` (found by the fuzz test) exited 70: among 20000
random starts of the multi-start Levenberg-Marquardt one had a singular damped normal
matrix, and NumPy's batched solve failed the whole batch."""

from pathlib import Path

import numpy as np
import yaml

import casadi_pm
from casadi_pm.numeric.analysis import Analyzer

TINY = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"


def test_a_singular_start_takes_no_step_and_the_others_theirs():
    from casadi_pm.numeric.kinematics import _damped_steps

    h = np.array([[[2.0, 0.0], [0.0, 4.0]], [[1.0, 1.0], [1.0, 1.0]], [[3.0, 1.0], [1.0, 2.0]]])
    g = np.array([[2.0, 4.0], [1.0, 1.0], [5.0, 5.0]])
    steps = _damped_steps(h, g)
    assert np.allclose(steps[0], [1.0, 1.0])  # by hand: diag(2, 4)^-1 (2, 4)
    assert np.array_equal(steps[1], [0.0, 0.0])  # singular: no step
    assert np.allclose(h[2] @ steps[2], g[2])


def test_twenty_thousand_starts_at_the_tiny_problem(monkeypatch):
    """The first iteration of the batch that failed (seed 0 of the file's enumeration)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    problem = casadi_pm.load_problem({**yaml.safe_load(TINY.read_text()), "assembly": {"starts": 20000}})
    kin = Analyzer(problem).kin
    q = np.asarray(problem.poses[0].q, float)
    modes, stats = kin.enumerate_modes(q, np.asarray(problem.design_initial, float), starts=20000, seed=0, iterations=1)
    assert isinstance(modes, list) and len(stats["hits"]) == len(modes)
