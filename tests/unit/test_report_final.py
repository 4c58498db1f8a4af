"""report.md and the CLI summary of a design in mm and degrees: every design value with the
unit its file writes it in, the constraints active at the final design (strokes included),
the final actuator values of each pose beside the initial ones, the interference section
only when the file sets it, and one "warning:" prefix per line."""

import io
import math
import re

import numpy as np
import pytest

from casadi_pm.cli.report import print_analysis, print_optimization, print_warnings
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import report
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict
from support import solve

STROKE = (1250.0, 1550.0)  # mm: the start's legs (1.1 .. 1.6 m in test_report's metre twin) violate it


def mm_deg_hexapod(constraints, design=None, layout=None):
    """test_report.py's two-pose hexapod written in mm, its spacings in degrees (one a design
    variable), plus a base radius read through sin (radians) and an exponent (a pure number)."""
    lay = {
        "kind": "semi_regular",
        "base_radius": 1000.0,
        "platform_radius": "r",
        "base_spacing": "s",
        "platform_spacing": math.degrees(0.3),
    }
    return problem_from_dict(
        {
            "name": "mm_deg",
            "model": "hexapod",
            "units": {"length": "mm", "angle": "deg"},
            "design": design
            or {
                "r": {"initial": 500, "lower": 300, "upper": 800},
                "s": {"initial": math.degrees(0.3), "lower": 10, "upper": 25},
            },
            "hexapod": {"layout": {**lay, **(layout or {})}},
            "platform": {"euler": "zyx"},
            "poses": [{"point": [0, 0, 1000]}, {"point": [100, 0, 1300], "euler": [5, 0, 0]}],
            "constraints": constraints,
            "solver": {"max_iter": 80},
        }
    )


@pytest.fixture(scope="module")
def stroke_run():
    problem = mm_deg_hexapod({"stroke": [list(STROKE)] * 6})
    result, _ = solve(problem, Analyzer(problem, codegen=False))
    return problem, result


def _legs(mode):
    jc = mode.joint_centres
    return np.linalg.norm(np.asarray(jc.platform) - np.asarray(jc.base), axis=1)


def test_design_values_carry_the_unit_their_file_writes_them_in():
    design = {
        "r": {"initial": 500, "lower": 300, "upper": 800},
        "s": {"initial": 17, "lower": 10, "upper": 25},
        "a": {"initial": 0.2, "lower": 0, "upper": 1},  # radians: read inside sin
        "k": {"initial": 0.5, "lower": 0, "upper": 1},  # a pure number: an exponent
    }
    problem = mm_deg_hexapod({}, design, {"base_radius": "1000 + 20*sin(a) + 2**k"})
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    r = build.analysis_result(problem, an, an.analyze_design(p), p)
    assert r.design.units == {"r": "mm", "s": "deg", "a": "rad", "k": ""}
    assert r.to_dict()["design"]["units"] == r.design.units and r.actuator_units == "mm"
    text = report.render(r)
    for name, unit in (("r", "mm"), ("s", "deg"), ("a", "rad"), ("k", "-")):
        lo, ini, hi = (f"{design[name][key]:g}" for key in ("lower", "initial", "upper"))
        assert f"| {name} | {unit} | {lo} | {ini} | {hi} |" in text
    assert "| design variable | unit | lower | initial | upper | note |" in text
    out = io.StringIO()
    print_analysis(r, out)
    assert "design: r = 500 mm, s = 17 deg, a = 0.2 rad, k = 0.5\n" in out.getvalue()
    # the spacing in degrees is the one the joint centres were built from: 17 deg between a pair
    base = np.asarray(r.poses[0].initial.selected.joint_centres.base)
    gap = math.degrees(abs(math.atan2(base[1, 1], base[1, 0]) - math.atan2(base[0, 1], base[0, 0])))
    assert min(gap, 360 - gap) == pytest.approx(17, abs=1e-9)


