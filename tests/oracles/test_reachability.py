"""Before the solve (design/reachability.py, results/start_check.py): the closed-form
actuator values against a NumPy re-implementation of the semi-regular hexapod, a workspace
the strokes cannot reach refused with exit 2 and the numbers, a start outside its strokes
said on stderr before IPOPT runs."""

import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from casadi_pm import api
from casadi_pm.design.reachability import check_reachable, leg_actuators
from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict

WORKSPACE = "problems/hexapod_workspace.yaml"


def _shipped(**grid):
    with open(WORKSPACE) as fh:
        data = yaml.safe_load(fh)
    data["workspace"]["grid"].update(grid)
    return data


def _rot_zyx(phi, psi, theta):
    """R = Rz(phi) Ry(theta) Rx(psi) (README: the zyx convention), written out."""
    cz, sz, cy, sy, cx, sx = (f(a) for a in (phi, theta, psi) for f in (math.cos, math.sin))
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def _numpy_legs(radius_b, radius_p, spacing_b, spacing_p, point, rot):
    """Leg lengths of the semi-regular layout (spec/hexapod.py's table of pair centres)."""
    pairs = [((0, -1), (-60, 1)), ((0, 1), (60, -1)), ((120, -1), (60, 1))]
    pairs += [((120, 1), (180, -1)), ((240, -1), (180, 1)), ((240, 1), (300, -1))]
    out = []
    for (bc, bs), (pc, ps) in pairs:
        ab, ap = math.radians(bc) + bs * spacing_b / 2, math.radians(pc) + ps * spacing_p / 2
        b = np.array([radius_b * math.cos(ab), radius_b * math.sin(ab), 0])
        c = np.array([radius_p * math.cos(ap), radius_p * math.sin(ap), 0])
        out.append(np.linalg.norm(np.asarray(point) + rot @ c - b))
    return np.array(out)


def test_leg_actuators_match_numpy():
    problem = problem_from_dict(_shipped())
    fn = leg_actuators(problem)
    rng = np.random.default_rng(3)
    for _ in range(20):
        design = rng.uniform([0.3, 0.15, 0.15], [0.8, 1.8, 1.8])
        point = rng.uniform([-0.2, -0.2, 1.0], [0.2, 0.2, 1.3])
        euler = rng.uniform(-0.3, 0.3, 3)
        rot = _rot_zyx(*euler)
        q = np.asarray(fn(design, point, rot.ravel(order="F"))).ravel()
        np.testing.assert_allclose(q, _numpy_legs(1.0, design[0], design[1], design[2], point, rot), rtol=1e-13)


def test_unreachable_workspace_is_refused_with_the_numbers():
    data = _shipped(z=[1.9, 2.2, 4])  # 0.6 m above the shipped workspace: beyond every stroke (max 1.9)
    with pytest.raises(ProblemError) as err:
        check_reachable(problem_from_dict(data))
    assert err.value.path == "constraints.stroke"
    # q1's largest need at the start: the NumPy legs over the grid's poses
    grid = [
        (x, y, z)
        for z in np.linspace(1.9, 2.2, 4)
        for y in np.linspace(-0.2, 0.2, 5)
        for x in np.linspace(-0.2, 0.2, 5)
    ]
    need = max(_numpy_legs(1.0, 0.6, 0.6, 0.6, p, np.eye(3))[0] for p in grid)
    low = min(_numpy_legs(1.0, 0.6, 0.6, 0.6, p, np.eye(3))[0] for p in grid)
    assert f"q1 needs {low:.6g} .. {need:.6g} m" in err.value.message  # with the file's length unit
    assert "stroke [0.9, 1.9] m: 100 pose(s) outside" in err.value.message and "designs checked" in err.value.message


