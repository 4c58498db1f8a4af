"""The pose block shared by content (design/pose_block.shared_block): one block for equal
model Functions and constraints whatever the poses and start design, another for other
constraints, and the shared block's rows equal a block built afresh."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from casadi_pm.design import pose_block
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import load_problem

H811 = Path(__file__).resolve().parents[1] / "problems" / "h811_mm.yaml"


@pytest.fixture(autouse=True)
def _no_codegen(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")  # the symbolic block is under test, not compiled C


def test_one_block_per_content():
    problem = load_problem(H811)
    a = Analyzer(problem)
    other_start = problem.with_design([55.0, 0.8, 0.9])
    subset = dataclasses.replace(other_start, poses=problem.poses[3:9])
    first = pose_block.shared_block(problem, a.functions)
    # another Analyzer (a search task's), another start design, a subset of the poses: the same block
    assert pose_block.shared_block(subset, Analyzer(other_start).functions) is first
    cones = dataclasses.replace(
        problem.constraints,
        joint_cones=tuple(dataclasses.replace(c, max_angle=c.max_angle * 0.9) for c in problem.constraints.joint_cones),
    )
    narrower = dataclasses.replace(problem, constraints=cones)
    assert pose_block.shared_block(narrower, a.functions) is not first


def test_the_shared_block_is_the_block_built_afresh():
    problem = load_problem(H811)
    a = Analyzer(problem)
    shared = pose_block.shared_block(dataclasses.replace(problem, poses=problem.poses[:2]), a.functions)
    fresh = pose_block.PoseBlock(problem, Analyzer(problem).functions)
    rng = np.random.default_rng(3)
    p = np.asarray(problem.design_initial, float)
    z, target = rng.normal(size=fresh.nz), rng.normal(size=12)
    got = np.asarray(shared.constraints(p, z, 1.7, target)).ravel()
    want = np.asarray(fresh.constraints(p, z, 1.7, target)).ravel()
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(shared.lbg, fresh.lbg)
    np.testing.assert_array_equal(shared.ubg, fresh.ubg)
