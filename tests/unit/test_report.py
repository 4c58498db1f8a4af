"""report.md and the diagnostics behind it: variables on their bounds, constraints the
initial design violates (stroke, the paper's interference rule), a result worse than the
start, what IPOPT's last iterate violates when it fails, the worst pose's orientation,
and an interference table that tells "the rule does not apply" from a small distance."""

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import report
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict
from support import solve

LAYOUT = {
    "kind": "semi_regular",
    "base_radius": 1.0,
    "platform_radius": "r",
    "base_spacing": 0.3,
    "platform_spacing": 0.3,
}


def hexapod(name, poses, constraints, max_iter=50):
    return problem_from_dict(
        {
            "name": name,
            "model": "hexapod",
            "design": {"r": {"initial": 0.5, "lower": 0.3, "upper": 0.8}},
            "hexapod": {"layout": LAYOUT},
            "platform": {"euler": "zyx"},
            "poses": poses,
            "constraints": constraints,
            "solver": {"max_iter": max_iter},
        }
    )


TWO_POSES = [{"point": [0, 0, 1.0]}, {"point": [0.1, 0, 1.3]}]


def _warnings(text):
    return text.split("## Warnings and diagnostics", 1)[1].split("\n| design variable", 1)[0]


def zyx_euler_deg(rot):
    """(phi, psi, theta) of R = Rz(phi) Ry(theta) Rx(psi), from the rotation matrix alone."""
    rot = np.asarray(rot)
    return tuple(
        math.degrees(a)
        for a in (math.atan2(rot[1, 0], rot[0, 0]), math.atan2(rot[2, 1], rot[2, 2]), -math.asin(rot[2, 0]))
    )


def test_variables_that_end_on_their_bounds_are_named(paper_run, paper_problem):
    _, r, _ = paper_run
    on = [
        (d.name, side)
        for d in paper_problem.design
        for side, b in (("lower", d.lower), ("upper", d.upper))
        if abs(r.design.final[d.name] - b) <= 1e-9 * max(1, abs(b))
    ]
    assert on == [("alpha_16", "upper"), ("alpha_1_12", "upper")]  # the paper's optimum sits on two bounds
    assert [(h.name, h.bound) for h in r.diagnostics.on_bounds["final"]] == on
    assert r.to_dict()["diagnostics"]["on_bounds"]["final"][0]["name"] == "alpha_16"
    text = report.render(r)
    warn = _warnings(text)
    # the paper's DH angles alpha_* are radians (DH alpha fields), a_1_12 a DH a: a length in m
    assert r.design.units == {"a_1_12": "m", "alpha_16": "rad", "alpha_1_12": "rad"}
    for name, side in on:
        assert f"{name} = {r.design.final[name]:.6g} rad (on its {side} bound" in warn
        assert re.search(rf"\| {name} \|.*\| final on {side} bound \|", text)
    assert not re.search(r"\ba_1_12 =", warn)
    # the worst pose's orientation, in degrees, recomputed from its rotation matrix
    m = r.poses[0].final.selected
    phi, psi, theta = zyx_euler_deg(m.orientation)
    assert f"final design: pose 1 at P = ({m.platform_point[0]:.4g}, " in text
    assert f"Euler zyx (phi, psi, theta) = ({phi:.4g}, {psi:.4g}, {theta:.4g}) deg" in text
    # the time says what it covers (the trial's "15.67 s end to end" was of a 24.2 s command)
    assert "end to end" not in text
    assert (
        f"{r.solver.total_wall_s:.2f} s from building the kinematics to the final design's analysis; reading the "
        "file, the checks before it and writing these files and figures are not counted" in text
    )


