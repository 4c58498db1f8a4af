"""The curvature enclosures of certify/taylor.py (third derivatives of q gathered by their
symmetry from one merged graph) against CasADi's plain, unmerged d/dx (d/dx (dq/dx)) and
d/dx (dg/dx) evaluated at seeded poses of the boxes (a different symbolic path: every
derivative order, no symmetry, no common-subexpression merging)."""

from pathlib import Path

import casadi as ca
import numpy as np

from casadi_pm.api import load_problem
from casadi_pm.certify.box_eval import BoxEvaluator
from casadi_pm.design.pose_map import PoseMap

ROOT = Path(__file__).resolve().parents[2]


def test_curvature_encloses_the_sampled_second_derivatives_of_a_and_g():
    problem = load_problem(ROOT / "tests/problems/h811_mm.yaml")
    design = np.asarray(problem.design_initial, float)
    maps = PoseMap(problem)
    ev = BoxEvaluator(maps, design, 90.0)
    p, x = maps.p, maps.x
    a = maps.inverse_jacobian(p, x)
    g = maps.cones(p, x)
    h_a = ca.jacobian(ca.vec(ca.jacobian(ca.vec(a), x)), x)  # rows (k, col j, row i), columns l
    h_g = ca.jacobian(ca.vec(ca.jacobian(g, x)), x)  # rows (k, cone c), columns l
    plain = ca.Function("test_plain_curvature", [p, x], [h_a, h_g])
    n_c = ev.n_cones
    assert n_c > 0
    rng = np.random.default_rng(3)
    centre = np.array([0.0, 0.0, 85.0, 0.0, 0.0, 0.0])
    half = np.array([4.0, 4.0, 3.0, 0.05, 0.05, 0.05])
    lo = centre - half + rng.uniform(-1, 1, (5, 6)) * half * 0.5
    hi = lo + 2 * half * rng.uniform(0.2, 1.0, (5, 6))
    (h_m, h_r), hg_mag = ev.curvature.enclose(lo, hi, (hi - lo) / 2)
    checked = 0
    for b in range(lo.shape[0]):
        for t in rng.uniform(0, 1, (40, 6)):
            xs = lo[b] + t * (hi[b] - lo[b])
            ha, hg = (np.asarray(v) for v in plain(design, xs))
            # ha[(k * 6 + j) * 6 + i, l] = d2 A_ij / dx_k dx_l; enclosure h[k, l, i, j]
            want = ha.reshape(6, 6, 6, 6).transpose(0, 3, 2, 1)
            got_lo, got_hi = h_m[b] - h_r[b], h_m[b] + h_r[b]
            slack = 1e-9 * (1 + np.abs(want))
            assert np.all(want >= got_lo - slack), f"box {b}: d2A below its enclosure by {np.max(got_lo - want)}"
            assert np.all(want <= got_hi + slack), f"box {b}: d2A above its enclosure by {np.max(want - got_hi)}"
            want_g = np.abs(hg.reshape(6, n_c, 6).transpose(1, 0, 2))  # (c, k, l)
            assert np.all(want_g <= hg_mag[b] + 1e-9 * (1 + want_g)), f"box {b}: |d2g| above its bound"
            checked += 1
    assert checked == 200
    # finite everywhere (a NaN or an infinite radius would silently turn the second-order forms off)
    assert np.all(np.isfinite(h_r)) and np.all(np.isfinite(hg_mag))


def test_degenerate_boxes_get_zero_curvature_bounds():
    problem = load_problem(ROOT / "tests/problems/h811_mm.yaml")
    ev = BoxEvaluator(PoseMap(problem), np.asarray(problem.design_initial, float), 90.0)
    x = np.array([[0.0, 0.0, 85.0, 0.0, 0.0, 0.0]])
    (h_m, h_r), hg = ev.curvature.enclose(x, x, np.zeros((1, 6)))
    assert not h_m.any() and not h_r.any() and not hg.any()
