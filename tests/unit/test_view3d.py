"""view.html: a plotly page (plotly.min.js beside it) whose embedded figure draws, for every pose and
every design, the base and the platform (distinct filled polygons through the joint
centres of the result), the legs, the joint centres and P, with units on the axes."""

import re

import numpy as np
import pytest

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import view3d
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict
from support import semi_regular_hexapod


def _trace(frame, name):
    (t,) = [t for t in frame["data"] if t["name"] == name]
    return t


def _mesh_vertices(trace):
    """The polygon's vertices without the fan's centre vertex (index 0)."""
    return np.column_stack([trace["x"], trace["y"], trace["z"]])[1:]


def _same_points(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and all(np.min(np.linalg.norm(b - p, axis=1)) < 1e-12 for p in a)


def _three_poses():
    return problem_from_dict(
        semi_regular_hexapod(
            name="three_poses",
            poses=[
                {"point": [0, 0, 1.1]},
                {"point": [0.1, -0.05, 1.2], "euler": [0.2, 0.1, 0]},
                {"point": [-0.1, 0.1, 1.0]},
            ],
            units={"length": "dm"},  # a label only: every length axis must say it
        )
    )


@pytest.fixture(scope="module")
def workspace_result():
    problem = _three_poses()
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    return build.analysis_result(problem, an, an.analyze_design(p, singular="record"), p)


def test_every_pose_has_base_and_platform_traces_at_the_joint_centres(workspace_result):
    r = workspace_result
    fig = view3d.view_figure(r)
    assert [f["name"] for f in fig["frames"]] == [f"pose {k + 1}" for k in range(len(r.poses))]
    steps = fig["layout"]["sliders"][0]["steps"]
    assert [s["args"][0] for s in steps] == [[f["name"]] for f in fig["frames"]]
    for k, (frame, pose) in enumerate(zip(fig["frames"], r.poses)):
        m = pose.initial.selected
        base, plat = _trace(frame, "base (initial)"), _trace(frame, "platform (initial)")
        assert base["type"] == plat["type"] == "mesh3d" and base["color"] != plat["color"]
        assert _same_points(_mesh_vertices(base), m.joint_centres.base)
        assert _same_points(_mesh_vertices(plat), m.joint_centres.platform)
        legs = _trace(frame, "legs (initial)")
        ends = np.array([[x, y, z] for x, y, z in zip(legs["x"], legs["y"], legs["z"]) if x is not None])
        assert _same_points(ends[0::2], m.joint_centres.base) and _same_points(ends[1::2], m.joint_centres.platform)
        point = _trace(frame, "P (initial)")
        assert np.allclose([point["x"][0], point["y"][0], point["z"][0]], m.platform_point, atol=1e-12)
        title = frame["layout"]["annotations"][0]["text"]
        assert f"pose {k + 1}" in title and "Euler zyx" in title
    assert fig["layout"]["scene"]["xaxis"]["title"]["text"] == "X [dm]"
    legend = {t["name"] for t in fig["data"] if t["showlegend"]}
    assert {"base (initial)", "platform (initial)", "legs (initial)", "P (initial)"} <= legend


def test_optimised_view_draws_initial_and_final_design(paper_run):
    _, r, _ = paper_run
    fig = view3d.view_figure(r)
    (frame,) = fig["frames"]
    for tag, scene in (("initial", "scene"), ("final", "scene2")):
        m = getattr(r.poses[0], tag).selected
        base = _trace(frame, f"base ({tag})")
        assert base["scene"] == scene and _same_points(_mesh_vertices(base), m.joint_centres.base)
        assert _same_points(_mesh_vertices(_trace(frame, f"platform ({tag})")), m.joint_centres.platform)
    assert fig["layout"]["scene2"]["zaxis"]["title"]["text"] == "Z [m]"  # the paper file: default metres
    assert "sliders" not in fig["layout"]  # one pose: nothing to slide


def test_html_loads_the_plotly_js_written_beside_it_and_is_valid_plotly(workspace_result, tmp_path):
    """Offline without inlining plotly.js: the page's one external script is plotly.min.js in
    its own folder, written there from the installed plotly package (byte for byte)."""
    import plotly.graph_objects as go
    from plotly.offline import get_plotlyjs

    path = tmp_path / "view.html"
    assert view3d.write_view(path, workspace_result) == ["view.html", "plotly.min.js"]
    html = path.read_text(encoding="utf-8")
    assert re.findall(r"<script[^>]+src=\"([^\"]*)\"", html) == ["plotly.min.js"]  # beside the page: no network
    assert "Plotly.newPlot" in html and len(html) < 200_000  # the figure only, not 4.8 MB of plotly.js
    js = (tmp_path / "plotly.min.js").read_text(encoding="utf-8")
    assert js == get_plotlyjs() and js.startswith("/**\n* plotly.js v")
    fig = view3d.read_view_figure(html)
    assert len(fig["frames"]) == len(workspace_result.poses)
    go.Figure(fig)  # plotly's own validator accepts every trace, the layout and the frames


def test_the_view_is_a_file_pair_of_the_output_set_or_none(workspace_result, tmp_path):
    """write_outputs: view.html and plotly.min.js are written and listed as ours together
    (a user's own plotly.min.js is refused like a user's report.md); with view=False the PNGs
    are written, the pair is not, and report.md does not link a view."""
    from casadi_pm.errors import OutputError
    from casadi_pm.output.outputs import read_manifest
    from casadi_pm.result_set import check_outdir, write_outputs
    from casadi_pm.spec import problem_from_dict

    problem = problem_from_dict(
        semi_regular_hexapod(name="three_poses", poses=[{"point": [0, 0, 1.1]}, {"point": [0.1, 0, 1.2]}])
    )
    full, small = tmp_path / "full", tmp_path / "small"
    names = write_outputs(workspace_result, problem, full)
    mine = read_manifest(full)["results"]
    assert {"view.html", "plotly.min.js", "designs.png"} <= set(mine) and "view.html" in names
    assert (full / "plotly.min.js").stat().st_size > 1_000_000 and "[view.html](view.html)" in (
        full / "report.md"
    ).read_text(encoding="utf-8")
    names = write_outputs(workspace_result, problem, small, view=False)
    listed = sorted(p.name for p in small.iterdir() if not p.name.startswith("."))
    assert listed == read_manifest(small)["results"] and "designs.png" in listed
    assert not {"view.html", "plotly.min.js"} & set(listed) and "view.html" not in names
    assert "view.html" not in (small / "report.md").read_text(encoding="utf-8")
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "plotly.min.js").write_text("// the user's own copy\n")
    with pytest.raises(OutputError, match="plotly.min.js"):
        check_outdir(theirs, problem)
    check_outdir(theirs, problem, view=False)  # a run without the view leaves it alone: nothing to refuse


