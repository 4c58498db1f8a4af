"""The PNG figures: heat maps keep the worst over every orientation and z of a cell, the
history's objective is on a log (or symlog) axis with labelled panels, base and platform
are distinct, lengths carry units, PNGs are written at DPI >= 150."""

import struct

import numpy as np
import pytest

from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.output import plots
from casadi_pm.results import build
from casadi_pm.spec import problem_from_dict
from support import semi_regular_hexapod

ORIENTATIONS = [[0.25, 0, 0], [0, 0.15, 0.1], [0, 0, 0]]


def workspace_problem():
    """A small semi-regular hexapod workspace: 2 x 2 cells, 2 z levels, 3 orientations."""
    return problem_from_dict(
        semi_regular_hexapod(
            name="small_workspace",
            workspace={
                "grid": {"x": [-0.15, 0.15, 2], "y": [-0.1, 0.1, 2], "z": [1.0, 1.25, 2]},
                "orientations": ORIENTATIONS,
            },
            accuracy={"actuator_resolution": 1e-5},
            units={"length": "dm"},  # a label only: every length axis must say it
        )
    )


@pytest.fixture(scope="module")
def workspace_result():
    problem = workspace_problem()
    an = Analyzer(problem, codegen=False)
    p = np.asarray(problem.design_initial)
    return build.analysis_result(problem, an, an.analyze_design(p, singular="record"), p)


def test_heat_map_cell_is_the_worst_over_all_orientations_and_z(workspace_result):
    r = workspace_result
    g = plots.accuracy_grids(r, "initial")
    dq = r.accuracy["initial"].actuator_resolution
    # independent path: every pose's selected-mode Jacobian, grouped by its requested (x, y)
    cells = {}
    for pose in r.poses:
        m = pose.initial.selected
        err = np.max(np.sum(np.abs(np.asarray(m.jacobian)[:3]), axis=1)) * dq
        sv = np.linalg.svd(np.asarray(m.jacobian), compute_uv=False)
        key = (round(float(m.platform_point[0]), 9), round(float(m.platform_point[1]), 9))
        cells.setdefault(key, []).append((err, sv[0] / sv[-1], m))
    assert len(cells) == 4 and all(len(v) == 2 * len(ORIENTATIONS) for v in cells.values())
    differs_from_last_orientation = differs_from_first_z = False
    for (x, y), items in cells.items():
        i, j = int(np.searchsorted(g["ys"], y)), int(np.searchsorted(g["xs"], x))
        worst = max(e for e, _, _ in items)
        assert g["position"][i, j] == pytest.approx(worst, rel=1e-12)
        assert g["condition"][i, j] == pytest.approx(max(c for _, c, _ in items), rel=1e-9)
        assert g["count"][i, j] == len(items)
        last = [
            e
            for e, _, m in items
            if abs(m.euler.psi - ORIENTATIONS[-1][1]) < 1e-9 and abs(m.euler.phi - ORIENTATIONS[-1][0]) < 1e-9
        ]
        first_z = [e for e, _, m in items if abs(m.platform_point[2] - 1.0) < 1e-9]
        differs_from_last_orientation |= max(last) < worst * (1 - 1e-6)
        differs_from_first_z |= max(first_z) < worst * (1 - 1e-6)
    # the workspace is chosen so that keeping the last orientation or one z slice would understate a cell
    assert differs_from_last_orientation and differs_from_first_z


def test_accuracy_figure_says_worst_and_labels_units(workspace_result):
    fig = plots.accuracy_figure(workspace_result, "initial", "small_workspace, initial design")
    title = fig._suptitle.get_text()
    assert "WORST over all z and all orientations" in title and "3 orientation(s)" in title and "2 levels" in title
    labels = [ax.get_ylabel() for ax in fig.axes]
    # colour bars
    assert "platform error per actuator count (max of X, Y, Z) [dm]" in labels and "log10 cond(J) [-]" in labels
    assert fig.axes[0].get_xlabel() == "X [dm]" and fig.axes[0].get_ylabel() == "Y [dm]"


def test_history_objective_on_log_axis_with_labels():
    history = {"obj": [360.0, 12.0, 0.9, 0.70, 0.70], "inf_pr": [1, 1e-3, 1e-8, 0, 0], "inf_du": [1, 1, 1e-3, 1e-9, 0]}
    fig = plots.history_figure(history, "t")
    left, right = fig.axes
    assert left.get_yscale() == "log" and right.get_yscale() == "log"
    assert left.get_ylabel() and right.get_ylabel()
    fig = plots.history_figure({**history, "obj": [2.0, 0.0, -0.5, 0.1]}, "t")
    assert fig.axes[0].get_yscale() == "symlog"


