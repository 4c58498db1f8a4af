"""The semi-infinite exchange over a workspace box (casadi_pm/design/box_exchange.py).

Oracles: the grid problem's optimum (the same hexapod with the box's range as a 5 x 5 x 4
grid, solved by the usual NLP: the translation-only optimum sits at the corners, which the
grid holds), and the DH-chain analysis (closure equations and Newton, numeric/analysis.py)
of poses the search did not choose: a dense grid at the final design, and the neighbours of
a local maximiser.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm.api import load_problem
from casadi_pm.design.box_exchange import BoxSearch, solve_box
from casadi_pm.design.exchange import constraint_margins
from casadi_pm.design.objectives import objective_entries
from casadi_pm.design.optimize import optimize_design
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.results.box_types import CertificateDetail
from casadi_pm.spec.schema import PlatformPose

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "problems" / "hexapod_workspace.yaml"
RANGE = {"x": [-0.2, 0.2], "y": [-0.2, 0.2], "z": [1.0, 1.3]}


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    """The same numbers without gcc: the compiled paths have their own tests (test_codegen.py)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def box_problem(box=RANGE, **search):
    data = yaml.safe_load(SHIPPED.read_text())
    data["workspace"] = {"box": box, **({"box_search": search} if search else {})}
    return load_problem(data)


def analysed_maxima(problem, design, points, eulers=((0, 0, 0),)):
    """max |entry| per pose and the constraint slacks, by the DH-chain analysis."""
    poses = tuple(PlatformPose(tuple(p), tuple(e)) for e in eulers for p in points)
    grid = dataclasses.replace(problem, poses=poses)
    analyzer = Analyzer(grid)
    analysed = analyzer.analyze_design(np.asarray(design, float))
    ent = [
        np.max(
            np.abs(
                objective_entries(
                    analyzer.kin.jacobian(a.configuration.theta, a.configuration.q, design),
                    problem.objective,
                    problem.load,
                )
            )
        )
        for a in analysed
    ]
    return np.array(ent), constraint_margins(grid, analyzer, analysed, np.asarray(design, float))


def test_from_the_centre_alone_the_exchange_finds_the_grid_optimum():
    problem = box_problem()
    centre_only = dataclasses.replace(problem, poses=problem.poses[:1])
    analyzer = Analyzer(centre_only)
    box = solve_box(centre_only, analyzer, quiet=True)
    assert box.converged and len(box.rounds) >= 2  # the corners had to be found by the search
    assert box.rounds[0].added > 0
    # the result's "initial" is the file's design, its iterations those of every round
    assert box.problem.design_initial == problem.design_initial
    assert box.outcome.solution.iterations == sum(r.iterations for r in box.rounds)
    grid = yaml.safe_load(SHIPPED.read_text())  # the shipped 5 x 5 x 4 grid spans the same range
    grid_problem = load_problem(grid)
    grid_analyzer = Analyzer(grid_problem)
    grid_start = grid_analyzer.analyze_design(np.asarray(grid_problem.design_initial, float))
    grid_outcome = optimize_design(grid_problem, grid_analyzer, grid_start, quiet=True)
    assert box.outcome.objective == pytest.approx(grid_outcome.objective, rel=1e-6)
    # a dense grid the search never saw, analysed by the DH chains at the final design
    axes = [np.linspace(lo, hi, 6) for lo, hi in RANGE.values()]
    points = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    ent, slack = analysed_maxima(problem, box.outcome.design, points)
    assert ent.max() <= box.outcome.objective * (1 + problem.workspace_box.rtol)
    assert ent.max() == pytest.approx(box.outcome.objective, rel=1e-6)  # the grid holds the corners
    assert all(s.min() >= -1e-7 for s in slack.values())


