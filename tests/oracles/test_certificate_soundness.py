"""The box certificate (casadi_pm/certify) against an independent search for the true maximum.

Issue 22: true maximum <= bound <= 1.01 x true maximum on two mechanisms with rotations.  The
true maximum is estimated in plain NumPy: the joint centres are read once at the reference
pose (base in the fixed frame, platform in the platform frame), then for each pose the
platform turns by R = Rz(phi) Ry(theta) Rx(psi) (zyx), the leg unit vectors u_k and the
lever arms r_k = R c_k give dq = [u_k, r_k x u_k] (dP, dw), and the rows X, Y, Z of its
inverse are dP/dq (they do not depend on how the orientation is parametrised); the maximum
is taken over the box's 64 corners, 20,000 seeded uniform poses and L-BFGS-B (finite
differences) from the 8 best of them.  Nothing of the certificate's interval code is used.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from casadi_pm.api import load_problem
from casadi_pm.certify import certify_box
from casadi_pm.design.pose_map import PoseMap
from support import numpy_max_entry

ROOT = Path(__file__).resolve().parents[2]


def _true_max(problem, design, lo, hi):
    b, c = (np.asarray(v).T for v in PoseMap(problem).joints(design, np.zeros(6)))  # the reference pose
    corners = np.array([[lo[i] if (k >> i) & 1 else hi[i] for i in range(6)] for k in range(64)])
    xs = np.vstack([corners, lo + np.random.default_rng(0).uniform(0, 1, (20000, 6)) * (hi - lo)])
    vals = np.array([numpy_max_entry(b, c, x) for x in xs])
    best = float(vals.max())
    width = hi - lo
    for x0 in xs[np.argsort(-vals)[:8]]:
        res = minimize(
            lambda u: -numpy_max_entry(b, c, lo + u * width),
            (x0 - lo) / width,
            method="L-BFGS-B",
            bounds=[(0, 1)] * 6,
        )
        best = max(best, -float(res.fun))
    return best


@pytest.mark.parametrize(
    "path, lo, hi",
    [
        ("problems/hexapod_workspace.yaml", [-0.2, -0.2, 1.0, -0.05, -0.05, -0.05], [0.2, 0.2, 1.3, 0.05, 0.05, 0.05]),
        ("tests/problems/h811_mm.yaml", [-17, -17, 78.5, -0.05, -0.05, -0.05], [17, 17, 91.5, 0.05, 0.05, 0.05]),
    ],
    ids=["hexapod_workspace_m", "h811_mm"],
)
def test_the_bound_holds_and_is_within_one_percent_of_the_true_maximum(path, lo, hi):
    problem = load_problem(ROOT / path)
    design = np.asarray(problem.design_initial, float)
    lo, hi = np.array(lo, float), np.array(hi, float)
    cert = certify_box(problem, design, lo, hi, rtol=1e-3, max_seconds=60)
    assert cert.status["objective"] == "proved" and cert.status["regularity"] == "proved"
    true_max = _true_max(problem, design, lo, hi)
    assert true_max <= cert.bound
    assert cert.bound <= 1.01 * true_max