def test_analysis_report_warns_about_a_leg_outside_its_stroke(paper_problem, paper_analyzer, paper_initial):
    p, poses = paper_initial
    q = paper_problem.poses[0].q  # (2.2, -2.3, ...): q1 = 2.2 exceeds an upper stroke of 2.0
    stroke = ((-3.0, 2.0),) + ((-3.0, 3.0),) * 5
    problem = replace(paper_problem, constraints=replace(paper_problem.constraints, stroke=stroke))
    r = build.analysis_result(problem, paper_analyzer, poses, p)
    first = paper_problem.actuators[0]
    (v,) = r.diagnostics.initial_violations
    assert (v.kind, v.pose, v.what, v.value, v.limit) == ("stroke", 1, first, q[0], 2.0)
    text = report.render(r, ["designs.png", "view.html"])
    assert text.startswith("# paper_example: analysis report")
    assert "**1 leg value(s) outside the stroke** (1 leg(s) at 1 pose(s)" in text and "warning:" not in text
    assert f"pose 1: actuator {first} = {q[0]:.6g} > 2 (upper stroke limit)" in _warnings(text)
    assert "![designs.png](designs.png)" in text and "[view.html](view.html)" in text
    # the paper's initial design violates nothing with its own constraints
    clean = build.analysis_result(paper_problem, paper_analyzer, poses, p)
    assert clean.diagnostics.initial_violations == [] and "- None:" in report.render(clean)


def test_interference_rule_that_never_applies_is_not_shown_as_a_distance(paper_run):
    from casadi_pm.design.interference import paper_rule

    _, r, _ = paper_run
    m = r.poses[0].initial.selected
    base, plat = np.asarray(m.joint_centres.base), np.asarray(m.joint_centres.platform)
    applies = [paper_rule(base[a], plat[a], base[(a + 1) % 6], plat[(a + 1) % 6])[1] for a in range(6)]
    assert not any(applies)  # at the paper's pose the common normals all fall outside the legs
    table = report.render(r).split("Interference, initial design", 1)[1].split("\n\n", 2)[1]
    rows = [line for line in table.splitlines() if re.match(r"\| \d-\d ", line)]
    assert len(rows) == 6
    for line in rows:
        assert "| 0 of 1 | - | - (rule never applies) |" in line and "outside the legs" in line
        assert "yes" not in line


def _closest(b1, c1, b2, c2):
    """(distance, both feet between the joint centres) of two segments' lines, by the normal equations."""
    d1, d2, w = c1 - b1, c2 - b2, b1 - b2
    a, b, c, d, e = d1 @ d1, d1 @ d2, d2 @ d2, d1 @ w, d2 @ w
    s, u = (b * e - c * d) / (a * c - b * b), (a * e - b * d) / (a * c - b * b)
    return float(np.linalg.norm(b1 + s * d1 - b2 - u * d2)), bool(0 <= s <= 1 and 0 <= u <= 1)


def test_initial_interference_is_reported_where_the_rule_applies():
    poses = [{"point": [0, 0, 1.1]}, {"point": [0.05, 0, 1.1], "euler": [1.2, 0, 0]}]
    d_min = 0.288
    problem = hexapod("crossing", poses, {"interference": {"d_min": d_min}})
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    r = build.analysis_result(problem, an, an.analyze_design(p), p)
    expected, there = [], {}
    for k, pose in enumerate(r.poses):
        jc = pose.initial.selected.joint_centres
        base, plat = np.asarray(jc.base), np.asarray(jc.platform)
        for a in range(6):
            b = (a + 1) % 6
            dist, inside = _closest(base[a], plat[a], base[b], plat[b])
            if inside:
                there.setdefault((a + 1, b + 1), []).append(dist)
                if dist < d_min:
                    expected.append((k + 1, f"{a + 1}-{b + 1}", dist))
    assert len(expected) >= 1 and len(there) >= 2  # some pairs apply and pass, some violate
    got = [(v.pose, v.what, v.value) for v in r.diagnostics.initial_violations if v.kind == "interference"]
    assert [(k, w) for k, w, _ in got] == [(k, w) for k, w, _ in expected]
    assert np.allclose([d for *_, d in got], [d for *_, d in expected], atol=1e-12)
    text = report.render(r)
    assert "The initial design violates constraints** (interference)" in text
    for (a, b), dists in there.items():
        ok = "yes" if min(dists) >= d_min else "**NO**"
        assert re.search(rf"\| {a}-{b} \| 1 of 2 \| {min(dists):.6f} \(pose 2\) \| {re.escape(ok)}", text)