def test_the_local_search_ends_at_a_local_maximum_of_the_analysed_entries():
    problem = box_problem({"x": [-0.5, 0.3], "y": [-0.1, 0.1], "z": [1.1, 1.2], "phi": [-0.3, 0.2]}, samples=64)
    search = BoxSearch(problem)
    design = np.asarray(problem.design_initial, float)
    x0 = np.array([0.0, 0.0, 1.15, 0.0, 0.0, 0.0])
    x = search._refine_entry(design, x0)
    steps = []
    for k, h in ((0, 1e-3), (1, 1e-3), (2, 1e-3), (3, 1e-3)):
        for s in (-h, h):
            y = x.copy()
            y[k] = np.clip(y[k] + s, search.lo[k], search.hi[k])
            steps.append(y)
    ent, _ = analysed_maxima(problem, design, [x[:3]], [x[3:]])
    nb = np.array([analysed_maxima(problem, design, [y[:3]], [y[3:]])[0][0] for y in steps])
    assert nb.max() <= ent[0] * (1 + 1e-7)
    assert ent[0] > np.max(np.abs(np.asarray(search.maps.entries(design, x0))))  # it climbed


def test_the_box_search_beats_a_dense_grid_on_every_kind():
    problem = box_problem({"x": [-0.2, 0.2], "y": [-0.2, 0.2], "z": [1.0, 1.3], "psi": [-0.1, 0.1]}, samples=256)
    search = BoxSearch(problem)
    design = np.asarray(problem.design_initial, float)
    _, (top, _), worst_slack = search.worst(design, np.inf, 1e-3)
    axes = [np.linspace(lo, hi, 5) for lo, hi in list(RANGE.values())]
    points = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    eulers = [(0, v, 0) for v in np.linspace(-0.1, 0.1, 5)]
    ent, slack = analysed_maxima(problem, design, points, eulers)
    assert top >= ent.max() * (1 - 1e-9)
    for kind in ("stroke", "joint_cone", "leg_clearance"):
        assert worst_slack[kind] <= slack[kind].min() + 1e-9


def test_a_search_over_a_box_goes_on_by_exchange_from_its_best(tmp_path):
    """The search's tasks solve on the box's start poses; the result is the box exchange from
    the best of them, with the search's records kept."""
    from casadi_pm.api import optimize, search

    problem = box_problem()
    found = search(problem, starts=2, workers=1, outdir=tmp_path / "s", plots=False)
    assert found.workspace_box is not None and found.workspace_box.converged
    assert found.search is not None and len(found.search.tasks) >= 2
    alone = optimize(problem, plots=False, quiet=True)
    assert found.objective.final == pytest.approx(alone.objective.final, rel=1e-6)
    assert "box exchange" in (tmp_path / "s" / "report.md").read_text()


def test_an_analysis_of_a_box_says_what_lies_beyond_its_pose_set():
    """--analyze-only: the box's centre and corners are analysed and one box search looks
    beyond them; its largest entry is at least the pose set's (the DH-chain analysis's)."""
    from casadi_pm.api import analyze

    problem = box_problem({"x": [-0.2, 0.2], "y": [-0.2, 0.2], "z": [1.0, 1.3], "phi": [-0.05, 0.05]}, samples=128)
    result = analyze(problem, plots=False)
    box = result.workspace_box
    assert box is not None and box.converged is None and box.rounds == []
    # objective.initial: the DH-chain analysis over the pose set; the search reaches at least that
    assert box.largest_found >= result.objective.initial * (1 - 1e-9)
    assert box.largest_pose is not None and len(box.largest_pose) == 6


def test_the_optimum_over_a_box_is_certified_against_a_dense_analysis():
    """The certificate of the box optimum (casadi_pm/certify): proved, its rigorous bound at
    least the largest entry of a dense grid analysed by the DH chains and at most the
    objective (1 + rtol)."""
    from casadi_pm.api import optimize

    result = optimize(box_problem(), plots=False, quiet=True)
    cert = result.workspace_box.certificate
    assert isinstance(cert, CertificateDetail) and cert.computed and cert.proved, cert.status
    assert set(cert.status) == {"objective", "regularity", "strokes", "joint_cones", "leg_clearance", "interference"}
    assert cert.not_certified == []
    design = [result.design.final[n] for n in box_problem().design_names]
    axes = [np.linspace(lo, hi, 7) for lo, hi in RANGE.values()]
    points = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    ent, _ = analysed_maxima(box_problem(), design, points)
    assert ent.max() <= cert.bound
    assert cert.bound <= result.objective.final * (1 + 1e-3) * (1 + 1e-12)


