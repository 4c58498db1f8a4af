"""``units:`` (spec/units.py): degrees are converted where the file says so and give the same
poses and joint centres as the radian file; a radian file with degree-looking Euler angles is
refused before any numerics; the length unit labels report.md and result.json."""

import math
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import report
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict
from support import semi_regular_hexapod

DEG_ORIENTATIONS = [[10, 0, 0], [0, -5, 7.5], [0, 0, 0]]


def _workspace(orientations, **extra):
    return semi_regular_hexapod(
        workspace={"grid": {"x": [-0.1, 0.1, 2], "y": [0, 0, 1], "z": [1.1, 1.1, 1]}, "orientations": orientations},
        **extra,
    )


def test_degree_orientations_are_the_radian_ones():
    rad = problem_from_dict(_workspace([[math.radians(a) for a in e] for e in DEG_ORIENTATIONS]))
    deg = problem_from_dict(_workspace(DEG_ORIENTATIONS, units={"angle": "deg"}))
    assert len(rad.poses) == len(deg.poses) == 6
    for a, b in zip(rad.poses, deg.poses):
        assert a.point == b.point
        np.testing.assert_allclose(a.euler, b.euler, rtol=0, atol=1e-15)


def test_degree_layout_spacing_gives_the_radian_joint_centres():
    """base_spacing 0.3 rad written as 17.188... deg, and a platform spacing expression in deg."""
    rad = semi_regular_hexapod(poses=[{"point": [0, 0, 1.1], "euler": [0.1, 0, 0]}])
    deg = semi_regular_hexapod(poses=[{"point": [0, 0, 1.1], "euler": [math.degrees(0.1), 0, 0]}])
    deg["units"] = {"angle": "deg", "length": "m"}
    deg["hexapod"]["layout"]["base_spacing"] = math.degrees(0.3)
    deg["hexapod"]["layout"]["platform_spacing"] = "0.3*180/pi"
    results = []
    for data in (rad, deg):
        problem = problem_from_dict(data)
        an = Analyzer(problem, codegen=False)
        p = np.asarray(problem.design_initial)
        results.append(build.analysis_result(problem, an, an.analyze_design(p), p))
    a, b = (r.poses[0].initial.selected for r in results)
    np.testing.assert_allclose(a.joint_centres.base, b.joint_centres.base, atol=1e-14)
    np.testing.assert_allclose(a.joint_centres.platform, b.joint_centres.platform, atol=1e-14)
    np.testing.assert_allclose(results[0].poses[0].q, results[1].poses[0].q, atol=1e-13)
    assert results[1].angle_units == "deg" and results[0].angle_units == "rad"


@pytest.mark.parametrize(
    "where, data",
    [
        ("workspace.orientations[0][0]", _workspace(DEG_ORIENTATIONS)),
        (
            "poses[1].euler[2]",
            semi_regular_hexapod(poses=[{"point": [0, 0, 1]}, {"point": [0, 0, 1], "euler": [0, 0, 9]}]),
        ),
        (
            "workspace.trajectory.euler[1][1]",
            semi_regular_hexapod(
                workspace={
                    "trajectory": {"points": [[0, 0, 1], [0, 0, 1.2]], "euler": [[0, 0, 0], [0, 15, 0]], "samples": 3}
                }
            ),
        ),
    ],
)
def test_degree_looking_angles_in_a_radian_file_are_refused(where, data):
    with pytest.raises(ProblemError) as err:
        problem_from_dict(data)
    assert err.value.path == where
    assert "looks like degrees" in err.value.message and "units: {angle: deg}" in err.value.message


def test_bad_units_are_refused_with_their_key():
    with pytest.raises(ProblemError) as err:
        problem_from_dict(_workspace([[0, 0, 0]], units={"length": "furlong"}))
    assert err.value.path == "units.length" and "mm" in err.value.message
    with pytest.raises(ProblemError) as err:
        problem_from_dict(_workspace([[0, 0, 0]], units={"angle": "grad"}))
    assert err.value.path == "units.angle"
    with open("problems/paper_example.yaml") as fh:
        paper = yaml.safe_load(fh)
    paper["units"] = {"angle": "deg"}
    with pytest.raises(ProblemError) as err:
        problem_from_dict(paper)
    assert err.value.path == "units.angle" and "radians" in err.value.message