def test_result_worse_than_an_infeasible_start_is_said():
    """The start violates the stroke; the feasible optimum is worse than the (infeasible) start."""
    problem = hexapod("worse", TWO_POSES, {"stroke": [[1.25, 1.55]] * 6})
    r, _ = solve(problem, Analyzer(problem, codegen=False))
    assert r.converged and r.objective.final > r.objective.initial
    assert r.diagnostics.worse_than_start is True
    legs = [
        np.linalg.norm(
            np.asarray(r.poses[0].initial.selected.joint_centres.platform)[i]
            - np.asarray(r.poses[0].initial.selected.joint_centres.base)[i]
        )
        for i in range(6)
    ]
    assert all(v.kind == "stroke" and v.pose == 1 for v in r.diagnostics.initial_violations)
    assert [v.value for v in r.diagnostics.initial_violations] == pytest.approx(legs, abs=1e-12)
    text = report.render(r)
    assert f"The result is worse than the start**: objective {r.objective.initial:.6g} -> " in text
    assert f"pose 1: actuator q1 = {legs[0]:.6g} < 1.25 (lower stroke limit)" in text


def test_failed_solve_names_what_the_last_iterate_violates():
    problem = hexapod("short_stroke", TWO_POSES, {"stroke": [[1.2, 1.5]] * 6})
    r, outcome = solve(problem, Analyzer(problem, codegen=False))
    sol = outcome.solution
    assert not r.solver.success
    # independent: the hexapod's unknowns are the platform pose, so theta[:3] is P (P = platform origin)
    off = [
        float(np.max(np.abs(np.asarray(th)[:3] - np.asarray(pose.point))))
        for th, pose in zip(sol.thetas, problem.poses)
    ]
    pose_v = [v for v in r.diagnostics.last_iterate_violations if v.kind == "pose"]
    assert [v.pose for v in pose_v] == [k + 1 for k, o in enumerate(off) if o > 1e-8]
    assert [v.value for v in pose_v] == pytest.approx([o for o in off if o > 1e-8], rel=1e-9)
    at_top = [
        (k + 1, f"q{i + 1}") for k, q in enumerate(sol.qs) for i, v in enumerate(np.ravel(q)) if abs(v - 1.5) < 1e-6
    ]
    assert at_top and [(v.pose, v.what) for v in r.diagnostics.last_iterate_at_limits] == at_top
    text = report.render(r)
    assert "**IPOPT did not converge** (status " in text
    assert f"{off[1]:.3g} {problem.units.length} off its target" in text  # with the file's length unit
    assert f"pose {at_top[0][0]}: actuator {at_top[0][1]} = 1.5 on its upper stroke limit 1.5" in text


def test_the_active_line_says_which_strokes_the_start_leaves(monkeypatch):
    """The trial's optics hexapod: "strokes none" stood beside 4 listed stroke violations.
    The legs the start puts outside their strokes are named there, with their pose counts
    (counted here from the violation records, which the NumPy checks of results/diagnostics.py make)."""
    from pathlib import Path

    import yaml

    from casadi_pm.api import analyze, load_problem

    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = yaml.safe_load((Path(__file__).resolve().parents[2] / "problems" / "hexapod_workspace.yaml").read_text())
    data["constraints"]["stroke"] = [[1.1, 1.9]] * 6
    result = analyze(load_problem(data), plots=False)
    line = next(t for t in report.render(result).splitlines() if t.startswith("Active at the initial design"))
    outside = {}
    for v in result.diagnostics.initial_violations:
        if v.kind == "stroke":
            outside.setdefault(v.what, set()).add(v.pose)
    assert outside
    for name, poses in outside.items():
        assert f"{name} ({len(poses)} pose(s))" in line
    assert "beyond their stroke" in line
