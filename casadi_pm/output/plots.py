"""PNG figures of a result, fit for a paper: the design (base and platform as distinct
filled polygons, legs, joint centres, the platform point), the IPOPT iteration history
(objective on a log axis, symlog when it reaches zero or below) and accuracy heat maps
over the workspace, where each (x, y) cell shows the WORST value over every z and every
orientation of the workspace at that (x, y).  Everything is read from the typed
:class:`~.types.Result`; lengths are labelled with ``result.units``.

matplotlib is imported only when a figure is drawn, and figures are drawn on a
:class:`matplotlib.figure.Figure` with the Agg canvas: no global backend switch, so a
user's Jupyter session keeps its backend.  The ``*_figure`` functions return the figure
(tests read its axes); the ``plot_*`` functions write a PNG atomically at ``DPI``.

Every PNG of a run (here, search.png, pareto.png) is written by :func:`save_png` as an
indexed-colour PNG: the figure's pixels reduced to a palette of at most 256 colours by
Pillow (which matplotlib requires) and deflated with ``optimize``.  A line figure of a few
flat colours and antialiased edges keeps its look while the file is about a third of
matplotlib's RGBA PNG (designs.png of hexapod_workspace: 512 kB -> 169 kB).
"""

from __future__ import annotations

import io

import numpy as np

from ..atomic import write_atomic
from ..results.types import PoseDesign, Result, SingularPose

DPI = 160
BASE_COLOUR, PLATFORM_COLOUR, LEG_COLOUR, POINT_COLOUR = "#1f77b4", "#ff7f0e", "#4d4d4d", "#d62728"
FONT = 8


def _figure(**kw):
    from matplotlib.figure import Figure

    return Figure(**kw)


PNG_COLOURS = 256  # the palette of a written PNG (the most an indexed PNG holds)


