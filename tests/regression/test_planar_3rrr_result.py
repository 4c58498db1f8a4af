"""The committed results/planar_3rrr/result.json (pm-optimize problems/planar_3rrr.yaml
--no-plots) recomputed with the NumPy 3-RRR (tests/planar_3rrr_oracle.py): at the final
design each pose's selected mode is a real root of the 3-RPR polynomial at the elbows, the
circle intersections give its crank angles back, and the objective is the largest of
|dX/dq|, |dY/dq| and 60 |dphi/dq| by central differences of the oracle's pose solver."""

from pathlib import Path

import numpy as np
import yaml
from planar_3rrr_oracle import direct_kinematics, inverse_kinematics, pose

from casadi_pm import read_result
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "planar_3rrr" / "result.json"
PROBLEM = ROOT / "problems" / "planar_3rrr.yaml"
ANGLES = np.radians([90, 210, 330])  # the problem's base and platform points, as its expressions write them


def test_committed_result_recomputed():
    # radians whatever the file was written in (result.json follows the problem file's angle unit)
    result, spec = angles_in_radians(read_result(RESULT)), yaml.safe_load(PROBLEM.read_text())
    final = result["design"]["final"]
    assert spec["planar_3rrr"]["base"][1] == ["250*cos(7*pi/6)", "250*sin(7*pi/6)"]
    base = 250 * np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])
    plat = 60 * np.column_stack([np.cos(ANGLES), np.sin(ANGLES)])
    l1, l2 = final["proximal"], final["distal"]
    length = spec["objective"]["characteristic_length"]
    worst, h = 0.0, 1e-6
    for rec, written in zip(result["poses"], spec["poses"]):
        q = np.asarray(rec["q"], float)
        assert np.allclose(q, np.radians(written["q"]), atol=1e-12)  # radians, as read back
        start = rec["initial"]["modes"][rec["initial"]["selected_mode"]]
        assert abs(start["euler"]["phi"]) < 0.2  # the working mode at the start, not the one turned by -85 deg
        mode = rec["final"]["modes"][rec["final"]["selected_mode"]]
        x = np.array([mode["platform_point"][0], mode["platform_point"][1], mode["euler"]["phi"]])
        roots = direct_kinematics(base, plat, l1, l2, q)
        assert min(np.max(np.abs(np.subtract(r, x))) for r in roots) < 1e-8
        assert np.allclose(inverse_kinematics(base, plat, l1, l2, x, [0, 0, 0]), q, atol=1e-8)
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            d = (pose(base, plat, l1, l2, q + step, x) - pose(base, plat, l1, l2, q - step, x)) / (2 * h)
            worst = max(worst, abs(d[0]), abs(d[1]), length * abs(d[2]))
    assert abs(worst - result["objective"]["final"]) < 1e-6 * result["objective"]["final"]
