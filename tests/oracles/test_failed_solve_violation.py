"""Issue 20: a failed solve's message gave "IPOPT did not converge (status
Invalid_Number_Detected, max constraint violation 0.00e+00)" above a list of closure and
pose constraints violated by up to 0.09 (an 8-pose hexapod workspace, strokes [1.1, 1.45]):
IPOPT's returned g after Invalid_Number_Detected is not the g of the returned x.  The
number must be the violation of the iterate reported, here recomputed in plain NumPy
from that iterate (leg lengths of the semi-regular layout, platform point, strokes)."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import report
from casadi_pm.spec import problem_from_dict
from support import solve, zyx_rotation

ROOT = Path(__file__).resolve().parents[2]
STROKE = (1.1, 1.45)
# the semi-regular layout of problems/hexapod_workspace.yaml (its header): base pairs about
# 0/120/240 deg, platform pairs about 60/180/300 deg; per leg (centre deg, side) on each circle
BASE_PAIRS = [(0, -1), (0, 1), (120, -1), (120, 1), (240, -1), (240, 1)]
PLATFORM_PAIRS = [(-60, 1), (60, -1), (60, 1), (180, -1), (180, 1), (300, -1)]


def circle(radius, spacing, pairs):
    ang = np.array([math.radians(c) + side * spacing / 2 for c, side in pairs])
    return radius * np.column_stack([np.cos(ang), np.sin(ang), np.zeros(6)])


@pytest.fixture(scope="module")
def failed_solve():
    data = yaml.safe_load((ROOT / "problems" / "hexapod_workspace.yaml").read_text())
    data["name"] = "hexapod_workspace_8"
    data["workspace"]["grid"] = {"x": [-0.2, 0.2, 2], "y": [-0.2, 0.2, 2], "z": [1.0, 1.3, 2]}
    data["constraints"]["stroke"] = [list(STROKE)] * 6
    problem = problem_from_dict(data)
    # the virtual machine: no C to compile for one solve (9 s here, same iterates and status)
    result, outcome = solve(problem, analyzer=Analyzer(problem, codegen=False))
    return problem, result, outcome


def test_the_reported_violation_is_the_returned_iterates(failed_solve):
    problem, result, outcome = failed_solve
    sol = outcome.solution
    assert not sol.success  # the case of the report: IPOPT stops without converging
    radius, base_spacing, platform_spacing = sol.design
    base = circle(1.0, base_spacing, BASE_PAIRS)
    plat = circle(radius, platform_spacing, PLATFORM_PAIRS)
    worst = 0.0
    for theta, q, pose in zip(sol.thetas, sol.qs, problem.poses):
        theta, q = np.asarray(theta, float).ravel(), np.asarray(q, float).ravel()
        yaw, pitch, roll = theta[3:]  # the model's unknowns: Rz(yaw) Ry(pitch) Rx(roll)
        t, rot = theta[:3], zyx_rotation(yaw, roll, pitch)  # support.zyx_rotation(phi, psi about x, theta about y)
        closure = np.linalg.norm(t + plat @ rot.T - base, axis=1) - q  # UPS: q_k is the length of leg k
        off_target = t - np.asarray(pose.point)  # P is the platform centre
        stroke = np.maximum(np.maximum(STROKE[0] - q, q - STROKE[1]), 0)
        worst = max(worst, np.max(np.abs(closure)), np.max(np.abs(off_target)), np.max(stroke))
    assert worst > 1e-3  # the iterate is infeasible, as the list of violated constraints says
    assert result.solver.max_constraint_violation == pytest.approx(worst, rel=1e-9)
    listed = result.diagnostics.last_iterate_violations
    listed_worst = max(abs(v.value - v.limit) for v in listed if v.kind in ("closure", "pose"))
    assert listed_worst == pytest.approx(worst, rel=1e-9)
    head = next(line for line in report.warnings(result) if "IPOPT did not converge" in line)
    printed = float(re.search(r"max constraint violation ([-+.\deE]+)\)", head).group(1))
    assert printed == float(f"{worst:.2e}")


def test_last_iterate_cone_violations_name_their_own_pose(monkeypatch):
    """The trial's desk simulator: every joint-cone message of the last iterate said "pose 1"
    whatever its pose; each now names the pose its record holds."""

    from casadi_pm.api import load_problem, optimize

    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = yaml.safe_load((ROOT / "problems" / "hexapod_workspace.yaml").read_text())
    data["constraints"]["joint_cones"] = {"base": {"max_angle_deg": 25, "axis": "normal"}}
    result = optimize(load_problem(data), max_iter=1, plots=False, quiet=True)
    cones = [v for v in result.diagnostics.last_iterate_violations if v.kind == "joint_cone"]
    assert len({v.pose for v in cones}) > 1
    assert all(v.message.startswith(f"pose {v.pose}:") for v in cones)
