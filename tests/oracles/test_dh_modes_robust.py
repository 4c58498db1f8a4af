"""Issue 20, the DH analysis of the paper's example at ordinary poses.

* The map from a homotopy pose to the 30 joint angles (``DistanceLegs.joint_values``, a
  batched Levenberg-Marquardt from random starts) must answer every regular pose and
  never raise: a random start near a half-turn has closure Jacobian entries ~1e8 (the
  Gibbs rows), where solving the normal equations raised ``LinAlgError: Singular matrix``
  (exit 70 at one pose in 40 around the paper's q).
* The modes must not depend on the platform point P (a tool centre point, where the error
  is measured): at P = [0, 0, 300] no mode was mapped back, at [0, 0, 100] one was lost.
"""

import copy
from dataclasses import replace

import numpy as np
import pytest

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.numeric.damped_step import damped_steps
from casadi_pm.numeric.distance_legs import _block_lm
from support import paper_centres

# the pose of issue 20 (within +-0.08 of the paper's q) whose analysis raised LinAlgError with seed 1
ISSUE_Q = [
    2.1541816214958773,
    -2.347485662864875,
    -2.472165506919528,
    -2.545246175640035,
    -2.5838484208959525,
    -2.638227974171144,
]


def rodrigues(w):
    """Rotation matrix of the rotation vector ``w`` (plain NumPy)."""
    angle = np.linalg.norm(w)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / angle
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def test_damped_step_is_the_levenberg_marquardt_step_and_exists_for_any_jacobian():
    rng = np.random.default_rng(3)
    jac, res, lam = rng.normal(size=(20, 12, 5)), rng.normal(size=(20, 12)), 10.0 ** rng.uniform(-6, 1, 20)
    normal = np.stack([np.linalg.solve(j.T @ j + mu * np.eye(5), -j.T @ r) for j, r, mu in zip(jac, res, lam)])
    assert np.allclose(damped_steps(jac, res, lam), normal, rtol=1e-9, atol=1e-12)
    # a rank-one Jacobian of size 1e8 with a damping of 1e-12: J^T J + lam I is singular to rounding
    u, v = rng.normal(size=12), rng.normal(size=5)
    big = 1e8 * np.outer(u, v)[None]
    r = rng.normal(size=(1, 12))
    step = damped_steps(big, r, np.array([1e-12]))[0]
    # the exact step: along v, length (s / (s^2 + lam)) |u.r| / |u| with s = 1e8 |u| |v|
    s = 1e8 * np.linalg.norm(u) * np.linalg.norm(v)
    expected = -(s / (s * s + 1e-12)) * (u @ r[0]) / np.linalg.norm(u) * v / np.linalg.norm(v)
    assert np.allclose(step, expected, rtol=1e-6, atol=0)
    bad = jac[:2].copy()
    bad[1, 0, 0] = np.nan
    out = damped_steps(bad, res[:2], lam[:2])
    assert np.all(out[1] == 0) and np.allclose(out[0], normal[0])


def test_block_lm_takes_a_step_where_the_normal_equations_are_singular():
    """The mechanism of the crash, made exact: a residual 1e8 (sum x - 1) on 6 rows has
    J^T J = 6e16 ones(5, 5), which the damping 1e-2 does not change in double precision,
    so the normal equations are exactly singular.  The step is the Gauss-Newton one onto
    sum x = 1 (the minimum-norm solution), found in one iteration."""

    def evaluate(x):  # columns of x are starts
        r = 1e8 * (x.sum(axis=0) - 1.0)[:, None] * np.ones((1, 6))
        return r, np.full((x.shape[1], 6, 5), 1e8)

    x0 = np.array([[0.3, -0.2], [0.1, 0.4], [0.5, 0.5], [-0.1, 0.7], [0.6, 0.1]])
    x, cost = _block_lm(evaluate, x0, [(np.arange(6), np.arange(5))], iterations=1)
    assert np.allclose(x.sum(axis=0), 1.0, atol=1e-15)
    assert np.allclose(x - x0, (1.0 - x0.sum(axis=0)) / 5, atol=1e-15)  # equal shares: the minimum-norm step
    assert np.all(cost < 1e-12)


def test_the_issue_pose_is_analysed(paper_problem, paper_analyzer):
    """The pose of the report, with the seed that raised: every real solution is a mode,
    each closes the model and has the leg lengths |q| of the closed-form joint centres."""
    an, p = paper_analyzer, np.asarray(paper_problem.design_initial)
    q = np.asarray(ISSUE_Q)
    modes, stats = an.enumerate_modes(q, p, seed=1)
    assert stats["method"] == "homotopy" and stats["certified"] is True
    assert stats["no_polish"] == 0 and stats["singular"] == 0 and len(modes) == stats["real"] > 0
    base, plat = paper_centres(*p)
    for conf in modes:
        assert conf.residual < 1e-10 and conf.loop_error < 1e-10
        origin, rot = an.kin.placement(conf.theta, q, p)
        legs = np.linalg.norm(origin + plat @ rot.T - base, axis=1)
        assert np.allclose(legs, np.abs(q), atol=1e-9)


