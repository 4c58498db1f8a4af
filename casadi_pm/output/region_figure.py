"""region.png: the accuracy map over a workspace box, from its certificate (certify/region_map.py).

Two heat maps over (x, y) in the box's x and y range, each cell the worst objective entry over
every z and every orientation of the box: on the left a value some pose of the cell certainly
reaches, on the right the certified upper bound over the cell (nowhere in the cell's slab is
the entry larger); the two differ by at most the map's ``map_rtol`` in every cell the budget
completed (said in the title). Cells without a finite value (A not proved regular there, or
the budget cut short) are hatched.
"""

from __future__ import annotations

import numpy as np

from ..results.types import Result
from .plots import FONT, _figure, _save


def region_map_of(result: Result):
    """The certificate's region map of ``result`` (its workspace box), or None."""
    section = result.workspace_box.certificate if result.workspace_box is not None else None
    return section.region_map if section is not None and section.computed else None


def _grid(rows) -> np.ndarray:
    return np.array([[np.nan if v is None else float(v) for v in row] for row in rows], float)


def region_figure(result: Result, title: str):
    rmap = region_map_of(result)
    if rmap is None:
        raise ValueError("region_figure: the result has no certificate region map (a workspace box's certificate)")
    ex, ey = np.asarray(rmap["x_edges"], float), np.asarray(rmap["y_edges"], float)
    if ex[-1] == ex[0]:  # a fixed coordinate: a thin band around it
        ex = ex[0] + np.array([-0.5, 0.5]) * max(float(np.ptp(ey)) / 10, 1e-9)
    if ey[-1] == ey[0]:
        ey = ey[0] + np.array([-0.5, 0.5]) * max(float(np.ptp(ex)) / 10, 1e-9)
    cert, samp = _grid(rmap["certified"]), _grid(rmap["reached"])
    finite = np.concatenate([cert[np.isfinite(cert)], samp[np.isfinite(samp)]])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    u = result.units
    panels = [
        (samp, "a value a pose of the cell reaches (lower bound)"),
        (cert, "certified upper bound over the cell (interval boxes)"),
    ]
    fig = _figure(figsize=(11.2, 4.8))
    axes = fig.subplots(1, 2)
    for ax, (grid, label) in zip(axes, panels):
        im = ax.pcolormesh(ex, ey, np.ma.masked_invalid(grid), cmap="viridis", vmin=vmin, vmax=vmax, shading="flat")
        jj, ii = np.nonzero(~np.isfinite(grid))
        for j, i in zip(jj, ii):
            ax.fill_between([ex[i], ex[i + 1]], ey[j], ey[j + 1], hatch="xx", facecolor="none", edgecolor="grey")
        cb = fig.colorbar(im, ax=ax)
        cb.set_label("max |objective entry| over the cell's slab", fontsize=FONT)
        cb.ax.tick_params(labelsize=FONT - 1)
        ax.set_xlabel(f"X [{u}]", fontsize=FONT)
        ax.set_ylabel(f"Y [{u}]", fontsize=FONT)
        ax.tick_params(labelsize=FONT - 1)
        ax.set_title(label, fontsize=FONT + 1)
    fig.suptitle(
        f"{title}: per (x, y) cell the WORST over every z and orientation of the workspace box\n"
        f"{rmap['cells_within_rtol']} of {rmap['cells']} cells within {rmap['rtol']:g} "
        f"({rmap['boxes']:,} boxes, {rmap['seconds']:.1f} s); largest reached {np.nanmax(samp):.6g}, "
        f"largest bound {np.nanmax(cert):.6g}",
        fontsize=FONT + 1,
    )
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.11, top=0.83, wspace=0.3)
    return fig


def plot_region(path, result: Result, title: str) -> None:
    """region.png of ``result`` (see the module docstring)."""
    _save(region_figure(result, title), path)