def test_result_json_certificate_record_and_the_certified_objective(tmp_path):
    """result.json ``certificate`` (issue 22's names); objective.final is the certified bound,
    not less than the largest entry of the final pose set (the DH-chain analysis's)."""
    import json

    from casadi_pm.api import optimize

    problem = box_problem({**RANGE, "psi": [-0.05, 0.05]}, samples=256)
    optimize(problem, outdir=tmp_path / "r", plots=False, quiet=True)
    data = json.loads((tmp_path / "r" / "result.json").read_text())
    cert = data["certificate"]
    assert cert["certified"] and cert["constraints"]["singularity"]["certified"]
    assert cert["constraints"]["clearance"] == "proved" and cert["constraints"]["interference"] == "proved"
    assert cert["boxes_undecided"] == 0 and cert["boxes_proven"] > 0 and cert["poses_used"] == len(data["poses"])
    assert data["objective"]["final"] == cert["objective_bound"]
    assert cert["objective_pose_set"] <= cert["objective_bound"] <= cert["objective_pose_set"] * (1 + 1e-3)
    assert cert["objective_sampled_max"] <= cert["objective_bound"]
    assert "Certified over the whole box" in (tmp_path / "r" / "report.md").read_text()


def test_a_stroke_violated_off_the_pose_set_is_found_and_fixed():
    """Strokes [0.9, 1.5] m, the exchange started from the box's centre alone: the centre's
    optimum puts legs beyond 1.5 m elsewhere in the box; the search finds those poses, the
    next round's design keeps every leg in its stroke over a dense grid the DH chains analyse,
    and its objective is the 5 x 5 x 4 grid problem's with the same strokes."""
    data = yaml.safe_load(SHIPPED.read_text())
    data["constraints"]["stroke"] = [[0.9, 1.5]] * 6
    grid_problem = load_problem(data)
    data["workspace"] = {"box": RANGE}
    problem = load_problem(data)
    centre_only = dataclasses.replace(problem, poses=problem.poses[:1])
    box = solve_box(centre_only, Analyzer(centre_only), quiet=True)
    assert box.converged
    first = box.rounds[0]
    assert first.worst_slack["stroke"] < -0.1 and first.violating > 0
    axes = [np.linspace(lo, hi, 6) for lo, hi in RANGE.values()]
    points = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    _, slack = analysed_maxima(problem, box.outcome.design, points)
    assert slack["stroke"].min() >= -1e-7
    grid_analyzer = Analyzer(grid_problem)
    start = grid_analyzer.analyze_design(np.asarray(grid_problem.design_initial, float))
    grid_outcome = optimize_design(grid_problem, grid_analyzer, start, quiet=True)
    assert box.outcome.objective == pytest.approx(grid_outcome.objective, rel=1e-6)


def test_a_singular_pose_the_search_adds_ends_the_exchange_with_the_last_design(monkeypatch):
    """The DH-chain analysis refuses a pose the box search added (as it does a singular pose):
    the exchange stops there, not converged, with the last round's design and pose set, the
    reason said, instead of the error ending the run with nothing written."""
    from casadi_pm.errors import SingularPoseError

    problem = box_problem()
    centre_only = dataclasses.replace(problem, poses=problem.poses[:1])
    real = Analyzer.analyze_design

    def refusing(self, design, **kw):
        if self.problem.n_poses > 1:
            raise SingularPoseError("pose 2 at P = (0.2, 0.2, 1.3) is singular: ...  Move this pose")
        return real(self, design, **kw)

    monkeypatch.setattr(Analyzer, "analyze_design", refusing)
    box = solve_box(centre_only, Analyzer(centre_only), quiet=True)
    assert not box.converged and len(box.rounds) == 1
    assert "singular at the last design" in box.stop_reason and "Move this pose" not in box.stop_reason
    assert box.problem.n_poses == 1 and box.outcome.solution.success