def test_joint_values_answer_every_regular_pose_around_the_papers(paper_problem, paper_analyzer):
    """300 platform poses around the paper's selected mode (actuators within 0.08 of its q,
    from the closed-form leg lengths), mapped to joint values in one batch: every one is
    answered, closes the model's loops at that pose, and is regular (the hexapod Jacobian
    of the closed-form centres and the closure Jacobian of the answer both full rank)."""
    an, p = paper_analyzer, np.asarray(paper_problem.design_initial)
    q0 = np.asarray(paper_problem.poses[0].q)
    modes, _ = an.enumerate_modes(q0, p, seed=1)
    t0, r0 = an.kin.placement(min(modes, key=lambda c: c.condition).theta, q0, p)
    base, plat = paper_centres(*p)
    rng = np.random.default_rng(20)
    origins, rotations, qs = [], [], []
    while len(qs) < 300:
        t = t0 + rng.uniform(-0.04, 0.04, 3)
        rot = rodrigues(rng.uniform(-0.04, 0.04, 3)) @ r0
        legs = t + plat @ rot.T - base
        q = np.sign(q0) * np.linalg.norm(legs, axis=1)
        if np.max(np.abs(q - q0)) > 0.08:
            continue
        units = legs / np.linalg.norm(legs, axis=1)[:, None]
        hexapod_jacobian = np.column_stack([units, np.cross(plat @ rot.T, units)])  # dL/d(t, w)
        assert np.linalg.svd(hexapod_jacobian, compute_uv=False)[-1] > 1e-2  # far from a parallel singularity
        origins.append(t)
        rotations.append(rot)
        qs.append(q)
    closure = an.kin.evaluators["closure_newton"]
    thetas = an.distance_legs.joint_values(closure, np.array(qs), p, origins, rotations, seed=0)
    assert all(th is not None for th in thetas)
    for th, q, t, rot in zip(thetas, qs, origins, rotations):
        conf = an.kin.check(th, q, p)
        assert conf.residual < 1e-9 and conf.loop_error < 1e-9
        assert conf.sigma_min > 1e-3  # a regular configuration of the 30-joint model
        o, r = an.kin.placement(th, q, p)
        assert np.max(np.abs(o - t)) < 1e-9 and np.max(np.abs(r - rot)) < 1e-9


def _with_point(problem, point):
    return replace(problem, platform=replace(problem.platform, point=tuple(map(float, point))))


@pytest.fixture(scope="module")
def modes_by_point(paper_problem):
    out = {}
    p = np.asarray(paper_problem.design_initial)
    q = np.asarray(paper_problem.poses[0].q)
    for z in (0.0, 100.0, 300.0, 1e7):
        an = Analyzer(_with_point(copy.deepcopy(paper_problem), (0, 0, z)), codegen=False)
        out[z] = (an, *an.enumerate_modes(q, p, seed=1))
    return out


def test_modes_do_not_depend_on_the_platform_point(paper_problem, modes_by_point):
    """Same joint values, same certificate for P = [0, 0, z], z in 0, 100, 300 (and 1e7);
    the platform point of each mode is the frame origin plus R X_P (NumPy)."""
    p = np.asarray(paper_problem.design_initial)
    q = np.asarray(paper_problem.poses[0].q)
    _, ref_modes, ref_stats = modes_by_point[0.0]
    assert ref_stats["certified"] is True and len(ref_modes) == 6
    keys = ("complex", "real", "infinity", "failed_paths", "certified", "singular", "no_polish")
    for z, (an, modes, stats) in modes_by_point.items():
        assert {k: stats[k] for k in keys} == {k: ref_stats[k] for k in keys}, z
        assert len(modes) == len(ref_modes), z
        for conf, ref in zip(modes, ref_modes):
            assert np.allclose(conf.theta, ref.theta, atol=1e-10, rtol=0), z
            assert conf.condition == pytest.approx(ref.condition, rel=1e-9)
            point, rot = an.kin.pose(conf.theta, q, p)[:2]
            origin = modes_by_point[0.0][0].kin.pose(ref.theta, q, p)[0]  # P = o7 in the reference problem
            assert np.allclose(point, origin + rot @ np.array([0, 0, z]), rtol=1e-12, atol=1e-9)