def png_bytes(fig, dpi=DPI) -> bytes:
    """``fig`` as an indexed-colour PNG (at most ``PNG_COLOURS`` colours, see the module docstring)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    raw = io.BytesIO()
    fig.savefig(raw, format="png", dpi=dpi)
    out = io.BytesIO()
    Image.open(raw).convert("RGB").quantize(PNG_COLOURS).save(out, format="PNG", optimize=True)
    return out.getvalue()


def save_png(fig, path, dpi=DPI) -> None:
    """``fig`` written atomically to ``path`` as an indexed-colour PNG (:func:`png_bytes`)."""
    write_atomic(path, png_bytes(fig, dpi))


def _save(fig, path) -> None:
    save_png(fig, path, DPI)


def polygon_order(points) -> np.ndarray:
    """Indices ordering joint centres around their centroid in their best-fit plane, so the
    filled polygon is the outline of the base (platform), whatever the leg order."""
    pts = np.asarray(points, float)
    c = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - c)
    e1, e2 = vt[0], vt[1]
    return np.argsort(np.arctan2((pts - c) @ e2, (pts - c) @ e1), kind="stable")


# ----------------------------------------------------------------------------- designs


def design_figure(designs, units="problem units"):
    """designs: list of rows, each a list of panels (title, base (m,3), platform (m,3), point (3,)) or None."""
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    rows = [list(r) for r in designs] if designs and isinstance(designs[0], list) else [list(designs)]
    nrows, ncols = len(rows), max(len(r) for r in rows)
    fig = _figure(figsize=(5.2 * ncols, 4.8 * nrows))
    allp = np.vstack([np.vstack([np.asarray(p[1]), np.asarray(p[2])]) for r in rows for p in r if p is not None])
    c, half = allp.mean(axis=0), max((allp.max(axis=0) - allp.min(axis=0)).max() / 2, 1e-9) * 1.05
    first = True
    for i, row in enumerate(rows):
        for j, panel in enumerate(row):
            if panel is None:
                continue
            title, base, plat, point = panel
            ax = fig.add_subplot(nrows, ncols, i * ncols + j + 1, projection="3d")
            base, plat, point = np.asarray(base, float), np.asarray(plat, float), np.asarray(point, float).ravel()
            for pts, colour, name in ((base, BASE_COLOUR, "base"), (plat, PLATFORM_COLOUR, "platform")):
                ring = pts[polygon_order(pts)]
                ax.add_collection3d(
                    Poly3DCollection(
                        [ring], facecolor=colour, edgecolor=colour, alpha=0.35, linewidths=1.2, label=f"{name} (filled)"
                    )
                )
                ax.scatter(*pts.T, color=colour, s=14, depthshade=False, label=f"{name} joint centres")
            for k in range(len(base)):
                seg = np.column_stack([base[k], plat[k]])
                ax.plot(*seg, color=LEG_COLOUR, lw=1.8, label="legs" if k == 0 else None)
                mid = 0.5 * (base[k] + plat[k])
                ax.text(*mid, str(k + 1), fontsize=FONT - 1, color=LEG_COLOUR)
            ax.scatter(*point, color=POINT_COLOUR, s=40, marker="x", depthshade=False, label="platform point P")
            ax.set_xlim(c[0] - half, c[0] + half)
            ax.set_ylim(c[1] - half, c[1] + half)
            ax.set_zlim(c[2] - half, c[2] + half)
            for axis, name in ((ax.xaxis, "X"), (ax.yaxis, "Y"), (ax.zaxis, "Z")):
                axis.set_major_locator(MaxNLocator(4))
                axis.set_label_text(f"{name} [{units}]", fontsize=FONT)
                axis.labelpad = 6
            ax.tick_params(labelsize=FONT - 1, pad=1)
            ax.set_title(title, fontsize=FONT + 1)
            if first:
                handles, labels = ax.get_legend_handles_labels()
                fig.legend(
                    handles,
                    labels,
                    loc="lower center",
                    ncol=len(labels) if ncols > 1 else 3,
                    fontsize=FONT,
                    frameon=False,
                )
                first = False
    bottom = (0.1 if ncols > 1 else 0.15) / nrows
    fig.subplots_adjust(left=0.02, right=0.96, bottom=bottom, top=1 - 0.06 / nrows, wspace=0.15, hspace=0.12)
    return fig


def plot_designs(path, designs, units="problem units") -> None:
    _save(design_figure(designs, units), path)


def result_design_panels(result: Result) -> list:
    """One row per design (initial, final): its pose 1, then its worst pose if that is another;
    one row of designs side by side when pose 1 is every design's worst."""
    tags = [
        t
        for t in ("initial", "final")
        if isinstance(getattr(result.poses[0], t), PoseDesign)
        or any(isinstance(getattr(p, t), PoseDesign) for p in result.poses)
    ]
    worst = result.objective.worst_pose or {}

    def panel(tag, k, label):
        rec = getattr(result.poses[k], tag)
        if not isinstance(rec, PoseDesign):
            return None
        m = rec.selected
        return (
            f"{tag} design, {label} (objective {m.objective:.4g})",
            m.joint_centres.base,
            m.joint_centres.platform,
            m.platform_point,
        )

    rows = []
    for t in tags:
        row = [panel(t, 0, "pose 1")]
        w = worst.get(t)
        if w is not None and w.pose != 1:
            row.append(panel(t, w.pose - 1, f"worst pose {w.pose}"))
        rows.append(row)
    if all(len(row) == 1 for row in rows):  # pose 1 is the worst everywhere: the designs side by side
        rows = [[row[0] for row in rows]]
    return rows


def plot_result_designs(path, result: Result) -> None:
    """The selected mode at pose 1 and at the worst pose, initial and final design."""
    _save(design_figure(result_design_panels(result), result.units), path)


# ----------------------------------------------------------------------------- history


def history_figure(history, title):
    fig = _figure(figsize=(10, 4))
    ax = fig.subplots(1, 2)
    obj = np.asarray(history.get("obj", []), float)
    it = np.arange(len(obj))
    ax[0].plot(it, obj, "o-", ms=3)
    finite = obj[np.isfinite(obj)]
    if finite.size and np.all(finite > 0):
        ax[0].set_yscale("log")
        ax[0].set_ylabel("objective t (epigraph), log scale", fontsize=FONT + 1)
    else:  # zero or negative iterates: symmetric log, linear within the smallest nonzero magnitude
        nz = np.abs(finite[finite != 0])
        ax[0].set_yscale("symlog", linthresh=float(nz.min()) if nz.size else 1.0)
        ax[0].set_ylabel("objective t (epigraph), symlog scale", fontsize=FONT + 1)
    ax[0].set_xlabel("IPOPT iteration", fontsize=FONT + 1)
    ax[0].grid(True, which="both", alpha=0.4)
    ax[0].set_title("objective", fontsize=FONT + 1)
    for key, lab in (("inf_pr", "constraint violation (inf_pr)"), ("inf_du", "dual infeasibility (inf_du)")):
        vals = np.maximum(np.asarray(history.get(key, []), float), 1e-17)
        ax[1].semilogy(np.arange(len(vals)), vals, "o-", ms=3, label=lab)
    ax[1].set_xlabel("IPOPT iteration", fontsize=FONT + 1)
    ax[1].set_ylabel("infeasibility, log scale", fontsize=FONT + 1)
    ax[1].set_title("constraint violation and dual infeasibility", fontsize=FONT + 1)
    ax[1].legend(fontsize=FONT)
    ax[1].grid(True, which="both", alpha=0.4)
    for a in ax:
        a.tick_params(labelsize=FONT)
    fig.suptitle(title, fontsize=FONT + 2)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.13, top=0.85, wspace=0.28)
    return fig


