"""The monotonicity test (certify/monotone.py) against dense samples of the box: a box
whose bounds it takes on faces still bounds the sampled maximum of every objective entry
and the sampled minimum of every cone row, it fires on a box near a workspace corner (where
the worst entry and cone rows are monotone in the pose), and a certificate records it."""

from pathlib import Path

import numpy as np

from casadi_pm.api import load_problem
from casadi_pm.certify import certify_box
from casadi_pm.certify.box_eval import BoxEvaluator
from casadi_pm.design.pose_map import PoseMap
from support import zyx_rotation

ROOT = Path(__file__).resolve().parents[2]
H811 = ROOT / "tests" / "problems" / "h811_mm.yaml"
LO = np.array([16.0, -17.0, 90.5, 0.155, -0.1745, -0.1745])
HI = np.array([17.0, -16.0, 91.5, 0.1745, -0.155, -0.155])


def _numpy_entries(base, plat_local, x):
    """|rows X, Y, Z of J| at pose x, in plain NumPy (zyx Euler angles, dq = [u, r x u])."""
    rot = zyx_rotation(*x[3:])
    r = plat_local @ rot.T
    legs = x[:3] + r - base
    u = legs / np.linalg.norm(legs, axis=1)[:, None]
    return np.abs(np.linalg.inv(np.hstack([u, np.cross(r, u)]))[:3]).ravel()


def _samples(lo, hi, n=3000):
    corners = np.array([[lo[i] if (k >> i) & 1 else hi[i] for i in range(6)] for k in range(64)])
    return np.vstack([corners, lo + np.random.default_rng(3).uniform(0, 1, (n, 6)) * (hi - lo)])


def test_faces_bound_the_sampled_extremes_and_tighten_the_box_bounds():
    problem = load_problem(H811)
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    evaluator = BoxEvaluator(maps, p, 90.0)
    lo, hi = LO[None], HI[None]
    whole = evaluator.enclose(lo, hi)
    v = evaluator.evaluate(lo, hi)
    assert v.reduced[0] > 0 and v.regular[0]
    b, c = (np.asarray(m).T for m in maps.joints(p, np.zeros(6)))
    xs = _samples(LO, HI)
    sampled = np.array([_numpy_entries(b, c, x) for x in xs]).max(axis=0)
    refined = evaluator.evaluate(lo, hi)  # the same boxes again: the verdicts are deterministic
    assert refined.bound[0] == v.bound[0]
    assert v.bound[0] >= sampled.max()
    assert v.bound[0] < whole.objective.upper[0].max()  # the faces tightened the box's bound
    # every cone row: its lower bound (as -upper) below the sampled minimum (+ the tolerance)
    from casadi_pm.certify.monotone import refine

    enc, reduced = refine(evaluator.enclose, evaluator.enclose(lo, hi), -np.inf)
    g = np.asarray(maps.cones.map(xs.shape[0])(p, xs.T))  # (rows, samples)
    assert reduced[0] > 0
    assert np.all(-enc.cones.upper[0] <= g.min(axis=1) + evaluator.cone_tol)
    assert np.all(enc.objective.upper[0] >= sampled)
    assert np.all(enc.objective.upper[0] <= whole.objective.upper[0])


def test_a_certificate_records_the_faces_and_its_bound_covers_the_samples():
    problem = load_problem(H811)
    p = np.asarray(problem.design_initial, float)
    cert = certify_box(problem, p, LO, HI, rtol=1e-3, max_seconds=60)
    assert cert.status["objective"] == "proved" and cert.status["regularity"] == "proved"
    assert cert.monotone_boxes > 0 and cert.to_dict()["monotone"]["boxes"] == cert.monotone_boxes
    maps = PoseMap(problem)
    b, c = (np.asarray(m).T for m in maps.joints(p, np.zeros(6)))
    sampled = max(float(_numpy_entries(b, c, x).max()) for x in _samples(LO, HI))
    assert sampled <= cert.bound <= sampled * (1 + 2e-3)


def test_a_family_no_box_needs_is_skipped_and_the_others_are_unchanged():
    problem = load_problem(H811)
    p = np.asarray(problem.design_initial, float)
    evaluator = BoxEvaluator(PoseMap(problem), p, 90.0)
    lo = np.vstack([LO, LO - [20.0, -20.0, 12.0, 0.3, -0.3, -0.3]])
    hi = np.vstack([HI, HI - [20.0, -20.0, 12.0, 0.3, -0.3, -0.3]])
    full = evaluator.evaluate(lo, hi)
    no = np.zeros(2, bool)
    only_objective = evaluator.evaluate(lo, hi, need={"objective": ~no, "strokes": no, "cones": no})
    assert np.array_equal(only_objective.bound, full.bound) and np.array_equal(only_objective.regular, full.regular)
    assert only_objective.strokes_hold.all() and only_objective.cones_hold.all()  # not enclosed: not asked
    assert not only_objective.strokes_fail.any() and not only_objective.cones_fail.any()
    # one box still needing the cones: its cone verdicts are the full ones
    one = np.array([False, True])
    cones = evaluator.evaluate(lo, hi, need={"objective": ~no, "strokes": no, "cones": one})
    assert cones.cones_hold[1] == full.cones_hold[1] and cones.cones_fail[1] == full.cones_fail[1]
    assert np.array_equal(cones.bound, full.bound)