def test_length_unit_labels_report_and_result():
    problem = problem_from_dict(
        semi_regular_hexapod(poses=[{"point": [0, 0, 1.1]}], units={"length": "mm", "angle": "deg"})
    )
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    result = build.analysis_result(problem, an, an.analyze_design(p), p)
    plain = result.to_dict()
    assert plain["units"] == "mm" and plain["angle_units"] == "deg"
    assert (
        "Units: lengths in mm (units.length), angles in deg (units.angle); in result.json Euler angles, rotary "
        "actuators and revolute joints are in deg (value_units); Jacobians and the objective are per rad."
        in report.render(result)
    )
    # a hexapod: its actuators and its platform position are lengths, its three pose angles degrees
    assert plain["value_units"]["actuators"] == dict.fromkeys(problem.actuators, "mm")
    assert list(plain["value_units"]["joints"].values()) == ["mm"] * 3 + ["deg"] * 3
    theta = result.poses[0].initial.selected.joints
    written = plain["poses"][0]["initial"]["modes"][0]["joints"]
    for i, name in enumerate(problem.joints):
        assert written[name] == pytest.approx(theta[name] * (180 / np.pi if i >= 3 else 1.0), rel=1e-12, abs=1e-12)
    default = problem_from_dict(semi_regular_hexapod(poses=[{"point": [0, 0, 1.1]}], units={"length": "mm"}))
    assert default.units.describe() == "lengths in mm (units.length), angles in rad (the default)"


def test_layout_spacing_in_degrees_without_units_is_refused():
    """A spacing design variable whose bounds read as degrees (8 .. 100) in a radian file."""
    data = semi_regular_hexapod(poses=[{"point": [0, 0, 1.1]}])
    data["design"]["s"] = {"initial": 50, "lower": 8, "upper": 100}
    data["hexapod"]["layout"]["base_spacing"] = "s"
    with pytest.raises(ProblemError) as err:
        problem_from_dict(data)
    assert err.value.path == "hexapod.layout.base_spacing" and "looks like degrees" in err.value.message