def test_active_strokes_and_final_actuators_are_reported(stroke_run):
    problem, r = stroke_run
    assert r.converged
    text = report.render(r)
    # independent path: the final legs from the joint centres; active = on a stroke limit
    active = {}
    for k, pose in enumerate(r.poses):
        legs = _legs(pose.final.selected)
        for i, v in enumerate(legs):
            for b in STROKE:
                if abs(v - b) <= 1e-6 * b:
                    active.setdefault((f"q{i + 1}", b), []).append(k + 1)
    assert active  # the start violates the stroke: the optimum sits on it
    (line,) = [s for s in text.splitlines() if s.startswith("Active at the final design:")]
    strokes = line.split("strokes ", 1)[1].split(";", 1)[0]
    for (q, b), poses in active.items():
        assert f"{q} at {b:g} mm ({len(poses)} pose(s), first pose {poses[0]})" in strokes
    assert strokes.count(" at ") == len(active)
    assert "design bounds " in line
    # the start's legs are all inside (1.1 .. 1.6 m at the start, outside 1.25 .. 1.55): none active there
    (start,) = [s for s in text.splitlines() if s.startswith("Active at the initial design:")]
    initial_legs = np.concatenate([_legs(p.initial.selected) for p in r.poses])
    on = sum(min(abs(v - b) for b in STROKE) <= 1e-6 * 1550 for v in initial_legs)
    assert ("strokes none" in start) == (on == 0)
    # Pose lines: the final legs, with the initial ones (which the pose's q holds) beside them
    for k, pose in enumerate(r.poses):
        final, initial = _legs(pose.final.selected), _legs(pose.initial.selected)
        np.testing.assert_allclose(pose.q, initial, rtol=1e-12)
        assert np.max(np.abs(final - initial)) > 1.0  # the design moved the legs by more than 1 mm
        q_final = ", ".join(f"{v:.6g}" for v in final)
        q_initial = ", ".join(f"{v:.6g}" for v in initial)
        assert f"Pose {k + 1}: q final = ({q_final}) mm (initial ({q_initial}));" in text
    assert f"Stroke limits: {', '.join(['[1250, 1550]'] * 6)} (mm)." in text
    # every length of the other tables and lines says its unit
    assert "| design | X [mm] | Y [mm] | Z [mm] |" in text
    w = r.objective.worst_pose["final"]
    assert f"final design: pose {w.pose} at P = {report.vector_text(w.point)} mm, Euler" in text


def test_cli_summary_lines_carry_units(stroke_run):
    _, r = stroke_run
    out = io.StringIO()
    print_optimization(r, out)
    lines = out.getvalue().splitlines()
    for name, unit in (("r", "mm"), ("s", "deg")):
        want = f"  {name}: {r.design.initial[name]:.7g} -> {r.design.final[name]:.7g} {unit}"
        assert want in lines
    for line in lines:
        assert not re.search(r"warning:.*warning:", line), line


def test_interference_not_set_is_one_line_and_set_gives_its_tables(stroke_run):
    _, r = stroke_run
    text = report.render(r)
    assert "Interference (constraints.interference): not set." in text
    assert "Interference, initial design" not in text and "| pair | poses where the rule applies" not in text
    problem = mm_deg_hexapod({"interference": {"d_min": 50}})
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    text = report.render(build.analysis_result(problem, an, an.analyze_design(p), p))
    assert "Interference, initial design (d_min = 50 mm;" in text and "not set" not in text
    assert "| smallest distance there [mm] |" in text
    assert re.search(r"Active at the initial design: design bounds none; interference [^;]*\.", text)


def test_one_warning_prefix_for_a_stroke_the_start_violates(stroke_run):
    _, r = stroke_run
    assert any(v.kind == "stroke" for v in r.diagnostics.initial_violations)
    out = io.StringIO()
    print_warnings(r, out)
    (line,) = [s for s in out.getvalue().splitlines() if "outside the stroke" in s]
    assert line.startswith("warning: The initial design violates constraints (stroke); ")
    assert line.count("warning:") == 1
    assert "**warning" not in report.render(r)
