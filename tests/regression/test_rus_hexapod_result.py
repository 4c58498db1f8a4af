"""The committed results/rus_hexapod/result.json (pm-optimize problems/rus_hexapod.yaml
--no-plots) recomputed with the NumPy crank-rod geometry (tests/rus_hexapod_oracle.py): at
the final design each pose's selected mode closes the six rods, the oracle's closed-form
inverse kinematics gives its crank angles back, and the objective is the largest
|d(X, Y, Z)/dq| by central differences of the oracle's forward kinematics."""

import math
from pathlib import Path

import numpy as np
import yaml
from rus_hexapod_oracle import fk, geometry, ik, residual

from casadi_pm import read_result
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "rus_hexapod" / "result.json"
PROBLEM = ROOT / "problems" / "rus_hexapod.yaml"


def test_committed_result_recomputed():
    # radians whatever the file was written in (result.json follows the problem file's angle unit)
    result, spec = angles_in_radians(read_result(RESULT)), yaml.safe_load(PROBLEM.read_text())
    final, section = result["design"]["final"], spec["rus_hexapod"]
    assert spec["units"]["angle"] == "deg"
    geo = geometry(
        final["base_radius"],
        final["platform_radius"],
        section["crank"],
        final["rod"],
        math.radians(section["base_half_angle"]),
        math.radians(section["platform_half_angle"]),
        math.radians(section["crank_beta"]),
    )
    worst, h = 0.0, 1e-6
    for pose, written in zip(result["poses"], spec["poses"]):
        q = np.asarray(pose["q"], float)
        assert np.allclose(q, np.radians(written["q"]), atol=1e-12)  # radians, as read back
        mode = pose["final"]["modes"][pose["final"]["selected_mode"]]
        t, r = np.asarray(mode["platform_point"]), np.asarray(mode["orientation"])
        assert t[2] > 0 and np.max(np.abs(residual(geo, q, t, r))) < 1e-8
        roots = ik(geo, t, r)
        assert np.max(np.min(np.abs(roots - q[:, None]), axis=1)) < 1e-8
        for i in range(6):
            step = np.zeros(6)
            step[i] = h
            ends = [fk(geo, q + s * step, t, r)[0] for s in (1, -1)]
            worst = max(worst, float(np.max(np.abs((ends[0] - ends[1]) / (2 * h)))))
    assert abs(worst - result["objective"]["final"]) < 1e-5 * result["objective"]["final"]
