"""Issue 20: ``assembly.starts: 20000`` (found by the fuzz test) exited 70: among 20000
random starts of the multi-start Levenberg-Marquardt one had a singular damped normal
matrix, and NumPy's batched solve failed the whole batch."""

from pathlib import Path

import numpy as np
import yaml

import casadi_pm
from casadi_pm.numeric.analysis import Analyzer

TINY = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"


def test_a_singular_start_takes_a_finite_step_and_the_others_theirs():
    """``numeric.damped_step`` (SVD, the normal matrix never formed): a rank-deficient
    Jacobian gets the damped minimum-norm step, a regular one the textbook step, a
    non-finite one none; checked against NumPy's normal equations and lstsq."""
    from casadi_pm.numeric.damped_step import damped_steps

    jac = np.array(
        [[[2.0, 0.0], [0.0, 4.0]], [[1.0, 1.0], [1.0, 1.0]], [[3.0, 1.0], [1.0, 2.0]], [[np.nan, 0], [0, 1]]]
    )
    res = np.array([[2.0, 4.0], [1.0, 1.0], [5.0, 5.0], [1.0, 1.0]])
    lam = np.array([1e-3, 1e-12, 0.5, 1e-3])
    steps = damped_steps(jac, res, lam)
    for k in (0, 2):  # regular: -(J^T J + lam I)^-1 J^T r
        j, r = jac[k], res[k]
        assert np.allclose(steps[k], -np.linalg.solve(j.T @ j + lam[k] * np.eye(2), j.T @ r), rtol=1e-12)
    # singular, damping 1e-12: the minimum-norm least-squares step (lstsq), finite
    assert np.allclose(steps[1], -np.linalg.lstsq(jac[1], res[1], rcond=None)[0], rtol=1e-9)
    assert np.array_equal(steps[3], [0.0, 0.0])  # not finite: no step


def test_twenty_thousand_starts_at_the_tiny_problem(monkeypatch):
    """The first iteration of the batch that failed (seed 0 of the file's enumeration)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    problem = casadi_pm.load_problem({**yaml.safe_load(TINY.read_text()), "assembly": {"starts": 20000}})
    kin = Analyzer(problem).kin
    q = np.asarray(problem.poses[0].q, float)
    modes, stats = kin.enumerate_modes(q, np.asarray(problem.design_initial, float), starts=20000, seed=0, iterations=1)
    assert isinstance(modes, list) and len(stats["hits"]) == len(modes)
