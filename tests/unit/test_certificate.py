"""Certificates over pose boxes (certify/) against independent paths: CasADi's point values of
the pose maps (design/pose_map.py) on dense samples of the box, the actuator values at a
reported counterexample, the sign of det A along a segment, and the same problem in metres
and in millimetres."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from casadi_pm.api import load_problem
from casadi_pm.certify import certify_box
from casadi_pm.certify.box_eval import BoxEvaluator
from casadi_pm.design.pose_map import PoseMap
from casadi_pm.spec.schema import Load, Objective

ROOT = Path(__file__).resolve().parents[2]
WORKSPACE = ROOT / "problems" / "hexapod_workspace.yaml"


def _corners(lo, hi, dims=6):
    """The 2^dims corners of the box over its first ``dims`` coordinates (the others at lo)."""
    return np.array([[lo[i] if (k >> i) & 1 else hi[i] for i in range(6)] for k in range(2**dims)])


def _longest_leg_at_corners(maps, p, lo, hi, dims):
    corners = _corners(lo, hi, dims)
    return float(np.max(np.asarray(maps.actuators.map(len(corners))(p, corners.T))))


def _sampled_max(problem, lo, hi, n=4000, seed=0):
    """max |entry| over a seeded sample of the box (its corners included)."""
    maps = PoseMap(problem)
    p = np.asarray(problem.design_initial, float)
    rng = np.random.default_rng(seed)
    xs = np.vstack([_corners(lo, hi), lo + rng.uniform(0, 1, (n, 6)) * (hi - lo)])
    return float(np.max(np.abs(np.asarray(maps.entries.map(xs.shape[0])(p, xs.T)))))


def test_bound_covers_and_approaches_the_sampled_maximum():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    lo = np.array([0.05, -0.1, 1.1, -0.01, 0.0, -0.01])
    hi = np.array([0.1, -0.05, 1.15, 0.01, 0.01, 0.0])
    cert = certify_box(problem, p, lo, hi, rtol=1e-3, max_seconds=60)
    sampled = _sampled_max(problem, lo, hi)
    assert cert.status == {
        "objective": "proved",
        "regularity": "proved",
        "strokes": "proved",
        "joint_cones": "proved",
        "leg_clearance": "proved",
        "interference": "proved",
    }
    assert cert.bound >= sampled
    assert cert.bound <= sampled * 1.01
    assert cert.reached <= sampled * (1 + 1e-9)  # a value reached in the box: no more than its max
    assert cert.bound <= cert.reached * (1 + 1e-3)
    record = json.loads(json.dumps(cert.to_dict()))
    assert record["status"]["objective"] == "proved" and record["undecided_boxes"]["count"] == 0
    assert any(line.startswith("objective bound within 0.001") and line.endswith(": proved.") for line in cert.lines())


def test_a_target_below_the_maximum_is_disproved_at_a_pose_exceeding_it():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    lo = np.array([0.1, -0.2, 1.2, 0, 0, 0])
    hi = np.array([0.2, -0.1, 1.3, 0, 0, 0])
    target = 0.98 * _sampled_max(problem, lo, hi)
    cert = certify_box(problem, p, lo, hi, target=target, max_seconds=30)
    assert cert.status["objective"] == "disproved"
    pose = np.array(cert.counterexamples["objective"]["pose"])
    assert np.all(lo <= pose) and np.all(pose <= hi)
    assert np.max(np.abs(np.asarray(maps.entries(p, pose)))) > target * (1 + 1e-3)


def test_narrowed_strokes_are_disproved_at_a_pose_outside_them():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    lo = np.array([-0.05, -0.05, 1.0, 0, 0, 0])
    hi = np.array([0.05, 0.05, 1.3, 0, 0, 0])
    q = np.asarray(maps.actuators.map(50)(p, (lo + np.linspace(0, 1, 50)[:, None] * (hi - lo)).T))
    # strokes that the sampled segment leaves: below the longest leg length reached
    narrowed = tuple((0.9, float(0.5 * (q.min() + q.max()))) for _ in range(6))
    problem = replace(problem, constraints=replace(problem.constraints, stroke=narrowed))
    cert = certify_box(problem, p, lo, hi, max_seconds=20)
    assert cert.status["strokes"] == "disproved"
    cx = cert.counterexamples["strokes"]
    pose = np.array(cx["pose"])
    assert np.all(lo <= pose) and np.all(pose <= hi)
    q_at = np.asarray(maps.actuators(p, pose)).ravel()
    assert np.any((q_at < 0.9) | (q_at > narrowed[0][1]))
    assert cx["q"] == pytest.approx(q_at[cx["leg"] - 1])
    # the other properties are still decided over the box
    assert cert.status["regularity"] == "proved" and cert.status["objective"] == "proved"


def test_a_box_around_a_singular_pose_is_not_proved_regular():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    # det A changes sign along psi at the centre (found by sampling, independent of certify/)
    psi = np.linspace(0.9, 1.3, 81)
    det = [np.linalg.det(np.asarray(maps.inverse_jacobian(p, [0, 0, 1.15, 0, s, 0]))) for s in psi]
    change = np.flatnonzero(np.sign(det[1:]) != np.sign(det[:-1]))
    assert change.size, "the test needs a sign change of det A on the sampled segment"
    s0 = psi[change[0]]
    lo = np.array([-0.01, -0.01, 1.14, -0.01, s0 - 0.02, -0.01])
    hi = np.array([0.01, 0.01, 1.16, 0.01, s0 + 0.03, 0.01])
    cert = certify_box(problem, p, lo, hi, max_seconds=20, max_boxes=4000)
    assert cert.status["regularity"] != "proved"
    assert cert.bound == np.inf and cert.status["objective"] != "proved"
    record = json.loads(json.dumps(cert.to_dict(), allow_nan=False))  # result.json: no Infinity
    assert record["bound"] is None and record["status"]["regularity"] == cert.status["regularity"]
    if cert.status["regularity"] == "disproved":
        cx = cert.counterexamples["regularity"]
        a, b = (np.asarray(maps.inverse_jacobian(p, x)) for x in cx["between"])
        assert np.sign(np.linalg.det(a)) != np.sign(np.linalg.det(b))
        assert np.all(lo <= np.array(cx["pose"])) and np.all(np.array(cx["pose"]) <= hi)


def test_metres_and_millimetres_give_the_same_certificate():
    m = load_problem(ROOT / "tests" / "problems" / "h811_m.yaml")
    mm = load_problem(ROOT / "tests" / "problems" / "h811_mm.yaml")
    lo = np.array([-0.003, 0.003, 0.081, -0.015, 0.005, -0.005])
    hi = np.array([-0.001, 0.005, 0.083, -0.005, 0.015, 0.005])
    scale = np.array([1000, 1000, 1000, 1, 1, 1.0])
    cm = certify_box(m, np.asarray(m.design_initial, float), lo, hi, max_seconds=30)
    cmm = certify_box(mm, np.asarray(mm.design_initial, float), lo * scale, hi * scale, max_seconds=30)
    assert cm.status == cmm.status
    assert cm.status["objective"] == "proved"
    assert cm.bound == pytest.approx(cmm.bound, rel=1e-6)
    assert cm.boxes == cmm.boxes


def test_force_entries_enclose_the_driving_forces():
    """The objective's linear map W (driving forces -J^T w) against PoseMap.entries."""
    problem = load_problem(WORKSPACE)
    problem = replace(
        problem, objective=Objective(kind="force"), load=Load(force=(0.0, 0.0, -100.0), moment=(5.0, 0, 0))
    )
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    evaluator = BoxEvaluator(maps, p)
    x = np.array([[0.05, -0.1, 1.2, 0.02, -0.01, 0.03], [-0.1, 0.1, 1.05, 0, 0, 0]])
    (e_m, e_r), regular = evaluator.point_entries(x)
    assert regular.all()
    for k in range(2):
        expected = np.asarray(maps.entries(p, x[k])).ravel()
        assert np.all(np.abs(expected - e_m[k]) <= e_r[k] + 1e-12 * np.abs(expected).max())