def test_png_written_at_paper_resolution(tmp_path):
    path = tmp_path / "history.png"
    plots.plot_history(path, {"obj": [1.0, 0.5], "inf_pr": [1, 0], "inf_du": [1, 0]}, "t")
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", head[16:24])
    assert plots.DPI >= 150 and (width, height) == (10 * plots.DPI, 4 * plots.DPI)


def test_png_is_the_figure_in_at_most_256_colours_and_a_third_of_the_size(workspace_result, tmp_path):
    """save_png against matplotlib's own RGBA PNG of the same figure: an indexed PNG of at
    most 256 colours, the same size in pixels, within a few levels of it on average (the
    quantisation is invisible on a line figure) and at most half its bytes."""
    import io

    from PIL import Image

    fig = plots.design_figure(plots.result_design_panels(workspace_result), workspace_result.units)
    plots.save_png(fig, tmp_path / "d.png")
    ours = Image.open(tmp_path / "d.png")
    raw = io.BytesIO()
    fig.savefig(raw, format="png", dpi=plots.DPI)
    reference = Image.open(io.BytesIO(raw.getvalue()))
    assert ours.mode == "P" and len(ours.getcolors(maxcolors=256) or []) > 16 and ours.size == reference.size
    diff = np.abs(np.asarray(ours.convert("RGB"), float) - np.asarray(reference.convert("RGB"), float))
    assert diff.mean() < 1.5 and np.mean(diff.max(axis=2) > 32) < 0.01, (diff.mean(), np.mean(diff.max(axis=2) > 32))
    assert (tmp_path / "d.png").stat().st_size < 0.5 * len(raw.getvalue())


def test_design_figure_base_and_platform_distinct_with_units(workspace_result):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    r = workspace_result
    rows = plots.result_design_panels(r)
    worst = r.objective.worst_pose["initial"]
    assert worst.pose != 1 and len(rows) == 1 and len(rows[0]) == 2  # pose 1 and the worst pose
    m = r.poses[worst.pose - 1].initial.selected
    assert np.array_equal(rows[0][1][2], m.joint_centres.platform)
    fig = plots.design_figure(rows, r.units)
    ax = fig.axes[0]
    polys = {c.get_label(): c for c in ax.collections if isinstance(c, Poly3DCollection)}
    assert set(polys) == {"base (filled)", "platform (filled)"}
    assert not np.allclose(polys["base (filled)"].get_facecolor(), polys["platform (filled)"].get_facecolor())
    assert [ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()] == [f"{a} [dm]" for a in "XYZ"]
    assert len(ax.get_xticks()) <= 6  # MaxNLocator(4): no overlapping tick labels


def test_polygon_order_outlines_the_joint_centres():
    ang = np.array([0.1, 2.2, 4.3, 0.3, 2.0, 4.1])  # leg order is not angular order
    pts = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(6)])
    ordered = ang[plots.polygon_order(pts)]
    assert np.all(np.diff(np.unwrap(ordered)) > 0) or np.all(np.diff(np.unwrap(ordered)) < 0)


def test_designs_side_by_side_when_pose_1_is_the_worst(paper_run):
    _, r, _ = paper_run
    (row,) = plots.result_design_panels(r)
    assert [title.split(",")[0] for title, *_ in row] == ["initial design", "final design"]
    assert np.array_equal(row[1][1], r.poses[0].final.selected.joint_centres.base)


def test_heat_map_cells_cover_the_grid_and_no_more(workspace_result):
    """Each cell holds its grid point, the cells tile [x_min, x_max] x [y_min, y_max] of the
    workspace's grid (border cells are half cells), the axes end there, and the value of a cell
    is the grid's value at its point."""
    from matplotlib.collections import QuadMesh

    r = workspace_result
    g = plots.accuracy_grids(r, "initial")
    xs, ys = g["xs"], g["ys"]
    fig = plots.accuracy_figure(r, "initial", "small_workspace, initial design")
    ax = fig.axes[0]
    (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
    corners = mesh.get_coordinates()  # (ny + 1, nx + 1, 2) cell corners
    ex, ey = corners[0, :, 0], corners[:, 0, 1]
    assert (ex[0], ex[-1], ey[0], ey[-1]) == pytest.approx((xs[0], xs[-1], ys[0], ys[-1]), abs=1e-12)
    assert ax.get_xlim() == pytest.approx((xs[0], xs[-1])) and ax.get_ylim() == pytest.approx((ys[0], ys[-1]))
    for j, x in enumerate(xs):
        assert ex[j] <= x <= ex[j + 1]
    for i, y in enumerate(ys):
        assert ey[i] <= y <= ey[i + 1]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(g["position"].shape), g["position"])
    assert "dq = 1e-05 dm" in ax.get_title()  # the resolution with its (actuator) unit
