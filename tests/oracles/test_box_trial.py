"""The issue-22 trial's findings on a box workspace in mm/deg (tests/problems/mirror_box.yaml, a
new user's synchrotron-mirror hexapod, and mirror_big.yaml, its optimum over a larger box):
typed records, the certificate's bound, margin, units, volume shares and worst violations,
each against numbers computed here in plain NumPy (support.py's hexapod) or by the DH-chain
analysis (casadi_pm.jacobian_at)."""

import json
from pathlib import Path

import numpy as np
import pytest

from casadi_pm import api
from casadi_pm.design.pose_map import PoseMap
from casadi_pm.design.sobol import Sobol
from casadi_pm.results.box_types import (
    BoxCertificate,
    BoxSearchRecord,
    CertificateDetail,
    ConstraintVerdict,
    certificate_detail,
)
from casadi_pm.results.types import to_plain
from support import numpy_max_entry, zyx_rotation

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "tests" / "problems" / "mirror_box.yaml"
BIG = ROOT / "tests" / "problems" / "mirror_big.yaml"


@pytest.fixture(scope="module")
def optimum(tmp_path_factory):
    out = tmp_path_factory.mktemp("mirror") / "o"
    result = api.optimize(api.load_problem(BOX), outdir=out, plots=False, quiet=True)
    return result, out


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    out = tmp_path_factory.mktemp("big") / "o"
    result = api.analyze(api.load_problem(BIG), outdir=out, plots=False)
    return result, out


def _numpy_joints(problem, design):
    b, c = (np.asarray(v).T for v in PoseMap(problem).joints(np.asarray(design, float), np.zeros(6)))
    return b, c  # base joints (fixed frame), platform joints (platform frame): 6 x 3 each


def _numpy_legs(b, c, x):
    return np.linalg.norm(x[:3] + c @ zyx_rotation(*x[3:]).T - b, axis=1)


def test_certificate_and_workspace_box_are_typed_records_with_the_same_json(optimum):
    result, out = optimum
    cert, box = result.certificate, result.workspace_box
    assert isinstance(cert, BoxCertificate) and isinstance(box, BoxSearchRecord)
    assert isinstance(cert.verdicts["strokes"], ConstraintVerdict)
    assert cert.constraints.singularity.certified and cert.constraints.stroke == "proved"
    written = json.loads((out / "result.json").read_text())
    assert written["certificate"] == json.loads(json.dumps(to_plain(cert)))
    assert written["workspace_box"] == json.loads(json.dumps(to_plain(box)))
    # the keys of the layout before the records, in their order (issue 22's names first)
    assert list(written["certificate"])[:3] == ["region", "objective_bound", "objective_bound_from"]
    for key in ("objective_sampled_max", "certified", "constraints", "boxes_proven", "rounds", "wall_s"):
        assert key in written["certificate"]
    assert list(written["workspace_box"])[:5] == ["lo", "hi", "samples_per_round", "rtol", "converged"]
    assert list(written["workspace_box"])[-2:] == ["rounds", "certificate"]
    detail = box.certificate  # the full record: typed too, and read back from result.json equal
    assert isinstance(detail, CertificateDetail) and detail.computed and detail.monotone.faces >= 0
    assert detail.box.lo == box.lo and detail.undecided_boxes.count == cert.boxes_undecided
    assert certificate_detail(written["workspace_box"]["certificate"]) == detail


def test_the_headline_bound_is_the_map_s_tighter_bound_and_sound(optimum):
    """The map's cells cover the box and are all finite: their largest is the objective's bound
    (the trial's 0.900911 instead of the branch and bound's 0.901339), and it is at least the
    true maximum estimated in NumPy (corners, 20,000 uniform poses, the pose set)."""
    result, _ = optimum
    problem = api.load_problem(BOX)
    section = result.workspace_box.certificate
    cells = [v for row in section.region_map["certified"] for v in row]
    assert None not in cells
    bound = result.certificate.objective_bound
    assert bound == max(cells) < section.bound
    assert result.objective.final == bound and "map" in result.certificate.objective_bound_from
    design = [result.design.final[n] for n in problem.design_names]
    b, c = _numpy_joints(problem, design)
    lo, hi = np.array(problem.workspace_box.lo), np.array(problem.workspace_box.hi)
    corners = np.array([[lo[i] if (k >> i) & 1 else hi[i] for i in range(6)] for k in range(64)])
    xs = np.vstack([corners, lo + np.random.default_rng(1).uniform(0, 1, (20000, 6)) * (hi - lo)])
    true_max = max(numpy_max_entry(b, c, x) for x in xs)
    assert true_max <= bound
    assert result.certificate.objective_pose_set <= bound <= true_max * (1 + 1e-3)


