"""The error budget of tolerances in words and pictures: report.md's "Error budget" section and
precision.png (the record itself is computed by :mod:`casadi_pm.results.precision`)."""

from __future__ import annotations

import numpy as np

from ..results.precision import MC_FAILED_WARN, mc_lost_most
from .plots import FONT, _figure, _save

# ----------------------------------------------------------------------------- report.md


def _g(v) -> str:
    return f"{v:.3g}"


def _lost_note(mc) -> str:
    if not mc_lost_most(mc):
        return ""
    return (
        f" (more than {100 * MC_FAILED_WARN:g} %: every figure below is over the {mc.samples} machines that "
        f"assembled only, a biased sample; see the warnings)"
    )


def _actuator_unit(result) -> str:
    return result.actuator_units if result.actuator_units is not None else result.units


def report_lines(result) -> list:
    """The "Error budget" section of report.md (nothing without a precision section)."""
    if not result.precision:
        return []
    u = result.units
    first = next(iter(result.precision.values()))
    lines = [
        "## Error budget",
        "",
        f"Geometric tolerances ({first.distribution}; {len(first.tolerances)} uncertain constants) and an actuator "
        f"resolution of {first.actuator_resolution:g} {_actuator_unit(result)}, to first order (sensitivities "
        f"by the implicit-function theorem).  Worst case: sum |dX/dp| tol; 3 sigma: from the covariance.  "
        f"Position in {u}, rotation "
        f"(rx, ry, rz: small-rotation vector) in rad; each axis at its worst pose.",
        "",
        "| design | axis | pose | worst case | geometric | actuator | 3 sigma | top contributors (share) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for tag, pr in result.precision.items():
        by_pose = {r.pose: r for r in pr.poses}
        for ax, w in pr.worst_pose.items():
            r = by_pose[w.pose]
            top = ", ".join(f"{c.name} {100 * c.share:.0f} %" for c in pr.contributors[ax][:3])
            lines.append(
                f"| {tag} | {ax} | {w.pose} | {_g(r.worst_case[ax])} | {_g(r.worst_case_geometric[ax])} | "
                f"{_g(r.worst_case_actuator[ax])} | {_g(r.three_sigma[ax])} | {top} |"
            )
    lines.append("")
    for tag, pr in result.precision.items():
        for ax, shares in pr.class_shares.items():
            parts = ", ".join(f"{cls} {100 * s:.0f} %" for cls, s in shares.items())
            lines.append(f"- {tag} design, {ax} at pose {pr.worst_pose[ax].pose}: {parts}")
    lines.append("")
    for tag, pr in result.precision.items():
        for mc in pr.monte_carlo:
            lost = (f", {mc.failed} did not assemble" if mc.failed else "") + _lost_note(mc)
            lines += [
                f"Monte Carlo, {tag} design, pose {mc.pose}: {mc.samples + mc.failed} seeded samples "
                f"(seed {mc.seed}) of the exact kinematics{lost}:",
                "",
                "| axis | MC std | linear sigma | std / sigma - 1 | nonlinearity | MC max abs | worst case | "
                "exact at worst vertex / worst case - 1 |",
                "|---|---|---|---|---|---|---|---|",
            ]
            for ax in mc.std:
                lines.append(
                    f"| {ax} | {_g(mc.std[ax])} | {_g(mc.linear_sigma[ax])} | {100 * mc.std_rel_error[ax]:+.2f} % | "
                    f"{100 * mc.nonlinearity[ax]:.2g} % | {_g(mc.max_abs[ax])} | {_g(mc.worst_case[ax])} | "
                    f"{100 * mc.vertex_rel_error[ax]:+.2g} % |"
                )
            lines += [
                "",
                "nonlinearity: rms of (exact - first-order prediction) on the same samples over the linear sigma; "
                "the std ratio also carries the sampling error, about 1/sqrt(2N).",
                "",
            ]
    return lines


# ----------------------------------------------------------------------------- precision.png


def precision_grid(pr):
    """(xs, ys, grid[y, x]) of the largest position worst case per (x, y) cell, the WORST over
    every z and orientation there (as the accuracy maps), or None when the poses' (x, y)
    do not fill at least half of a grid."""
    pts = np.array([r.point for r in pr.poses], float).reshape(-1, 3)
    vals = np.array([max(r.worst_case[a] for a in ("X", "Y", "Z")) for r in pr.poses])
    xs, ys = np.unique(np.round(pts[:, 0], 9)), np.unique(np.round(pts[:, 1], 9))
    grid = np.full((len(ys), len(xs)), np.nan)
    for p, v in zip(pts, vals):
        ij = np.searchsorted(ys, round(float(p[1]), 9)), np.searchsorted(xs, round(float(p[0]), 9))
        grid[ij] = np.fmax(grid[ij], v)
    if len(xs) < 2 or len(ys) < 2 or np.isfinite(grid).sum() < 0.5 * grid.size:
        return None
    return xs, ys, grid


def precision_figure(result, title: str):
    """Per design: the contributors of the largest position worst case at its pose (share of
    the worst case and of the variance), and a heat map of the worst case over the workspace
    (or, without a grid, the worst case per pose)."""
    tags = list(result.precision)
    fig = _figure(figsize=(11.5, 4.2 * len(tags)))
    axes = np.atleast_2d(fig.subplots(len(tags), 2))
    u = result.units
    for row, tag in zip(axes, tags):
        pr = result.precision[tag]
        ax_name = max(("X", "Y", "Z"), key=lambda a: pr.worst_pose[a].value)
        w = pr.worst_pose[ax_name]
        cons = pr.contributors[ax_name]
        ax = row[0]
        y = np.arange(len(cons))
        ax.barh(y - 0.2, [100 * c.share for c in cons], height=0.4, label="share of worst case")
        ax.barh(y + 0.2, [100 * c.variance_share for c in cons], height=0.4, label="share of variance")
        ax.set_yticks(y, [c.name for c in cons], fontsize=FONT - 1)
        ax.invert_yaxis()
        ax.set_xlabel("%", fontsize=FONT)
        ax.tick_params(labelsize=FONT - 1)
        ax.legend(fontsize=FONT - 1, loc="lower right")
        ax.set_title(
            f"{tag} design: contributors to {ax_name}\nat pose {w.pose} (worst case {w.value:.3g} {u})",
            fontsize=FONT + 1,
        )
        ax = row[1]
        g = precision_grid(pr)
        if g is not None:
            xs, ys, grid = g
            dx, dy = (xs[1] - xs[0]) / 2, (ys[1] - ys[0]) / 2
            im = ax.imshow(
                grid,
                origin="lower",
                aspect="auto",
                cmap="viridis",
                extent=[xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy],
            )
            cb = fig.colorbar(im, ax=ax)
            cb.set_label(f"max(worst case X, Y, Z) [{u}]", fontsize=FONT)
            cb.ax.tick_params(labelsize=FONT - 1)
            ax.set_xlabel(f"X [{u}]", fontsize=FONT)
            ax.set_ylabel(f"Y [{u}]", fontsize=FONT)
            ax.set_title("worst-case position error\nper (x, y) the WORST over z and orientations", fontsize=FONT + 1)
        else:
            k = [r.pose for r in pr.poses]
            for a in ("X", "Y", "Z"):
                ax.plot(k, [r.worst_case[a] for r in pr.poses], marker="o", ms=3, label=f"worst case {a}")
                ax.plot(k, [r.three_sigma[a] for r in pr.poses], ls="--", lw=0.8, label=f"3 sigma {a}")
            ax.set_xlabel("pose", fontsize=FONT)
            ax.set_ylabel(f"error [{u}]", fontsize=FONT)
            ax.legend(fontsize=FONT - 2, ncol=2)
            ax.set_title("position error budget per pose", fontsize=FONT + 1)
        ax.tick_params(labelsize=FONT - 1)
    fig.suptitle(f"{title}: error budget of the tolerances and the actuator resolution", fontsize=FONT + 2)
    fig.subplots_adjust(left=0.2, right=0.96, bottom=0.1, top=0.88, wspace=0.35, hspace=0.45)
    return fig


def plot_precision(path, result, title: str) -> None:
    _save(precision_figure(result, title), path)