def plot_history(path, history, title) -> None:
    _save(history_figure(history, title), path)


# ----------------------------------------------------------------------------- accuracy maps


def accuracy_grids(result: Result, tag: str) -> dict:
    """Per (x, y) cell of the workspace: the worst value over every pose at that (x, y),
    all z and all orientations.  Returns ``xs``, ``ys`` (sorted cell coordinates),
    ``position`` (max over the cell of max(error bound X, Y, Z)), ``condition`` (max
    cond(J)), ``count`` (poses per cell) and ``singular`` (cells holding a singular pose),
    each grid indexed [y, x]."""
    assert result.accuracy is not None  # drawn only for a result with accuracy
    acc = result.accuracy[tag]
    pts = np.array([r.point for r in acc.poses], float).reshape(-1, 3)
    singular_pts = []
    for k in acc.singular_poses or []:
        rec = getattr(result.poses[k - 1], tag, None)
        if isinstance(rec, SingularPose):
            singular_pts.append(np.asarray(rec.point, float))
    allxy = np.vstack([pts[:, :2]] + [p[None, :2] for p in singular_pts])
    xs, ys = np.unique(np.round(allxy[:, 0], 9)), np.unique(np.round(allxy[:, 1], 9))
    shape = (len(ys), len(xs))
    position, condition = np.full(shape, np.nan), np.full(shape, np.nan)
    count, singular = np.zeros(shape, int), np.zeros(shape, bool)

    def cells(p):  # (row, column) indices of points p (n, >= 2), as xs and ys were rounded
        p = np.asarray(p, float).reshape(-1, 3)
        return np.searchsorted(ys, np.round(p[:, 1], 9)), np.searchsorted(xs, np.round(p[:, 0], 9))

    # one pass in NumPy over the poses (a 15,625-pose grid: no Python loop per pose)
    ij = cells(pts)
    np.fmax.at(position, ij, np.array([np.max(r.error_bound[:3]) for r in acc.poses], float).reshape(-1))
    np.fmax.at(condition, ij, np.array([r.jacobian_condition for r in acc.poses], float).reshape(-1))
    np.add.at(count, ij, 1)
    if singular_pts:
        ij = cells(np.array(singular_pts))
        singular[ij] = True
        np.add.at(count, ij, 1)
    return {"xs": xs, "ys": ys, "position": position, "condition": condition, "count": count, "singular": singular}


def cell_edges(centres, other=None) -> np.ndarray:
    """Edges of the heat map's cells around sorted ``centres``: half-way between neighbours
    and, outside, the first and last centre themselves, so the map covers the workspace's
    grid and no more (a border cell is half a cell).  A single centre gets a cell of a tenth
    of the ``other`` axis's extent (1 when that is a single value too)."""
    c = np.asarray(centres, float)
    if len(c) > 1:
        return np.concatenate([[c[0]], (c[1:] + c[:-1]) / 2, [c[-1]]])
    span = float(np.ptp(other)) if other is not None and len(other) > 1 else 0.0
    half = span / 20 if span > 0 else 0.5
    return np.array([c[0] - half, c[0] + half])


def accuracy_data(result: Result, tag: str) -> dict:
    """What :func:`accuracy_figure` draws, small (the cells, not the poses): a figure worker
    gets this instead of the whole result (a 15,625-pose grid's result pickles to 35 MB)."""
    g = accuracy_grids(result, tag)
    assert result.accuracy is not None
    acc = result.accuracy[tag]
    orientations = set()
    for r in acc.poses:
        rec = getattr(result.poses[r.pose - 1], tag)
        if isinstance(rec, PoseDesign):
            e = rec.selected.euler
            orientations.add(tuple(np.round([e.phi, e.psi, e.theta], 9)))
    qu = result.actuator_units if result.actuator_units is not None else result.units
    return {
        **g,
        "units": result.units,
        "zs": np.unique(np.round([r.point[2] for r in acc.poses], 9)),
        "n_orient": len(orientations),
        "dq": f"{acc.actuator_resolution:g} {qu}".strip(),
        "n_regular": len(acc.poses),
        "n_singular": len(acc.singular_poses or []),
        "box": result.workspace_box is not None,
    }