def test_the_singularity_margin_includes_the_pose_set_and_says_it_is_sampled(optimum):
    result, _ = optimum
    problem = api.load_problem(BOX)
    assert result.workspace_box.final_poses == problem.n_poses  # no pose added: the file's pose set is final
    sigma = min(
        np.linalg.svd(np.linalg.inv(api.jacobian_at(problem, result.design.final, pose=i)), compute_uv=False).min()
        for i in range(problem.n_poses)
    )
    single = result.certificate.constraints.singularity
    assert single.margin <= sigma * (1 + 1e-9)  # the trial: 0.648 over the samples, 0.645 at a pose of the set
    assert "a sampled value, not a bound" in single.margin_is


def test_a_disproved_certificate_reports_shares_worst_violations_and_file_units(big):
    """mirror_big (the optimum over a larger box): strokes and cones disproved; per constraint
    the shares of the volume, and the Sobol poses' share and worst excess, recomputed in NumPy
    on the same points; poses in mm and deg in report.md, result.json and the CLI line."""
    from casadi_pm.cli.report import certificate_summary

    result, out = big
    problem = api.load_problem(BIG)
    cert = result.certificate
    assert not cert.certified
    strokes = cert.verdicts["strokes"]
    assert strokes.status == "disproved" and cert.verdicts["joint_cones"].status == "disproved"
    for v in cert.verdicts.values():
        assert sum(v.volume_shares[k] for k in ("proved", "disproved", "undecided")) == pytest.approx(1.0)
    assert cert.verdicts["leg_clearance"].volume_shares["proved"] == 1.0
    # the sampled share and worst stroke excess, in NumPy at the same Sobol points and the counterexample
    b, c = _numpy_joints(problem, problem.design_initial)
    lo, hi = np.array(problem.workspace_box.lo), np.array(problem.workspace_box.hi)
    xs = lo + (hi - lo) * Sobol(6, seed=0).random(strokes.sampled.samples)
    cx_rad = result.workspace_box.certificate.counterexamples["strokes"]["pose"]
    stroke = np.array(problem.constraints.stroke)
    excess = np.array(
        [
            np.max(np.maximum(stroke[:, 0] - q, q - stroke[:, 1]))
            for q in (_numpy_legs(b, c, x) for x in np.vstack([xs, [cx_rad]]))
        ]
    )
    assert strokes.sampled.share_violating == pytest.approx(np.mean(excess[:-1] > 0), abs=1e-12)
    assert strokes.sampled.worst_violation == pytest.approx(excess.max(), rel=1e-9)
    assert strokes.sampled.worst_violation_unit == "mm"
    assert strokes.volume_shares["proved"] + strokes.sampled.share_violating <= 1.0
    # the counterexample in the file's units: angles in deg (the box's corner, +-5 deg, +-4 deg)
    deg = np.degrees(cx_rad[3:])
    assert strokes.counterexample.pose == pytest.approx([*cx_rad[:3], *deg])
    assert cert.pose_units == "mm for x, y, z; deg for phi, psi, theta"
    report = (out / "report.md").read_text()
    shown = f"(phi, psi, theta) = ({deg[0]:.6g}, {deg[1]:.6g}, {deg[2]:.6g}) deg"
    assert (
        f"strokes (to 1e-07 of each stroke's width): disproved, at pose ({cx_rad[0]:.6g}, {cx_rad[1]:.6g}, "
        f"{cx_rad[2]:.6g}) mm, {shown}" in report
    )
    assert "phi in [-5, 5], psi in [-4, 4], theta in [-4, 4] (mm for X, Y, Z; deg for phi, psi, theta)" in report
    line = certificate_summary(result)
    assert line.startswith("certificate over the box: NOT certified") and "strokes disproved" in line
    assert f"worst {excess.max():.4g} mm" in line


def test_accuracy_final_on_a_box_says_what_it_is_drawn_from(optimum):
    from casadi_pm.output.plots import accuracy_figure

    result, _ = optimum
    title = accuracy_figure(result, "final", "mirror_box, final design")._suptitle.get_text()
    assert "WORST over all z and all orientations" not in title
    assert "the worst over those poses only" in title and "not over the whole box" in title
    assert f"{result.workspace_box.final_poses} regular poses" in title
