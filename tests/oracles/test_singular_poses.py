"""A singular pose in a workspace does not stop the analysis: it is recorded and named by
its platform pose (point and Euler angles, not q), the other poses are analysed as if it
were not there; optimising from such a design is refused (exit 3) naming the pose.

The singular pose is the known one of the semi-regular 6-6 platform: turned 90 deg about
the vertical axis, at any height (E. F. Fichter, "A Stewart platform-based manipulator:
general theory and practical construction", Int. J. Robotics Research 5(2):157-182, 1986,
section on singular positions; re-derived here by the rank of the legs' Plucker lines)."""

import json
import math
import re

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.cli.optimize import main
from casadi_pm.errors import SingularPoseError
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import view3d
from casadi_pm.results import build
from casadi_pm.results.types import PoseDesign, SingularPose
from casadi_pm.spec import problem_from_dict
from support import semi_regular_hexapod

SINGULAR = {"point": [0, 0, 1.2], "euler": [math.pi / 2, 0, 0]}
REGULAR = [{"point": [0, 0, 1.2]}, {"point": [0.1, -0.05, 1.1], "euler": [0.2, 0, 0.05]}, {"point": [0, 0.1, 1.3]}]


def data(poses):
    return semi_regular_hexapod(name="fichter", poses=poses, accuracy={"actuator_resolution": 1e-5})


WITH_SINGULAR = REGULAR[:2] + [SINGULAR] + REGULAR[2:]  # the singular pose is pose 3 of 4


@pytest.fixture(scope="module")
def analysed():
    problem = problem_from_dict(data(WITH_SINGULAR))
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    return problem, an, build.analysis_result(problem, an, an.analyze_design(p, singular="record"), p)


def test_singular_pose_is_recorded_by_its_platform_pose(analysed):
    problem, _, r = analysed
    rec = r.poses[2].initial
    assert isinstance(rec, SingularPose) and r.diagnostics.singular_poses == [3]
    assert np.allclose(rec.point, SINGULAR["point"]) and (rec.euler.phi, rec.euler.psi) == (math.pi / 2, 0)
    assert rec.condition > problem.assembly.max_condition
    assert "pose 3 at P = (0, 0, 1.2), Euler zyx (phi, psi, theta) = (90, 0, 0) deg is singular" in rec.error
    assert not re.search(r"\bq\b", rec.error)  # the user gave a platform pose: it is not named by q
    # the configuration IK reached there is kept and is the singular one: its legs give the recorded actuators
    jc = rec.joint_centres
    legs = np.linalg.norm(np.asarray(jc.platform) - np.asarray(jc.base), axis=1)
    assert np.allclose(legs, list(rec.actuators.values()), atol=1e-10)
    d = r.to_dict()["poses"][2]["initial"]
    assert d["kind"] == "singular" and d["point"] == [0, 0, 1.2]


def plucker_matrix(base, platform):
    """Rows (u_i, b_i x u_i) of the six leg lines: the transposed inverse Jacobian of the
    hexapod up to row scaling, so it is singular exactly where the pose is (NumPy only)."""
    base, platform = np.asarray(base, float), np.asarray(platform, float)
    u = (platform - base) / np.linalg.norm(platform - base, axis=1)[:, None]
    return np.hstack([u, np.cross(base, u)])


def test_fichters_pose_is_singular_by_the_rank_of_the_leg_lines(analysed):
    """The recorded joint centres at pose 3 span five line directions only (sigma_6 / sigma_1
    at rounding level); the regular poses' leg lines are far from that."""
    _, _, r = analysed
    sing = r.poses[2].initial.joint_centres
    s = np.linalg.svd(plucker_matrix(sing.base, sing.platform), compute_uv=False)
    assert s[-1] / s[0] < 1e-12
    for k in (0, 1, 3):
        jc = r.poses[k].initial.selected.joint_centres
        s = np.linalg.svd(plucker_matrix(jc.base, jc.platform), compute_uv=False)
        assert s[-1] / s[0] > 1e-2


def test_the_other_poses_are_analysed_as_without_the_singular_one(analysed):
    _, _, r = analysed
    alone = problem_from_dict(data(REGULAR))
    an = Analyzer(alone, codegen=False)
    p = np.asarray(alone.design_initial)
    ref = build.analysis_result(alone, an, an.analyze_design(p), p)
    regular = [pose for k, pose in enumerate(r.poses) if k != 2]
    for pose, other in zip(regular, ref.poses):
        assert isinstance(pose.initial, PoseDesign)
        assert np.allclose(pose.initial.selected.jacobian, other.initial.selected.jacobian, atol=1e-12)
    assert r.objective.initial == pytest.approx(ref.objective.initial, rel=1e-12)
    # accuracy leaves the singular pose out and keeps the workspace's pose numbers
    acc = r.accuracy["initial"]
    assert acc.singular_poses == [3] and [row.pose for row in acc.poses] == [1, 2, 4]
    for ax, w in acc.worst_error_bound.items():
        row = "XYZ".index(ax) if ax in "XYZ" else None
        if row is not None:
            jac = np.asarray(r.poses[w.pose - 1].initial.selected.jacobian)
            assert w.value == pytest.approx(np.sum(np.abs(jac[row])) * 1e-5, rel=1e-12)


def test_default_analysis_and_optimisation_refuse_naming_the_pose(analysed, monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    problem, an, _ = analysed
    with pytest.raises(SingularPoseError, match=r"pose 3 at P = \(0, 0, 1\.2\), Euler zyx .* = \(90, 0, 0\) deg"):
        an.analyze_design(np.asarray(problem.design_initial))
    with pytest.raises(SingularPoseError, match="near-singular"):
        casadi_pm.optimize(problem, quiet=True)


def test_cli_analyses_the_workspace_and_refuses_to_optimise(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    path = tmp_path / "fichter.yaml"
    path.write_text(yaml.safe_dump(data(WITH_SINGULAR)))
    out = tmp_path / "a"
    assert main([str(path), "--analyze-only", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "pose 3: singular, not analysed: pose 3 at P = (0, 0, 1.2)" in printed
    assert "warning: 1 singular pose(s), not analysed" in printed
    report = (out / "report.md").read_text()
    assert "  - pose 3 at P = (0, 0, 1.2) m, Euler zyx (phi, psi, theta) = (90, 0, 0) deg: condition" in report
    assert json.loads((out / "result.json").read_text())["diagnostics"]["singular_poses"] == [3]
    assert (out / "designs.png").stat().st_size > 0 and (out / "accuracy_initial.png").exists()
    fig = view3d.read_view_figure((out / "view.html").read_text())
    frame = fig["frames"][2]
    assert "SINGULAR" in frame["layout"]["annotations"][0]["text"]
    assert any(t["name"] == "base (initial)" and len(t["x"]) == 7 for t in frame["data"])  # drawn all the same
    assert main([str(path), "-o", str(tmp_path / "b"), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "pose 3 at P = (0, 0, 1.2), Euler zyx (phi, psi, theta) = (90, 0, 0) deg is singular" in err
    assert "Traceback" not in err
