"""certify/box_eval.py encloses a batch with or without the strokes and the cone rows (most
boxes of a certificate need the objective only, which then skips q, g and their derivatives
over the box): the objective's enclosure is the same either way, and every enclosure holds
the values CasADi's point maps (design/pose_map.py, no interval code) give on seeded poses of
the boxes: |entries| below the bound, q and the cone rows within theirs."""

from pathlib import Path

import numpy as np

from casadi_pm.api import load_problem
from casadi_pm.certify.box_eval import BoxEvaluator
from casadi_pm.design.pose_map import PoseMap

ROOT = Path(__file__).resolve().parents[2]
# the H-811-class region of issue 22 (benchmarks/h811_box.yaml): mm and rad
LO = np.array([-17, -17, 78.5, -0.1745, -0.1745, -0.1745])
HI = np.array([17, 17, 91.5, 0.1745, 0.1745, 0.1745])


def test_the_objective_is_enclosed_alike_with_or_without_the_constraint_families():
    problem = load_problem(ROOT / "tests/problems/h811_mm.yaml")
    design = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    ev = BoxEvaluator(maps, design, 90.0)
    rng = np.random.default_rng(3)
    n = 24
    centre = LO + rng.uniform(0, 1, (n, 6)) * (HI - LO)
    half = (HI - LO) * rng.choice([1 / 64, 1 / 16, 1 / 8], (n, 1))
    lo, hi = np.maximum(centre - half, LO), np.minimum(centre + half, HI)
    full = ev.enclose(lo, hi)
    alone = ev.enclose(lo, hi, strokes=False, cones=False)
    assert alone.strokes is None and alone.cones is None
    assert full.strokes is not None and full.cones is not None
    for name in ("upper", "slope_lo", "slope_hi", "smear"):
        assert np.array_equal(getattr(full.objective, name), getattr(alone.objective, name))
    assert np.array_equal(full.regular, alone.regular) and np.array_equal(full.reached, alone.reached)
    assert full.regular.any()
    k = 200
    entries, q_of, cones = (f.map(k) for f in (maps.entries, maps.actuators, maps.cones))
    s_lo, s_hi = np.asarray(problem.constraints.stroke, float).T
    for b in range(n):
        xs = lo[b] + rng.uniform(0, 1, (k, 6)) * (hi[b] - lo[b])
        e = np.abs(np.asarray(entries(design, xs.T)))  # (entries, k)
        if full.regular[b]:
            assert e.max() <= alone.objective.upper[b].max()
            assert alone.reached[b] <= full.objective.upper[b].max()
        q = np.asarray(q_of(design, xs.T)).T  # (k, 6)
        # strokes' rows: s_lo - q and q - s_hi, bounded above over the box with the stroke
        # widened by its tolerance (box_eval: stroke_tol)
        assert np.all(s_lo - q <= full.strokes.upper[b][:6] + ev.stroke_tol)
        assert np.all(q - s_hi <= full.strokes.upper[b][6:] + ev.stroke_tol)
        g = np.asarray(cones(design, xs.T)).T  # (k, cones)
        assert np.all(-g <= full.cones.upper[b] + ev.cone_tol.max())