def test_what_the_budget_leaves_open_is_reported_with_location_and_size():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    lo = np.array([-0.2, -0.2, 1.0, -0.05, -0.05, -0.05])
    hi = np.array([0.2, 0.2, 1.3, 0.05, 0.05, 0.05])
    cert = certify_box(problem, p, lo, hi, max_boxes=200, max_seconds=30)
    assert cert.budget_exhausted and cert.boxes <= 200
    assert cert.status["objective"] == "undecided"
    assert cert.bound >= _sampled_max(problem, lo, hi, n=500)
    record = cert.to_dict()["undecided_boxes"]
    assert record["count"] == len(cert.open_boxes) > 0
    assert 0 < record["volume_fraction"] <= 1 + 1e-12
    assert 0 < len(record["listed"]) <= 20
    for box in record["listed"]:
        b_lo, b_hi = np.array(box["lo"]), np.array(box["hi"])
        assert np.all(lo <= b_lo) and np.all(b_hi <= hi) and np.all(b_lo <= b_hi)
        np.testing.assert_allclose(box["widths"], b_hi - b_lo)
        assert "objective" in box["undecided"]
    assert any("undecided" in line for line in cert.lines())


def test_bad_inputs_are_refused_with_the_key():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    lo, hi = np.zeros(6), np.ones(6)
    with pytest.raises(ValueError, match="design needs 3 finite values"):
        certify_box(problem, p[:2], lo, hi)
    with pytest.raises(ValueError, match="lo <= hi"):
        certify_box(problem, p, hi, lo)
    with pytest.raises(ValueError, match="target must be a positive number"):
        certify_box(problem, p, lo, hi, target=-1.0)


