"""The committed results/prs3/result.json (pm-optimize problems/prs3.yaml --no-plots)
recomputed with the NumPy leg equations (tests/prs3_oracle.py): at the final design each
pose's selected mode solves the leg equations, the closed-form inverse kinematics gives its
slider travels back, and the objective is the largest of |dZ/dq|, 80 |dpsi/dq| and
80 |dtheta/dq| by central differences of the oracle's forward kinematics."""

import math
from pathlib import Path

import numpy as np
import yaml
from prs3_oracle import forward_kinematics, geometry, inverse_kinematics, leg_equations

from casadi_pm import read_result
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "prs3" / "result.json"
PROBLEM = ROOT / "problems" / "prs3.yaml"


def test_committed_result_recomputed():
    # radians whatever the file was written in (result.json follows the problem file's angle unit)
    result, spec = angles_in_radians(read_result(RESULT)), yaml.safe_load(PROBLEM.read_text())
    final, section = result["design"]["final"], spec["prs3"]
    length = spec["objective"]["characteristic_length"]
    geo = geometry(
        final["base_radius"],
        section["platform_radius"],
        final["rod"],
        math.radians(section["rail_angle"]),
        np.radians(section["arm_angles"]),
    )
    worst, h = 0.0, 1e-4
    for pose, written in zip(result["poses"], spec["poses"]):
        q = np.asarray(pose["q"], float)
        assert np.allclose(q, written["q"], atol=1e-12)  # lengths: not converted
        mode = pose["final"]["modes"][pose["final"]["selected_mode"]]
        e = mode["euler"]
        x = np.array([*mode["platform_point"], e["phi"], e["psi"], e["theta"]])
        assert x[2] > 0 and np.max(np.abs(leg_equations(geo, x, q))) < 1e-6
        assert np.max(np.abs(x[3:])) < 0.5  # the working mode: upright, tilted a little (not a flipped one)
        assert np.allclose(inverse_kinematics(geo, x), q, atol=1e-8)
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            d = (forward_kinematics(geo, q + step, x) - forward_kinematics(geo, q - step, x)) / (2 * h)
            worst = max(worst, abs(d[2]), length * abs(d[4]), length * abs(d[5]))
    assert abs(worst - result["objective"]["final"]) < 1e-6 * result["objective"]["final"]