def test_the_poses_active_at_the_optimum_are_marked(monkeypatch):
    """Issue 22: the 3D view marks the active poses: slider labels with * and the frame's
    title naming the entries, for exactly the poses whose largest |entry| at the final design
    (each pose's Jacobian recomputed by jacobian_at) reaches the objective."""
    from pathlib import Path

    import yaml

    from casadi_pm.api import jacobian_at, load_problem, optimize
    from casadi_pm.design.objectives import objective_entries

    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    data = yaml.safe_load((Path(__file__).resolve().parents[2] / "problems" / "hexapod_workspace.yaml").read_text())
    data["workspace"] = {
        "box": {"x": [-0.2, 0.2], "y": [-0.2, 0.2], "z": [1.0, 1.3]},
        "box_search": {"certify_seconds": 0},
    }
    problem = load_problem(data)
    result = optimize(problem, plots=False, quiet=True)
    final = result.design.final
    worst = [
        np.max(np.abs(objective_entries(jacobian_at(problem, final, k), problem.objective, problem.load)))
        for k in range(problem.n_poses)
    ]
    expected = {k + 1 for k, w in enumerate(worst) if w >= max(worst) * (1 - 1e-6)}
    fig = view3d.view_figure(result)
    marked = {int(s["label"][:-1]) for s in fig["layout"]["sliders"][0]["steps"] if s["label"].endswith("*")}
    assert marked == expected and marked
    k = min(marked)
    titles = [a["text"] for a in fig["frames"][k - 1]["layout"]["annotations"]]
    assert any("active at the optimum" in t for t in titles)


