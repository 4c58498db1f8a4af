"""The committed results/delta/result.json (pm-optimize problems/delta.yaml --no-plots)
recomputed in closed form: at the final design, each pose's selected mode has the platform
level at the lower intersection of the three spheres, and the objective is the largest
|d(X, Y, Z)/dq| by central differences of that intersection."""

from pathlib import Path

import numpy as np
import yaml
from delta_oracle import sphere_centres, three_spheres

from casadi_pm import read_result
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "delta" / "result.json"
PROBLEM = ROOT / "problems" / "delta.yaml"


def test_committed_result_recomputed():
    # radians whatever the file was written in (result.json follows the problem file's angle unit)
    result, spec = angles_in_radians(read_result(RESULT)), yaml.safe_load(PROBLEM.read_text())
    final, fixed = result["design"]["final"], spec["delta"]

    def lower(q):
        centres = sphere_centres(np.asarray(q, float), final["base_radius"], fixed["platform_radius"], fixed["crank"])
        return three_spheres(centres, final["rod"])[0]

    worst, h = 0.0, 1e-6
    for pose in result["poses"]:
        q = np.asarray(pose["q"], float)
        mode = pose["final"]["modes"][pose["final"]["selected_mode"]]
        assert np.allclose(mode["orientation"], np.eye(3), atol=1e-9)
        assert np.allclose(mode["platform_point"], lower(q), atol=1e-9)
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            worst = max(worst, float(np.max(np.abs((lower(q + step) - lower(q - step)) / (2 * h)))))
    assert abs(worst - result["objective"]["final"]) < 1e-6
