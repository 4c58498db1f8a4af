"""The committed results/rus_hexapod_workspace/result.json (pm-optimize
problems/rus_hexapod_workspace.yaml --no-plots) recomputed with the NumPy crank-rod
geometry (tests/rus_hexapod_oracle.py): at the final design every workspace pose's crank
angles are the oracle's closed-form inverse kinematics on the home configuration's branch,
the selected mode holds the platform at the pose, and the objective is the largest
|d(X, Y, Z)/dq| by central differences of the oracle's forward kinematics."""

import math
from pathlib import Path

import numpy as np
import yaml
from rus_hexapod_oracle import euler_zyx, fk, geometry, ik, residual

import casadi_pm
from casadi_pm.results.written_units import angles_in_radians

ROOT = Path(__file__).resolve().parents[2]
RESULT = ROOT / "results" / "rus_hexapod_workspace" / "result.json"
PROBLEM = ROOT / "problems" / "rus_hexapod_workspace.yaml"


def test_committed_result_recomputed():
    result = angles_in_radians(casadi_pm.read_result(RESULT))
    spec, problem = yaml.safe_load(PROBLEM.read_text()), casadi_pm.load_problem(PROBLEM)
    final, section = result["design"]["final"], spec["rus_hexapod"]
    geo = geometry(
        final["base_radius"],
        final["platform_radius"],
        section["crank"],
        final["rod"],
        math.radians(section["base_half_angle"]),
        math.radians(section["platform_half_angle"]),
        math.radians(section["crank_beta"]),
    )
    assert len(result["poses"]) == len(problem.poses) == 36
    worst, h = 0.0, 1e-6
    for pose, rec in zip(problem.poses, result["poses"]):
        mode = rec["final"]["modes"][rec["final"]["selected_mode"]]
        t, r = np.asarray(pose.point), euler_zyx(*pose.euler)
        assert np.allclose(mode["platform_point"], t, atol=1e-8) and np.allclose(mode["orientation"], r, atol=1e-10)
        q = np.array(list(mode["actuators"].values()))
        assert np.max(np.abs(np.angle(np.exp(1j * (q - ik(geo, t, r)[:, 0]))))) < 1e-8
        assert np.max(np.abs(residual(geo, q, t, r))) < 1e-8
        for i in range(6):
            step = np.zeros(6)
            step[i] = h
            ends = [fk(geo, q + s * step, t, r)[0] for s in (1, -1)]
            worst = max(worst, float(np.max(np.abs((ends[0] - ends[1]) / (2 * h)))))
    assert abs(worst - result["objective"]["final"]) < 1e-5 * result["objective"]["final"]
