"""The committed results/planar_3rpr/result.json (pm-optimize problems/planar_3rpr.yaml
--no-plots) recomputed in NumPy: at the final design, each pose's selected mode is a real
root of the 3-RPR's direct-kinematics polynomial, and the objective is the largest entry of
the Jacobian of (X, Y, 3 m x phi) in the leg lengths by central differences."""

from pathlib import Path

import numpy as np
import yaml
from planar_3rpr_oracle import numpy_direct_kinematics, numpy_pose

from casadi_pm import read_result
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "planar_3rpr" / "result.json"
PROBLEM = ROOT / "problems" / "planar_3rpr.yaml"


def geometry(design, twist):
    """Base and platform points of problems/planar_3rpr.yaml, written again in NumPy."""
    rb, rp, skew = design["base_radius"], design["platform_radius"], design["base_skew"]
    angles = np.pi / 2 + np.array([0.0, 2 * np.pi / 3 + skew, 4 * np.pi / 3 - skew])
    base = rb * np.column_stack([np.cos(angles), np.sin(angles)])
    turned = np.pi / 2 + twist + np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    return base, rp * np.column_stack([np.cos(turned), np.sin(turned)])


def test_committed_result_recomputed():
    # radians whatever the file was written in (result.json follows the problem file's angle unit)
    result, spec = angles_in_radians(read_result(RESULT)), yaml.safe_load(PROBLEM.read_text())
    base, plat = geometry(result["design"]["final"], spec["parameters"]["twist"])
    length, h = result["objective"]["characteristic_length"], 1e-6
    worst = 0.0
    for pose in result["poses"]:
        rho = np.asarray(pose["q"], float)
        mode = pose["final"]["modes"][pose["final"]["selected_mode"]]
        x = np.array([*mode["platform_point"][:2], mode["euler"]["phi"]])
        _, real = numpy_direct_kinematics(rho**2, base, plat)
        assert min(np.max(np.abs(np.subtract(r, x))) for r in real) < 1e-7  # a real assembly of the design
        jac = np.zeros((3, 3))
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            up = numpy_pose((rho + step) ** 2, x, base, plat)
            down = numpy_pose((rho - step) ** 2, x, base, plat)
            jac[:, i] = (up - down) / (2 * h)
        jac[2] *= length
        worst = max(worst, float(np.max(np.abs(jac))))
    assert abs(worst - result["objective"]["final"]) < 1e-6