def accuracy_figure(result: Result, tag: str, title: str):
    return accuracy_data_figure(accuracy_data(result, tag), title)


def accuracy_data_figure(g: dict, title: str):
    """The heat maps of :func:`accuracy_data`'s cells."""
    xs, ys, u, zs, n_orient, dq = g["xs"], g["ys"], g["units"], g["zs"], g["n_orient"], g["dq"]
    fields = [
        (
            g["position"],
            f"worst-case position error for an actuator count dq = {dq}",
            f"platform error per actuator count (max of X, Y, Z) [{u}]",
        ),
        (np.log10(g["condition"]), "condition number of the platform Jacobian", "log10 cond(J) [-]"),
    ]
    fig = _figure(figsize=(5.6 * len(fields), 4.8))
    axes = np.atleast_1d(fig.subplots(1, len(fields)))
    filled = np.isfinite(g["position"]).sum()
    box = g["box"]  # a continuous box: its pose set is a sample, not a grid
    as_grid = filled >= 0.5 * g["position"].size and not box
    for ax, (grid, label, bar) in zip(axes, fields):
        if as_grid:  # cells around the grid points, clipped to the grid: the map is the workspace
            ex, ey = cell_edges(xs, ys), cell_edges(ys, xs)
            im = ax.pcolormesh(ex, ey, np.ma.masked_invalid(grid), cmap="viridis", shading="flat")
            ax.scatter(*np.meshgrid(xs, ys), s=4, color="white", edgecolors="none", clip_on=False)
            ax.set_xlim(ex[0], ex[-1])
            ax.set_ylim(ey[0], ey[-1])
        else:  # a trajectory, not a grid: one dot per (x, y)
            jj, ii = np.nonzero(np.isfinite(grid))
            im = ax.scatter(xs[ii], ys[jj], c=grid[jj, ii], cmap="viridis", s=30)
        cb = fig.colorbar(im, ax=ax)
        cb.set_label(bar, fontsize=FONT)
        cb.ax.tick_params(labelsize=FONT - 1)
        jj, ii = np.nonzero(g["singular"])
        if len(ii):
            ax.scatter(xs[ii], ys[jj], marker="x", s=60, color=POINT_COLOUR)
            label += "\n(red x: the cell holds a singular pose, worst = infinite)"
        ax.set_xlabel(f"X [{u}]", fontsize=FONT)
        ax.set_ylabel(f"Y [{u}]", fontsize=FONT)
        ax.tick_params(labelsize=FONT - 1)
        ax.set_title(label, fontsize=FONT + 1)
    zpart = f"z in [{zs.min():g}, {zs.max():g}] ({len(zs)} levels)" if len(zs) > 1 else f"z = {zs[0]:g}"
    head = (
        f"{title}: per (x, y) of the box's pose set (its centre and corners and the poses the exchange added), "
        "the worst over those poses only,\nnot over the whole box (region.png: the certified worst over every z "
        "and orientation of the box); "
        if box
        else f"{title}: per (x, y) cell the WORST over all z and all orientations\n"
    )
    fig.suptitle(
        head
        + f"{zpart}, {n_orient} orientation(s), {g['n_regular']} regular poses"
        + (f", {g['n_singular']} singular" if g["n_singular"] else ""),
        fontsize=FONT + 1,
    )
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.11, top=0.78 if box else 0.83, wspace=0.3)
    return fig


def plot_accuracy(path, result: Result, tag: str, title: str) -> None:
    """Heat maps of ``result.accuracy[tag]``: worst over z and orientation per (x, y) cell (on a
    box workspace: dots, the worst over its pose set's poses at each (x, y), said in the title)."""
    _save(accuracy_figure(result, tag, title), path)


def plot_accuracy_data(path, data: dict, title: str) -> None:
    """:func:`plot_accuracy` from :func:`accuracy_data` (what a figure worker is sent)."""
    _save(accuracy_data_figure(data, title), path)