def test_cli_refuses_an_unreachable_workspace_before_compiling(tmp_path):
    path = tmp_path / "high.yaml"
    path.write_text(yaml.safe_dump(_shipped(z=[1.9, 2.2, 4])))
    run = subprocess.run(
        [sys.executable, "-m", "casadi_pm.cli.optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
        env={"CASADI_PM_CACHE": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin"},
    )
    assert run.returncode == 2, run.stderr
    assert "constraints.stroke" in run.stderr and "no design reaches the workspace" in run.stderr
    assert not (tmp_path / "cache").exists()  # refused before any kinematics was compiled
    assert not (tmp_path / "out" / "result.json").exists()


def test_start_outside_its_strokes_is_said_before_the_solve(capsys):
    data = _shipped(x=[-0.2, 0.2, 2], y=[-0.2, 0.2, 2], z=[1.0, 1.3, 2])
    data["constraints"]["stroke"] = [[0.9, 1.42]] * 6
    problem = problem_from_dict(data)
    report = check_reachable(problem)
    assert not report.ok and report.feasible_design is not None
    analyzer = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    poses = analyzer.analyze_design(p)
    api._notice_start_violations(problem, analyzer, poses)  # what optimize() says before the solve
    err = capsys.readouterr().err
    # the same violations report.md lists for the start, counted in the notice
    listed = build.analysis_result(problem, analyzer, poses, p).diagnostics.initial_violations
    assert listed and f"the start design violates {len(listed)} constraint(s) before the solve" in err
    assert all(v.kind == "stroke" for v in listed) and listed[0].message in err
    # the feasible design the check names does keep every leg in its stroke (independent NumPy check)
    d = report.feasible_design
    assert "a design within the design bounds keeps every leg in its stroke" in report.lines()[0]
    for pose in problem.poses:
        q = _numpy_legs(1.0, d["platform_radius"], d["base_spacing"], d["platform_spacing"], pose.point, np.eye(3))
        assert np.all((q >= 0.9 - 1e-9) & (q <= 1.42 + 1e-9))
    # and the start does not: the NumPy legs of the file's design leave the stroke
    q0 = [_numpy_legs(1.0, 0.6, 0.6, 0.6, pose.point, np.eye(3)) for pose in problem.poses]
    assert max(map(max, q0)) > 1.42


def test_feasibility_phase_finds_what_the_samples_miss(monkeypatch):
    """Only the infeasible start sampled: the phase (min of the largest stroke excess over the
    box) still finds a design that keeps every leg in its stroke (checked in NumPy), so the
    problem is not refused (a designer's box where 1.4 % of the designs reach was refused)."""
    from casadi_pm.design import reachability

    data = _shipped(x=[-0.2, 0.2, 2], y=[-0.2, 0.2, 2], z=[1.0, 1.3, 2])
    data["constraints"]["stroke"] = [[0.9, 1.42]] * 6
    problem = problem_from_dict(data)
    monkeypatch.setattr(reachability, "candidate_designs", lambda problem, n: np.array([problem.design_initial]))
    report = check_reachable(problem)
    assert not report.ok and report.feasible_design is not None
    d = report.feasible_design
    for pose in problem.poses:
        q = _numpy_legs(1.0, d["platform_radius"], d["base_spacing"], d["platform_spacing"], pose.point, np.eye(3))
        assert np.all((q >= 0.9 - 1e-9) & (q <= 1.42 + 1e-9))


def test_the_stroke_feasible_design_is_checked_against_the_other_constraints():
    """The issue-22 trial: the design suggested before the solve keeps every leg in its stroke
    but collides the legs; the notice says so, with the count of clearance violations taken
    from the NumPy segment gaps of an analysis of that design."""
    from casadi_pm.results.start_check import suggested_design_line

    problem = api.load_problem("tests/problems/mirror_box.yaml")
    report = check_reachable(problem)
    assert not report.ok and report.feasible_design is not None
    analyzer = Analyzer(problem, codegen=False)
    line = suggested_design_line(problem, analyzer, report.feasible_design)
    result = api.analyze(problem, design=report.feasible_design, plots=False)
    lc = result.constraints.leg_clearance
    below = sum(g < lc.clearance - 1e-9 for gaps in lc.initial.gaps for g in gaps if g is not None)
    assert below > 0  # the trial's 195
    assert (
        line == f"checked at the same poses against every constraint: it meets stroke, joint cones; "
        f"**violates** leg clearance ({below} violation(s))"
    ), line
    (text,) = report.lines(line)
    assert "found for the strokes only; checked at the same poses" in text
    assert "the start puts 6 legs (actuators q1, q2, q3, q4, q5, q6) outside their strokes at some pose" in text
    assert "not checked against the other constraints" in report.lines()[0]
