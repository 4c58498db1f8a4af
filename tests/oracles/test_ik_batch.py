"""Inverse kinematics of many poses in one batch (Kinematics.solve_ik_batch) against the
per-pose damped Newton (Kinematics.solve_ik) and the closure itself."""

from pathlib import Path

import numpy as np
import pytest

from casadi_pm.model.frontends import initial_guess
from casadi_pm.model.rotations import rotation_from_euler
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def workspace():
    problem = load_problem(ROOT / "problems" / "hexapod_workspace.yaml")
    an = Analyzer(problem, codegen=False)
    rots = [rotation_from_euler(pose.euler, an.model.euler) for pose in problem.poses]
    pts = [np.asarray(pose.point, float) for pose in problem.poses]
    return problem, an, pts, rots


def _same(a, b):
    cond = abs(a.condition - b.condition) / b.condition
    return max(np.max(np.abs(a.theta - b.theta)), np.max(np.abs(a.q - b.q)), cond)


def test_batch_equals_the_per_pose_solve_from_the_usual_start(workspace):
    problem, an, pts, rots = workspace
    p = np.asarray(problem.design_initial)
    th0 = [initial_guess(problem, pt, r) for pt, r in zip(pts, rots)]
    q0 = [np.zeros(6)] * len(pts)
    batch = an.kin.solve_ik_batch(pts, rots, p, th0, q0)
    assert all(c is not None for c in batch)  # the guess places the platform: one full step each
    for conf, pt, r, a, b in zip(batch, pts, rots, th0, q0):
        ref = an.kin.solve_ik(pt, r, p, a, b)
        assert _same(conf, ref) < 1e-10
        assert conf.residual < 1e-12 and conf.iterations == ref.iterations
        point, rot = an.kin.pose(conf.theta, conf.q, p)[:2]
        assert np.max(np.abs(point - pt)) < 1e-12 and np.max(np.abs(rot - r)) < 1e-12


def test_far_starts_are_answered_like_the_per_pose_solve_or_left_to_it(workspace):
    """From starts far off (1 rad, 1 length unit), a pose the batch answers has the
    per-pose solution; the others are None (the caller then runs solve_ik): 87 of the 100
    are answered (measured when written)."""
    problem, an, pts, rots = workspace
    p = np.asarray(problem.design_initial)
    rng = np.random.default_rng(5)
    th0 = [initial_guess(problem, pt, r) + rng.normal(0, 1.0, 6) for pt, r in zip(pts, rots)]
    q0 = [rng.normal(0, 1.0, 6) for _ in pts]
    batch = an.kin.solve_ik_batch(pts, rots, p, th0, q0)
    answered = 0
    for conf, pt, r, a, b in zip(batch, pts, rots, th0, q0):
        if conf is None:
            continue
        answered += 1
        assert _same(conf, an.kin.solve_ik(pt, r, p, a, b)) < 1e-9
    assert 0 < answered < len(batch)  # both branches taken
