"""The cone check before the solve (design/cone_reach.py): its closed-form joint centres
against the model's kinematics at analysed poses, and its warning's numbers against the
joint-cone angles of the model's own inverse kinematics at the design it names."""

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm import load_problem
from casadi_pm.design.cone_reach import check_cones_reachable
from casadi_pm.design.joint_cones import cone_angles
from casadi_pm.design.reachability import leg_joints
from casadi_pm.model.rotations import rotation_from_euler
from casadi_pm.numeric.analysis import Analyzer

SHIPPED = Path(__file__).resolve().parents[2] / "problems" / "hexapod_workspace.yaml"


def _oriented(cone_deg=None):
    """The shipped problem on 2 x 2 x 2 points x 8 orientations (every Euler angle
    +-0.15 rad): 64 poses, the shipped constraints (40 deg cones) unless ``cone_deg``."""
    data = yaml.safe_load(SHIPPED.read_text())
    a = (-0.15, 0.15)
    data["workspace"] = {
        "grid": {"x": [-0.2, 0.2, 2], "y": [-0.2, 0.2, 2], "z": [1.0, 1.3, 2]},
        "orientations": [[x, y, z] for x in a for y in a for z in a],
    }
    if cone_deg is not None:
        data["constraints"]["stroke"] = [[0.8, 2.0]] * 6
        for end in ("base", "platform"):
            data["constraints"]["joint_cones"][end]["max_angle_deg"] = cone_deg
    return load_problem(data)


def _model_cones(problem, design):
    """Cone angles (rad, (K, cones)) from the model's inverse kinematics at ``design``."""
    kin = Analyzer(problem).kin
    poses = Analyzer(problem).analyze_design(np.asarray(design, float))
    frames = [kin.pose(pa.configuration.theta, pa.configuration.q, design) for pa in poses]
    rot, base, plat = (np.array([np.asarray(f[i], float) for f in frames]) for i in (1, 3, 4))
    return cone_angles(problem.constraints.joint_cones, rot, base, plat), (rot, base, plat)


def test_closed_form_joint_centres_match_the_kinematics():
    problem = _oriented()
    design = np.asarray(problem.design_initial, float)
    _, (rot, base, plat) = _model_cones(problem, design)
    from casadi_pm.design.cone_reach import _Workspace

    batched = tuple(_Workspace(problem).joints(design))  # the mapped evaluation the check uses
    assert np.allclose(batched[0], base, atol=1e-9) and np.allclose(batched[1], plat, atol=1e-9)
    fn = leg_joints(problem)
    for k in (0, 17, 63):
        pose = problem.poses[k]
        r = rotation_from_euler(pose.euler, problem.platform.euler)
        assert np.allclose(r, rot[k], atol=1e-12)
        b, c = (np.asarray(v, float).T for v in fn(design, pose.point, r.ravel(order="F")))
        assert np.allclose(b, base[k], atol=1e-9) and np.allclose(c, plat[k], atol=1e-9)


def test_an_orientation_workspace_beyond_the_cones_is_warned_with_true_numbers():
    problem = _oriented()
    lines = check_cones_reachable(problem)
    assert len(lines) == 1, lines
    text = lines[0]
    assert "no design found keeps every joint in its cone" in text and "at all 64 poses" in text
    named = dict(re.findall(r"(\w+) = ([-0-9.e]+)", text))
    design = np.array([float(named[n]) for n in problem.design_names])
    beyond = float(re.search(r"still bends ([0-9.e]+) deg beyond", text).group(1))
    ang, _ = _model_cones(problem, design)
    lim = np.array([c.max_angle for c in problem.constraints.joint_cones])
    # the named design violates a cone by what the warning says (3 significant digits)
    assert np.degrees((ang - lim).max()) == pytest.approx(beyond, rel=5e-3)
    # and no sampled design of the box does better (a random-search oracle over the box)
    rng = np.random.default_rng(7)
    lo = np.array([d.lower for d in problem.design])
    hi = np.array([d.upper for d in problem.design])
    best = np.inf
    for u in rng.random((12, len(lo))):
        d = lo + u * (hi - lo)
        try:
            a, _ = _model_cones(problem, d)
        except Exception:  # a design whose poses do not assemble
            continue
        best = min(best, np.degrees((a - lim).max()))
    assert best > 0


def test_wider_cones_and_strokes_give_no_warning():
    assert check_cones_reachable(_oriented(cone_deg=50)) == []


def test_the_warning_is_kept_in_the_result_and_the_report():
    """What the check said on stderr before the solve stays with the result (the trial's
    infeasible run had it only on stderr) and the report marks the cones beyond their limit."""
    import casadi_pm
    from casadi_pm.output import report

    problem = _oriented()
    expected = check_cones_reachable(problem)
    result = casadi_pm.optimize(problem, quiet=True, max_iter=3)
    assert result.diagnostics.before_solve == expected
    text = "\n".join(report.warnings(result))
    assert "**Before the solve**: no design found keeps every joint in its cone" in text
    assert "not a feasible optimum" in text or "Design variables that ended on their bounds" not in text
