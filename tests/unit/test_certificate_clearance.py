"""The certificate's leg clearance and interference rule (certify/clearance_eval.py) against an
independent path: the joint centres at sampled poses (CasADi point values of
design/pose_map.py) and a plain NumPy segment distance written here; the interference rule
through design/interference.py's paper_rule_batch; the same problem in metres and millimetres.

The problem: tests/problems/clearance_non_consecutive.yaml, whose platform is turned by about
2.7 rad so that legs 2, 4 and 6 twist around each other through the middle of the mechanism:
their distance depends on the pose (the closest points are inside the legs, not at joints)."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm.certify import certify_box
from casadi_pm.certify.clearance_eval import ClearanceEvaluator
from casadi_pm.design.interference import paper_rule_batch
from casadi_pm.design.pose_map import PoseMap
from casadi_pm.spec import problem_from_dict
from casadi_pm.spec.schema import Interference

ROOT = Path(__file__).resolve().parents[2]
TWISTED = ROOT / "tests" / "problems" / "clearance_non_consecutive.yaml"
LO = np.array([0.0, -0.02, 1.0, 2.66, -0.01, -0.01])
HI = np.array([0.1, 0.02, 1.1, 2.74, 0.01, 0.01])
DESIGN = np.array([0.6])
RADIUS = 0.01


def _problem(scale=1.0, clearance=0.005, d_min=None, radius=RADIUS):
    """The twisted hexapod with ``clearance`` (metres) between capsules of ``radius``, in metres
    (scale 1) or millimetres (scale 1000), optionally with the interference rule on all pairs."""
    node = yaml.safe_load(TWISTED.read_text())
    if scale != 1.0:
        node["units"] = {"length": "mm", "angle": "rad"}
        node["design"]["r"] = {k: v * scale for k, v in node["design"]["r"].items()}
        node["hexapod"]["layout"]["base_radius"] *= scale
        for pose in node["poses"]:
            pose["point"] = [v * scale for v in pose["point"]]
    node["constraints"]["leg_clearance"] = {
        "radius": radius * scale,
        "clearance": clearance * scale,
        "pairs": "all",
        "smoothing": 1e-4 * scale,
    }
    problem = problem_from_dict(node)
    if d_min is not None:
        pairs = tuple((k, l) for k in range(6) for l in range(k + 1, 6))
        problem = replace(
            problem, constraints=replace(problem.constraints, interference=Interference(d_min * scale, pairs))
        )
    return problem


def _scaled(poses, scale):
    """Poses in metres as poses in the problem's units (lengths times ``scale``)."""
    return poses * np.array([scale] * 3 + [1.0] * 3)


def _box(scale):
    return _scaled(LO, scale), _scaled(HI, scale)


def _segment_distance(p0, p1, q0, q1):
    """Distance of segments (..., 3), plain NumPy: the smaller of the interior stationary point
    of |p(s) - q(t)|^2 (if inside the unit square) and the four point-segment distances."""

    def point_segment(x, a, b):
        d = b - a
        t = np.clip(np.sum((x - a) * d, -1) / np.sum(d * d, -1), 0, 1)
        return np.linalg.norm(x - a - t[..., None] * d, axis=-1)

    u, v, w = p1 - p0, q1 - q0, p0 - q0
    a, b, c = np.sum(u * u, -1), np.sum(u * v, -1), np.sum(v * v, -1)
    d, e = np.sum(u * w, -1), np.sum(v * w, -1)
    den = a * c - b * b
    s, t = (b * e - c * d) / den, (a * e - b * d) / den
    inner = np.linalg.norm(w + s[..., None] * u - t[..., None] * v, axis=-1)
    inner = np.where((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1), inner, np.inf)
    return np.minimum.reduce(
        [
            inner,
            point_segment(p0, q0, q1),
            point_segment(p1, q0, q1),
            point_segment(q0, p0, p1),
            point_segment(q1, p0, p1),
        ]
    )


def _joints(problem, poses):
    """Base and platform joint centres (K, 6, 3) at poses (K, 6)."""
    f = PoseMap(problem).joints.map(len(poses))
    b, c = (np.asarray(v).reshape(3, len(poses), 6).transpose(1, 2, 0) for v in f(DESIGN * _scale(problem), poses.T))
    return b, c


def _scale(problem):
    return 1000.0 if problem.units.length == "mm" else 1.0


def _gaps(problem, poses):
    """(K, 15): the surface gap of every pair of legs (one capsule each) at each pose."""
    b, c = _joints(problem, poses)
    pairs = [(k, l) for k in range(6) for l in range(k + 1, 6)]
    radius = problem.constraints.leg_clearance.radius
    return np.stack([_segment_distance(b[:, k], c[:, k], b[:, l], c[:, l]) - 2 * radius for k, l in pairs], axis=1)


def _samples(lo, hi, n, seed=0):
    corners = np.array([[lo[i] if (k >> i) & 1 else hi[i] for i in range(6)] for k in range(64)])
    return np.vstack([corners, lo + np.random.default_rng(seed).uniform(0, 1, (n, 6)) * (hi - lo)])


