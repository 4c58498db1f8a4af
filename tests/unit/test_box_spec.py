"""``workspace.box`` and ``workspace.box_search`` of a problem file (spec/workspace.py):
ranges in the file's units, the starting pose set, and refusals with their key paths."""

import math
from pathlib import Path

import pytest
import yaml

from casadi_pm.api import load_problem
from casadi_pm.errors import ProblemError

ROOT = Path(__file__).resolve().parents[2]
WORKSPACE = ROOT / "problems" / "hexapod_workspace.yaml"


def with_workspace(workspace, **extra):
    data = yaml.safe_load(WORKSPACE.read_text())
    data["workspace"] = workspace
    data.update(extra)
    return data


def test_box_in_degrees_and_its_start_poses():
    box = {"x": [-0.1, 0.1], "y": [-0.1, 0.1], "z": [1.0, 1.2], "phi": [-10, 10]}
    problem = load_problem(with_workspace({"box": box}, units={"angle": "deg"}))
    b = problem.workspace_box
    assert b.lo == pytest.approx((-0.1, -0.1, 1.0, -math.radians(10), 0, 0))
    assert b.hi == pytest.approx((0.1, 0.1, 1.2, math.radians(10), 0, 0))
    assert (b.samples, b.rtol, b.max_rounds) == (1024, 1e-3, 12)
    # the centre and the 2^4 corners of the four non-degenerate axes
    assert problem.n_poses == 17
    assert problem.poses[0].point == pytest.approx((0, 0, 1.1))
    corners = {(p.point, p.euler) for p in problem.poses[1:]}
    assert len(corners) == 16
    assert all(abs(p.euler[0]) == pytest.approx(math.radians(10)) and p.euler[1:] == (0, 0) for p in problem.poses[1:])


def test_box_search_options():
    node = {"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2]}, "box_search": {"samples": 256, "rtol": 1e-4}}
    b = load_problem(with_workspace(node)).workspace_box
    assert (b.samples, b.rtol) == (256, 1e-4)


@pytest.mark.parametrize(
    "workspace, path, words",
    [
        ({"box": {"x": [0.1, -0.1], "y": [0, 0], "z": [1, 1.2]}}, "workspace.box.x", "above"),
        ({"box": {"x": [0, 0], "z": [1, 1.2]}}, "workspace.box.y", "required"),
        ({"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2], "phi": [-20, 20]}}, "workspace.box.phi[0]", "degrees"),
        (
            {"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2]}, "grid": {"x": [0, 0, 1]}},
            "workspace",
            "exactly one",
        ),
        (
            {"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2]}, "box_search": {"samples": 10**6}},
            "workspace.box_search.samples",
            "samples per round",
        ),
        ({"grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [1, 1, 1]}, "box_search": {}}, "workspace.box_search", "box"),
        ({"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2]}, "euler": [0, 0, 0]}, "workspace", "phi, psi, theta"),
    ],
)
def test_box_refusals_name_the_key(workspace, path, words):
    with pytest.raises(ProblemError) as err:
        load_problem(with_workspace(workspace))
    assert err.value.path == path
    assert words in str(err.value)


def test_certificate_budget_options():
    node = {"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2]}, "box_search": {"certify_seconds": 0}}
    b = load_problem(with_workspace(node)).workspace_box
    assert (b.certify_seconds, b.certify_boxes) == (0, 200_000)
    node["box_search"] = {"certify_boxes": 10**9}
    with pytest.raises(ProblemError) as err:
        load_problem(with_workspace(node))
    assert err.value.path == "workspace.box_search.certify_boxes"
    node["box_search"] = {"certify_seconds": -1}
    with pytest.raises(ProblemError) as err:
        load_problem(with_workspace(node))
    assert err.value.path == "workspace.box_search.certify_seconds"


def test_trial_findings_on_box_input():
    """The new-user trial: lo > hi said in the degrees written; a point box is one pose; a
    robust objective over a box is refused when the file is read."""
    node = {"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2], "psi": [6, -6]}}
    with pytest.raises(ProblemError) as err:
        load_problem(with_workspace(node, units={"angle": "deg"}))
    assert str(err.value).endswith("lo 6 is above hi -6")
    point = load_problem(with_workspace({"box": {"x": [0, 0], "y": [0, 0], "z": [1.1, 1.1]}}))
    assert point.n_poses == 1
    data = with_workspace({"box": {"x": [0, 0], "y": [0, 0], "z": [1, 1.2]}})
    data["objective"] = {"kind": "robust"}
    data["tolerances"] = {"classes": {"joint_centres": 2.0e-5}}
    with pytest.raises(ProblemError) as err:
        load_problem(data)
    assert err.value.path == "objective.kind" and "box workspace" in str(err.value)


@pytest.mark.parametrize(
    "workspace, key",
    [
        ({"box": {"x": [-0.1, 0.1], "y": [0, 0], "z": [1, 1.1], "phi": ["-pi/18", "pi/18"]}}, "workspace.box.phi[0]"),
        ({"grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [1, 1, 1]}, "euler": [0, "pi/36", 0]}, "workspace.euler[1]"),
    ],
)
def test_pi_in_a_degree_file_is_refused_where_it_is_written(workspace, key):
    with pytest.raises(ProblemError) as err:
        load_problem(with_workspace(workspace, units={"angle": "deg"}))
    assert err.value.path == key and "uses pi" in str(err.value) and "degrees" in str(err.value)
    # the same file in radians reads it as written
    problem = load_problem(with_workspace(workspace))
    assert max(abs(e) for p in problem.poses for e in p.euler) == pytest.approx(
        math.pi / 18 if "box" in workspace else math.pi / 36
    )


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d["hexapod"]["layout"].update(base_spacing="pi/9"), "hexapod.layout.base_spacing"),
        (lambda d: d["design"].setdefault("gap", {"initial": "pi/9"}), "design.gap.initial"),
        (
            lambda d: d["constraints"].update(joint_cones={"base": {"max_angle_deg": "7*pi/36", "axis": "normal"}}),
            "constraints.joint_cones.base.max_angle_deg",
        ),
    ],
    ids=["layout", "design", "cone"],
)
def test_pi_in_degree_layouts_designs_and_cones_is_refused(edit, key):
    data = yaml.safe_load((ROOT / "problems" / "hexapod_region.yaml").read_text())
    edit(data)
    with pytest.raises(ProblemError) as err:
        load_problem(data)
    assert err.value.path == key and "uses pi" in str(err.value)


def test_a_box_angle_beyond_a_full_turn_is_refused():
    box = {"x": [-0.1, 0.1], "y": [0, 0], "z": [1, 1.1], "theta": [-500, 500]}
    with pytest.raises(ProblemError) as err:
        load_problem(with_workspace({"box": box}, units={"angle": "deg"}))
    assert err.value.path == "workspace.box.theta[0]" and "full turn" in str(err.value)
