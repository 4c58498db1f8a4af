"""The committed results/delta_workspace/result.json (pm-optimize problems/delta_workspace.yaml
--no-plots) recomputed in closed form: the poses are the file's 27 grid points (they do not
move with the design), at the final design each pose's crank angles are one of the oracle's
two half-angle roots and its three spheres meet at the point with the platform level, and
the objective is the largest |d(X, Y, Z)/dq| by central differences of that intersection."""

import itertools
from pathlib import Path

import numpy as np
import yaml
from delta_oracle import inverse, sphere_centres, three_spheres

from casadi_pm import read_result
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "delta_workspace" / "result.json"
PROBLEM = ROOT / "problems" / "delta_workspace.yaml"


def test_committed_result_recomputed():
    result, spec = angles_in_radians(read_result(RESULT)), yaml.safe_load(PROBLEM.read_text())
    final, fixed = result["design"]["final"], spec["delta"]
    assert result["solver"]["status"] == "Solve_Succeeded"

    def lower(q):
        centres = sphere_centres(np.asarray(q, float), final["base_radius"], fixed["platform_radius"], fixed["crank"])
        return three_spheres(centres, final["rod"])[0]

    grid = spec["workspace"]["grid"]
    axes = [np.linspace(*grid[k][:2], grid[k][2]) for k in "xyz"]
    points = [np.array([x, y, z]) for z, y, x in itertools.product(axes[2], axes[1], axes[0])]
    assert len(result["poses"]) == len(points) == 27
    worst, h = 0.0, 1e-6
    for pose, point in zip(result["poses"], points):
        mode = pose["final"]["modes"][pose["final"]["selected_mode"]]
        q = np.array(list(mode["actuators"].values()))  # the final design's (pose["q"]: the initial's)
        assert np.allclose(mode["platform_point"], point, atol=1e-9)  # the workspace stayed put
        assert np.allclose(mode["orientation"], np.eye(3), atol=1e-9)
        assert np.allclose(lower(q), point, atol=1e-9)
        roots = inverse(point, final["base_radius"], fixed["platform_radius"], fixed["crank"], final["rod"])
        assert all(np.min(np.abs(np.angle(np.exp(1j * (qk - r))))) < 1e-8 for qk, r in zip(q, roots))
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            worst = max(worst, float(np.max(np.abs((lower(q + step) - lower(q - step)) / (2 * h)))))
    assert abs(worst - result["objective"]["final"]) < 1e-6