def test_distance_bounds_enclose_the_sampled_distances():
    problem = _problem()
    evaluator = ClearanceEvaluator(PoseMap(problem), DESIGN)
    rng = np.random.default_rng(1)
    tight = []
    for width in (1.0, 0.3, 0.05, 0.003):
        for _ in range(4):
            start = LO + rng.uniform(0, 1 - width, 6) * (HI - LO)
            lo, hi = start, start + width * (HI - LO)
            poses = _samples(lo, hi, 300)
            dist = _gaps(problem, poses) + 2 * RADIUS
            sampled = dist.min(axis=0)
            lower, upper, _ = evaluator.distance_bounds(lo[None], hi[None])["leg_clearance"]
            at_mid = _gaps(problem, (0.5 * (lo + hi))[None])[0] + 2 * RADIUS
            assert np.all(lower[0] <= sampled)
            assert np.all(upper[0] >= at_mid)
            if width < 0.01:
                tight.append(np.max((sampled - lower[0]) / (dist.max(axis=0) - sampled)))
    # on small boxes the bound is below the sampled minimum by a few times the distance's own
    # variation over the box (first order: a fixed separating direction sees the legs' ends
    # turn, measured 3.8 times, where the closest points move less)
    assert max(tight) < 6


def test_clearance_proved_or_disproved_as_the_sampled_gaps_say():
    lowest = _gaps(_problem(), _samples(LO, HI, 3000)).min()
    assert 0.01 < lowest < 0.03  # the twisted legs' capsules come within 1-3 cm
    proved = certify_box(_problem(clearance=0.8 * lowest), DESIGN, LO, HI, max_boxes=4000, max_seconds=60)
    assert proved.status["leg_clearance"] == "proved"
    failing = _problem(clearance=1.2 * lowest)
    cert = certify_box(failing, DESIGN, LO, HI, max_boxes=4000, max_seconds=60)
    assert cert.status["leg_clearance"] == "disproved"
    cx = cert.counterexamples["leg_clearance"]
    pose = np.array(cx["pose"])
    assert np.all((pose >= LO) & (pose <= HI))
    gap = _gaps(failing, pose[None])[0]
    assert gap.min() < 1.2 * lowest and gap.min() == pytest.approx(cx["gap"], abs=1e-12)
    assert any(line.startswith("leg clearance (to 1e-07") and "disproved, at pose" in line for line in cert.lines())


@pytest.mark.parametrize("scale", [1.0, 1000.0])
def test_legs_crossing_between_the_sampled_poses_are_disproved(scale):
    """Legs 4 and 6 cross near phi = 2.5444 (their axes' distance falls linearly to 0 there);
    with 0.5 mm capsules and 0.2 mm clearance a grid of 99 poses keeps the gap (>= 0.53 mm),
    the certificate finds the pose between them where it is below the clearance."""
    lo, hi = np.array([0.045, 0.0, 1.05, 2.50, 0.0, -0.002]), np.array([0.055, 0.0, 1.05, 2.60, 0.0, 0.002])
    problem = _problem(scale, clearance=0.0002, radius=0.0005)
    grid = np.array(np.meshgrid(*[np.linspace(a, b, k) for a, b, k in zip(lo, hi, (3, 1, 1, 11, 1, 3))]))
    grid = _scaled(grid.reshape(6, -1).T, scale)
    clearance = problem.constraints.leg_clearance.clearance
    assert _gaps(problem, grid).min() >= 2 * clearance
    lo, hi = _scaled(lo, scale), _scaled(hi, scale)
    cert = certify_box(problem, DESIGN * scale, lo, hi, max_boxes=4000, max_seconds=60)
    assert cert.status["leg_clearance"] == "disproved"
    cx = cert.counterexamples["leg_clearance"]
    pose = np.array(cx["pose"])
    assert np.all((lo <= pose) & (pose <= hi))
    assert _gaps(problem, pose[None]).min() < clearance and cx["gap"] < clearance


@pytest.mark.parametrize("factor, state", [(0.9, "proved"), (1.5, "disproved")])
def test_same_verdicts_in_metres_and_millimetres(factor, state):
    """Leg clearance and the interference rule (all pairs), each proved below the sampled
    smallest distance and disproved above it, in both units."""
    m = _problem()
    poses = _samples(LO, HI, 3000)
    b, c = _joints(m, poses)
    pairs = [(k, l) for k in range(6) for l in range(k + 1, 6)]
    axis = []
    for k, l in pairs:
        d, applies = paper_rule_batch(b[:, k], c[:, k], b[:, l], c[:, l])
        axis.append(np.where(applies, d, np.inf))
    d_min = factor * float(np.min(axis))
    clearance = factor * float(_gaps(m, poses).min())
    verdicts = []
    for scale in (1.0, 1000.0):
        problem = _problem(scale, clearance, d_min)
        lo, hi = _box(scale)
        cert = certify_box(problem, DESIGN * scale, lo, hi, max_boxes=6000, max_seconds=60)
        verdicts.append((cert.status["leg_clearance"], cert.status["interference"]))
        if state == "disproved":
            cx = cert.counterexamples["interference"]
            pose = np.array(cx["pose"])
            bb, cc = _joints(problem, pose[None])
            k, l = cx["legs"][0] - 1, cx["legs"][1] - 1
            d, applies = paper_rule_batch(bb[:, k], cc[:, k], bb[:, l], cc[:, l])
            assert applies[0] and d[0] < d_min * scale
    assert verdicts == [(state, state)] * 2