def test_a_large_pose_set_is_shown_by_the_stated_rule(workspace_result, monkeypatch):
    """Beyond MAX_VIEW_POSES: pose 1, the worst pose, then evenly spaced ones, in file order;
    the frames, the slider and the title follow that choice."""
    r = workspace_result
    worst = r.objective.worst_pose["initial"].pose - 1
    assert view3d.shown_poses(r, limit=3) == [0, 1, 2]  # not more than the limit: every pose
    two = view3d.shown_poses(r, limit=2)
    assert two == sorted({0, worst} | ({2} if worst == 0 else set()))
    monkeypatch.setattr(view3d, "MAX_VIEW_POSES", 2)
    fig = view3d.view_figure(r)
    assert [f["name"] for f in fig["frames"]] == [f"pose {k + 1}" for k in two]
    assert [s["label"] for s in fig["layout"]["sliders"][0]["steps"]] == [str(k + 1) for k in two]
    assert "2 of 3 poses" in fig["layout"]["title"]["text"]


def test_writing_the_outputs_says_its_progress(workspace_result, tmp_path, monkeypatch, capsys):
    """A line per file with the interval 0 (at most every 10 s otherwise: result_set.OUTPUT_LINE_S)."""
    from casadi_pm.progress import quiet
    from casadi_pm.result_set import write_outputs

    monkeypatch.setenv("CASADI_PM_PROGRESS_INTERVAL", "0")
    with quiet():
        write_outputs(workspace_result, _three_poses(), tmp_path / "out", plots=False)
    err = capsys.readouterr().err
    assert "writing the outputs (3 poses): 1 of 2 files, last result.json" in err
    assert "writing the outputs (3 poses): 2 of 2 files, last report.md" in err


def _polylines(trace):
    """The legs trace's polylines (split at the None separators), each an (n, 3) array."""
    out, cur = [], []
    for x, y, z in zip(trace["x"], trace["y"], trace["z"]):
        if x is None:
            out.append(np.array(cur, float))
            cur = []
        else:
            cur.append((x, y, z))
    return out


def test_with_the_problem_a_3rrr_leg_is_drawn_through_its_elbow():
    """Given the Problem, each leg of a planar 3-RRR is the polyline base pivot A_k, elbow
    C_k = A_k + proximal (cos q_k, sin q_k) (NumPy, tests/planar_3rrr_oracle.py), platform
    joint B_k (the result's joint centre); without it, the line of the two joint centres."""
    from planar_3rrr_oracle import elbows, inverse_kinematics

    import casadi_pm

    base, plat = [[0.0, 0.3], [-0.26, -0.12], [0.24, -0.17]], [[0.0, 0.07], [-0.06, -0.03], [0.055, -0.04]]
    q = [float(v) for v in inverse_kinematics(base, plat, 0.2, 0.17, (0.02, 0.01, 0.1), [0, 0, 0])]
    data = {
        "name": "rrr_view",
        "model": "planar_3rrr",
        "planar_3rrr": {"base": base, "platform": plat, "proximal": 0.2, "distal": 0.17},
        "poses": [{"q": q}],
        "assembly": {"seed": 1, "starts": 60},
    }
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    mode = result.poses[0].initial.selected
    elbow = elbows(base, 0.2, q)
    legs = _trace(view3d.view_figure(result, problem)["frames"][0], "legs (initial)")
    lines = _polylines(legs)
    assert len(lines) == 3
    assert [t for t in legs["text"] if t][0] == "leg 1: links 0.2, 0.17 m"  # proximal, distal
    for k, line in enumerate(lines):
        assert line.shape == (3, 3)
        assert np.allclose(line[0, :2], base[k], atol=1e-12)
        assert np.allclose(line[1, :2], elbow[k], atol=1e-12)
        assert np.allclose(line[2], mode.joint_centres.platform[k], atol=1e-12)
    straight = _polylines(_trace(view3d.view_figure(result)["frames"][0], "legs (initial)"))
    assert [line.shape for line in straight] == [(2, 3)] * 3