def test_cli_refuses_degrees_before_any_numerics(tmp_path):
    path = tmp_path / "deg.yaml"
    path.write_text(yaml.safe_dump(_workspace(DEG_ORIENTATIONS)))
    run = subprocess.run(
        [sys.executable, "-m", "casadi_pm.cli.optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stderr
    assert "workspace.orientations[0][0]" in run.stderr and "looks like degrees" in run.stderr
    assert not (tmp_path / "out" / "result.json").exists()


def test_degree_values_below_two_pi_are_flagged_not_refused():
    """5 meant as 5 deg reads as 286 deg in a radian file: below 2 pi, so not refused, but
    said (the trial's micro-hexapod ran 71 s to Infeasible without a word about units)."""
    from casadi_pm.spec.units import SUSPECT_RADIAN_EULER, degree_like_euler

    flagged = problem_from_dict(_workspace([[5, 0, 0], [0, 0, 0]]))
    hint = degree_like_euler(flagged)
    assert "reach 5 rad (286.5 deg)" in hint and "units.angle is not set" in hint  # 5 * 180 / pi = 286.48
    quarter = problem_from_dict(_workspace([[SUSPECT_RADIAN_EULER, 0, 0]]))
    assert degree_like_euler(quarter) == ""
    declared = problem_from_dict(_workspace([[5, 0, 0]], units={"angle": "deg"}))
    assert degree_like_euler(declared) == ""


def test_a_stroke_refusal_of_degree_like_angles_names_the_angles():
    from casadi_pm.design.reachability import check_reachable

    data = _workspace([[5, 0, 0], [-5, 0, 0]], constraints={"stroke": [[1.0, 1.2]] * 6})
    with pytest.raises(ProblemError) as err:
        check_reachable(problem_from_dict(data))
    # the unit hint first, before the stroke numbers (the trial's hint came after 1,500 characters)
    assert re.match(
        r"the platform's Euler angles reach 5 rad \(286\.5 deg\).*looks like degrees.*"
        r"units: \{angle: deg\}\. No design reaches",
        err.value.message,
    ), err.value.message


def _mirror(box, angle="deg", stroke=((255, 285),) * 6):
    """A mm hexapod with a box workspace (the issue-22 trial's mirror positioner)."""
    return {
        "name": "mirror",
        "model": "hexapod",
        "units": {"length": "mm", "angle": angle},
        "design": {
            "base_radius": {"initial": 170, "lower": 140, "upper": 200},
            "platform_radius": {"initial": 110, "lower": 80, "upper": 125},
        },
        "hexapod": {
            "leg_type": "UPS",
            "layout": {
                "kind": "semi_regular",
                "base_radius": "base_radius",
                "platform_radius": "platform_radius",
                "base_spacing": 30 if angle == "deg" else 0.5236,
                "platform_spacing": 30 if angle == "deg" else 0.5236,
            },
        },
        "platform": {"point": [0, 0, 0], "euler": "zyx"},
        "poses": [],
        "workspace": {"box": {"x": [-5, 5], "y": [-5, 5], "z": [245, 255], **box}},
        "constraints": {"stroke": [list(s) for s in stroke]},
    }


def test_box_angles_looking_like_degrees_in_a_radian_file_are_said_first():
    """+-3 rad box angles (meant as degrees) in a radian file: said by the analysis too (the
    trial's --analyze-only gave no hint) and first in the stroke refusal."""
    from casadi_pm.design.reachability import check_reachable
    from casadi_pm.spec.units import angle_unit_hints

    problem = problem_from_dict(_mirror({"phi": [-3, 3], "psi": [-2, 2], "theta": [-2, 2]}, angle="rad"))
    (hint,) = angle_unit_hints(problem)
    assert hint.startswith("workspace.box phi, psi, theta reach 3 rad (171.9 deg)") and "looks like degrees" in hint
    with pytest.raises(ProblemError) as err:
        check_reachable(problem)
    assert err.value.message.startswith(hint + ". No design reaches the workspace"), err.value.message


def test_box_angles_looking_like_radians_in_a_degree_file_are_warned_not_refused(tmp_path):
    from casadi_pm.spec.units import SUSPECT_DEGREE_EULER, angle_unit_hints

    small = problem_from_dict(_mirror({"phi": [-0.0524, 0.0524], "psi": [-0.035, 0.035]}))
    (hint,) = angle_unit_hints(small)
    assert "reach only 0.0524 deg" in hint and "looks like radians (0.0524 rad = 3.002 deg)" in hint  # 0.0524*180/pi
    assert angle_unit_hints(problem_from_dict(_mirror({"phi": [-3, 3]}))) == []
    edge = SUSPECT_DEGREE_EULER * 1.01
    assert angle_unit_hints(problem_from_dict(_mirror({"phi": [-edge, edge]}))) == []
    assert angle_unit_hints(problem_from_dict(_mirror({}))) == []  # no orientation at all: nothing to say
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(_mirror({"phi": [-0.0524, 0.0524]}) | {"accuracy": {"actuator_resolution": 5e-4}}))
    data = dict(yaml.safe_load(path.read_text()))
    data["workspace"]["box_search"] = {"certify_seconds": 0, "samples": 16}
    path.write_text(yaml.safe_dump(data))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "casadi_pm.cli.optimize",
            str(path),
            "--analyze-only",
            "--quiet",
            "--no-plots",
            "-o",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert "looks like radians" in run.stderr
    report = (tmp_path / "o" / "report.md").read_text()
    assert "**Before the analysis**: workspace.box phi, psi, theta reach only 0.0524 deg" in report