def test_a_dask_client_gives_the_same_certificate():
    from distributed import Client, LocalCluster

    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    lo = np.array([0.05, -0.1, 1.1, -0.01, 0.0, -0.01])
    hi = np.array([0.1, -0.05, 1.15, 0.01, 0.01, 0.0])
    here = certify_box(problem, p, lo, hi)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)
    with cluster, Client(cluster) as client:
        there = certify_box(problem, p, lo, hi, client=client)
    assert there.status == here.status
    assert there.bound == pytest.approx(here.bound, rel=1e-3)
    assert there.bound >= _sampled_max(problem, lo, hi, n=500)


def test_progress_reports_boxes_and_a_bound_above_the_final_one(monkeypatch):
    import casadi_pm.certify.certificate as certificate

    monkeypatch.setattr(certificate, "PROGRESS_SECONDS", 0.0)
    monkeypatch.setattr(certificate, "BATCH", 16)
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    # a box of several batches (63 boxes): a smaller one is proved in its first box
    lo = np.array([0.0, -0.15, 1.05, -0.03, -0.02, -0.03])
    hi = np.array([0.15, 0.0, 1.2, 0.03, 0.03, 0.02])
    seen = []
    cert = certify_box(problem, p, lo, hi, progress=seen.append)
    assert len(seen) >= 2
    assert [s["boxes"] for s in seen] == sorted(s["boxes"] for s in seen) and seen[-1]["boxes"] <= cert.boxes
    assert all(s["bound"] >= cert.bound * (1 - 1e-12) for s in seen)
    assert all(s["reached"] <= cert.reached for s in seen)


def test_a_stroke_exceeded_only_near_a_corner_is_disproved_there():
    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    lo = np.array([-0.2, -0.2, 1.0, 0, 0, 0])
    hi = np.array([0.2, 0.2, 1.3, 0, 0, 0])
    longest = _longest_leg_at_corners(maps, p, lo, hi, 3)
    narrowed = tuple((0.9, longest - 1e-6) for _ in range(6))  # exceeded within ~1e-6 of a corner
    problem = replace(problem, constraints=replace(problem.constraints, stroke=narrowed))
    cert = certify_box(problem, p, lo, hi, max_boxes=1)  # the whole box, once: its midpoint is inside
    assert cert.status["strokes"] == "disproved"
    q_at = np.asarray(maps.actuators(p, cert.counterexamples["strokes"]["pose"])).ravel()
    assert q_at.max() > longest - 1e-6


def test_a_stroke_met_to_the_solvers_tolerance_is_proved_and_one_beyond_it_is_not():
    """An optimum sits on its active strokes to IPOPT's tolerance (the trial's optics
    hexapod: q5 = 130 - 6e-11 mm at a corner was "disproved"): a stroke ending 1e-9 of its
    width inside the largest leg length over the box (at a corner: a leg length is a convex
    function of the platform's translation) is proved, one ending 1e-4 of its width inside
    it is disproved."""
    from casadi_pm.design.exchange import VIOLATION_RTOL

    problem = load_problem(WORKSPACE)
    p = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    lo = np.array([-0.05, -0.05, 1.0, 0, 0, 0])
    hi = np.array([0.05, 0.05, 1.3, 0, 0, 0])
    q_max = _longest_leg_at_corners(maps, p, lo, hi, 6)
    width = q_max - 0.9
    assert 1e-9 < VIOLATION_RTOL < 1e-4
    for inside, status in ((1e-9, "proved"), (1e-4, "disproved")):
        top = q_max - inside * width
        stroke = tuple((0.9, top) for _ in range(6))
        narrowed = replace(problem, constraints=replace(problem.constraints, stroke=stroke))
        cert = certify_box(narrowed, p, lo, hi, max_seconds=20)
        assert cert.status["strokes"] == status, (inside, cert.status)
