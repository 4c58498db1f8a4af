"""Aggregation of a global search: the distinct local optima among the tasks (clustered
by design distance in the design box and by objective), ranked best first with how many
tasks reached each; the ``search`` section of result.json (:class:`SearchSummary`);
``search.png`` (sorted objectives of every task, and where the optima sit in the box)
and ``search.md`` (the top optima)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from ..results.types import Record
from .tasks import StartPlan, TaskRecord

DESIGN_TOL = 1e-3  # two optima are one when every design variable agrees to this fraction of its range
OBJECTIVE_TOL = 1e-6  # ... and the objectives agree to this, relative (of the larger |objective|)
BOUND_TOL = 1e-6  # an optimum's design value this close to a bound (share of the range) is on it


def same_objective(a: float, b: float, objective_tol: float = OBJECTIVE_TOL) -> bool:
    """The distinctness rule's objective test, relative at every scale: an absolute floor
    (the rule before: absolute below 1) would join optima 1e-6 apart in an objective of
    size 1e-5, and the same problem in other units would cluster otherwise."""
    return abs(a - b) <= objective_tol * max(abs(a), abs(b))


@dataclass(repr=False)
class Optimum(Record):
    rank: int  # 1 = best
    objective: float
    design: Dict[str, float]
    tasks: int  # how many tasks reached it
    members: List[List[int]]  # [start, mode] of each
    best_task: List[int]  # [start, mode] of the member with the lowest objective
    # of the members, those stopped in its basin before converging (search/basin.py)
    in_basin: List[List[int]] = field(default_factory=list)
    # design variables on a bound (within BOUND_TOL of its range): "name lower" / "name upper"
    on_bounds: List[str] = field(default_factory=list)


@dataclass(repr=False)
class StartSummary(Record):
    start: int
    design: Dict[str, float]
    modes_found: int
    tasks: int
    reason: Optional[str] = None  # why no task ran from this start (no assembly, ...)
    skipped: int = 0  # its tasks skipped by the order and skip rule (search/mlsl.py)


@dataclass(repr=False)
class SearchSummary(Record):
    starts: int
    seed: int
    modes_per_start: Optional[int]
    engine: str
    workers: int
    tasks_run: int
    tasks_succeeded: int
    tasks_failed: int  # not converged, the stopped over budget included, the stopped in a basin not
    starts_without_assembly: int
    design_tol: float
    objective_tol: float
    optima: List[Optimum]
    final: str  # how the run's final design was obtained
    wall_s: float
    tasks_per_second: float
    start_records: List[StartSummary]
    tasks: List[TaskRecord]
    notes: List[str]
    # with way_in: one record per start without assembly, solved from its least-squares configuration;
    # success = it reached a design that assembles (kept out of the optima: its mode is not enumerated)
    way_in: Optional[List[TaskRecord]] = field(default=None, metadata={"omit_none": True})
    # why the engine stopped before every task finished (a lost scheduler, tasks Dask gave up on);
    # the counts and optima then cover the tasks finished until then only
    incomplete: Optional[str] = field(default=None, metadata={"omit_none": True})
    tasks_stopped: int = 0  # stopped over budget (search/budget.py), counted in tasks_failed too
    tasks_in_basins: int = 0  # stopped in a known optimum's basin (search/basin.py), counted for that optimum
    budget: str = ""  # the budget rule, in words
    # where the search's wall went: the engine's cluster_start_s, tasks_s, close_s (engine.EngineRun)
    # and final_rerun_s (the best task's re-run with the full analysis, driver.final_result)
    timing: Optional[dict] = field(default=None, metadata={"omit_none": True})
    tasks_skipped: int = 0  # not run (search/mlsl.py: near a better start that converged), in ``skipped``
    skipped: List[TaskRecord] = field(default_factory=list)  # their records, each with its reason
    mlsl: str = ""  # the order and skip rule, in words


def cluster_optima(problem, tasks: List[TaskRecord], design_tol=DESIGN_TOL, objective_tol=OBJECTIVE_TOL):
    """Distinct optima among the successful ``tasks`` (sets ``task.optimum``), best first."""
    lo = np.array([d.lower for d in problem.design], float)
    width = np.array([d.upper - d.lower for d in problem.design], float)
    width[width <= 0] = 1.0
    names = [d.name for d in problem.design]
    ok = sorted(
        (t for t in tasks if t.success and t.objective is not None and t.final_design),
        key=lambda t: (t.objective, t.start, t.mode),
    )
    groups: List[dict] = []
    for t in ok:
        assert t.final_design is not None and t.objective is not None  # the filter above
        x = (np.array([t.final_design[n] for n in names]) - lo) / width
        for g in groups:
            close_obj = same_objective(t.objective, g["objective"], objective_tol)
            if close_obj and np.max(np.abs(x - g["x"])) <= design_tol:
                g["members"].append(t)
                break
        else:
            groups.append({"x": x, "objective": t.objective, "members": [t]})
    # a task stopped in a known optimum's basin (search/basin.py) counts for that optimum
    owner: Dict[tuple, dict] = {(t.start, t.mode): g for g in groups for t in g["members"]}
    for t in tasks:
        basin = getattr(t, "basin", None)
        if basin is not None and tuple(basin) in owner:
            owner[tuple(basin)].setdefault("basin", []).append(t)
    optima = []
    for rank, g in enumerate(groups, start=1):
        best = g["members"][0]
        for t in g["members"] + g.get("basin", []):
            t.optimum = rank - 1
        optima.append(
            Optimum(
                rank,
                float(best.objective),
                dict(best.final_design),
                len(g["members"]) + len(g.get("basin", [])),
                sorted([t.start, t.mode] for t in g["members"] + g.get("basin", [])),
                [best.start, best.mode],
                sorted([t.start, t.mode] for t in g.get("basin", [])),
                _on_bounds(problem, best.final_design),
            )
        )
    return optima


def _on_bounds(problem, design) -> List[str]:
    """The design variables of ``design`` on a bound, as "name lower|upper" (the trials' search
    optima on a bound were unmarked in search.md)."""
    out = []
    for d in problem.design:
        span = d.upper - d.lower
        tol = BOUND_TOL * (span if np.isfinite(span) and span > 0 else max(abs(design[d.name]), 1.0))
        for side, b in (("lower", d.lower), ("upper", d.upper)):
            if np.isfinite(b) and abs(design[d.name] - b) <= tol:
                out.append(f"{d.name} {side}")
    return out


def start_records(plans: List[StartPlan], tasks: List[TaskRecord], skipped=()) -> List[StartSummary]:
    counts: Dict[int, int] = {}
    for t in tasks:
        counts[t.start] = counts.get(t.start, 0) + 1
    skips: Dict[int, int] = {}
    for t in skipped:
        skips[t.start] = skips.get(t.start, 0) + 1
    return [
        StartSummary(p.start, p.design, p.modes_found, counts.get(p.start, 0), p.reason, skips.get(p.start, 0))
        for p in plans
    ]


def _bound_mark(optimum, name) -> str:
    sides = [b.split()[-1] for b in optimum.on_bounds if b.rsplit(" ", 1)[0] == name]
    return f" (on its {sides[0]} bound)" if sides else ""


def render_markdown(summary: SearchSummary, problem_name: str, top: int = 10) -> str:
    s = summary
    lines = [
        f"# Global design search: {problem_name}",
        "",
        f"{s.starts} starts (seed {s.seed}; start 0 is the file's initial design, the others scrambled Sobol "
        f"points in the design box), modes per start: {s.modes_per_start or 'all'}; engine: {s.engine}, "
        f"{s.workers} workers.",
        "",
        f"{s.tasks_run} tasks (start, assembly mode): {s.tasks_succeeded} converged, {s.tasks_in_basins} stopped "
        f"in the basin of an optimum already found (counted for it), {s.tasks_failed} failed or not converged "
        f"({s.tasks_stopped} of them stopped over budget); {s.tasks_skipped} not run (skipped near a better "
        f"start that converged); {s.starts_without_assembly} starts "
        f"without assembly.  {len(s.optima)} distinct local optima (design within {s.design_tol:g} of the box, "
        f"objective within {s.objective_tol:g} relative).  "
        f"Wall time {s.wall_s:.1f} s, {s.tasks_per_second:.3f} tasks/s.",
        "",
        f"Final design: {s.final}.",
        "",
    ]
    if s.budget:
        lines += [f"Budget: {s.budget}.", ""]
    if s.mlsl:
        lines += [f"Order and skip rule: {s.mlsl}.", ""]
    if s.incomplete:
        lines[2:2] = [f"**Incomplete search**: {s.incomplete}.", ""]
    if s.optima:
        names = list(s.optima[0].design)
        lines += [
            "| rank | objective | tasks | best task (start, mode) | " + " | ".join(names) + " |",
            "|---" * (4 + len(names)) + "|",
        ]
        for o in s.optima[:top]:
            lines.append(
                f"| {o.rank} | {o.objective:.7g} | {o.tasks} | {tuple(o.best_task)} | "
                + " | ".join(f"{o.design[n]:.6g}" + _bound_mark(o, n) for n in names)
                + " |"
            )
        lines.append("")
    if s.way_in:
        lines += ["Ways in (starts without assembly, the NLP from the least-squares configuration):", ""]
        lines += [
            f"- start {t.start}: {t.status or '-'}, "
            + (
                f"reached an assemblable design, objective {t.objective:.7g}"
                if t.success
                else f"no assemblable design ({t.error or 'not converged'})"
            )
            for t in s.way_in
        ]
        lines.append("")
    bad = [r for r in s.start_records if r.reason]
    if bad:
        lines += ["Starts without a task:", ""] + [f"- start {r.start}: {r.reason}" for r in bad] + [""]
    in_basin = [t for t in s.tasks if getattr(t, "basin", None) is not None]
    if in_basin:
        lines += ["Tasks stopped in the basin of an optimum already found (counted for it):", ""]
        lines += [f"- start {t.start} mode {t.mode}: {t.stopped}" for t in in_basin]
        lines.append("")
    if s.skipped:
        optimum = {(t.start, t.mode): t.optimum for t in s.tasks}
        lines += ["Tasks not run (skipped near a better start that converged; not counted for any optimum):", ""]
        lines += [f"- start {t.start} mode {t.mode}: {t.skipped}{_optimum_of(optimum, t.near)}" for t in s.skipped]
        lines.append("")
    failed = [t for t in s.tasks if not t.success and getattr(t, "basin", None) is None]
    if failed:
        lines += ["Tasks that failed or did not converge:", ""]
        lines += [
            f"- start {t.start} mode {t.mode}: {t.status or '-'}; {t.stopped or t.error or ''}".rstrip("; ")
            for t in failed
        ]
        lines.append("")
    return "\n".join(lines)


def _optimum_of(optimum: dict, near) -> str:
    """`` (to optimum 2)``: where the better start of a skipped task went."""
    k = optimum.get(tuple(near)) if near else None
    return "" if k is None else f" (to optimum {k + 1})"


def _padded(var, frac=0.04):
    """Axis limits of a design variable's box with a margin: optima often sit on a bound."""
    pad = frac * (var.upper - var.lower) or 0.5
    return var.lower - pad, var.upper + pad


def design_labels(problem) -> List[str]:
    """``platform_radius [mm]``, ``base_spacing [rad]``: each design variable with the unit
    the file writes it in (its dimension as the scaling reads it; the bare name where the
    mechanism reads it as both or not at all)."""
    from ..design.scaling import LENGTH, MixedDimension, dimensions

    u = problem.units
    try:
        dims = dimensions(problem)
    except MixedDimension:
        dims = {}
    out = []
    for d in problem.design:
        e = dims.get(d.name)
        out.append(d.name if e is None else f"{d.name} [{u.length if e == LENGTH else u.angle}]")
    return out


def objective_label(problem) -> str:
    """The objective axis: what max |e_j| is, with its unit where the file's units give it."""
    from ..design.scaling import ANGLE, MixedDimension, dimensions

    o, u = problem.objective, problem.units
    if o.kind == "force":
        return "objective: max driving force |F_i| (the load's units)"
    if o.kind == "robust":
        return "objective: worst-case error bound"
    if o.kind == "dynamic_force":
        return "objective: max dynamic leg force |f_i| [N]"
    if o.kind == "compliance":
        return f"objective: max deflection under load [{u.length}]"
    try:
        dims = {dimensions(problem)[n] for n in problem.actuators}
    except (MixedDimension, KeyError):
        dims = set()
    unit = ""
    if dims == {ANGLE}:  # per radian whatever the file's angle unit: the Jacobian is taken in rad
        unit = f" [{u.length}/rad]"
    elif dims and ANGLE not in dims:
        unit = f" [{u.length}/{u.length}]"
    return f"objective: max |dX/dq|{unit}"


def _objective_axis(ax, objs) -> None:
    """Log scale over a spread of objectives; over one optimum's rounding noise (every task
    within the objective rule) a linear axis of +-1 % with plain tick labels, so the noise
    does not fill the axis (it did: seven ticks all reading 1.25394)."""
    from matplotlib.ticker import ScalarFormatter

    if not objs:
        return
    lo, hi = min(objs), max(objs)
    if same_objective(lo, hi, 1e-3):
        mid = 0.5 * (lo + hi)
        pad = 0.01 * abs(mid) or 1.0
        ax.set_ylim(mid - pad, mid + pad)
        fmt = ScalarFormatter(useOffset=False)
        fmt.set_scientific(False)
        ax.yaxis.set_major_formatter(fmt)
    elif lo > 0:
        ax.set_yscale("log")


def plot_search(path, summary: SearchSummary, problem, title: str = "") -> None:
    """Sorted objectives of every task (optima marked), and the optima in the design box
    (first two design variables, or the one against the objective)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..output.plots import save_png

    fig = Figure(figsize=(11, 4.5))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    objs = sorted(t.objective for t in summary.tasks if t.success and t.objective is not None)
    ax1.plot(range(1, len(objs) + 1), objs, "o-", ms=4, label="converged tasks")
    for o in summary.optima:
        ax1.axhline(o.objective, color="0.7", lw=0.6, zorder=0)
    obj_label = objective_label(problem)
    ax1.set_xlabel("converged task, sorted by objective")
    ax1.set_ylabel(obj_label)
    n_opt = len(summary.optima)
    ax1.set_title(f"{len(objs)} converged of {summary.tasks_run} tasks, {n_opt} optim{'um' if n_opt == 1 else 'a'}")
    _objective_axis(ax1, objs)
    names = [d.name for d in problem.design]
    labels = design_labels(problem)
    d = problem.design
    starts = np.array([[r.design[n] for n in names] for r in summary.start_records if r.design])
    opt = (
        np.array([[o.design[n] for n in names] for o in summary.optima])
        if summary.optima
        else np.zeros((0, len(names)))
    )
    if len(names) >= 2:
        if len(starts):
            ax2.scatter(starts[:, 0], starts[:, 1], marker="x", c="0.5", label="starts")
        if len(opt):
            sc = ax2.scatter(
                opt[:, 0],
                opt[:, 1],
                c=[o.objective for o in summary.optima],
                s=[30 + 15 * o.tasks for o in summary.optima],
                cmap="viridis_r",
                edgecolors="k",
                label="optima",
            )
            fig.colorbar(sc, ax=ax2, label=obj_label)
            ax2.annotate("best", opt[0, :2])
        ax2.set_xlim(*_padded(d[0]))
        ax2.set_ylim(*_padded(d[1]))
        ax2.set_xlabel(labels[0])
        ax2.set_ylabel(labels[1])
    else:
        if len(opt):
            ax2.scatter(opt[:, 0], [o.objective for o in summary.optima], edgecolors="k", label="optima")
        ax2.set_xlim(*_padded(d[0]))
        ax2.set_xlabel(labels[0])
        ax2.set_ylabel(obj_label)
    ax2.set_title("design box" + (f" ({names[0]}, {names[1]})" if len(names) >= 2 else ""))
    ax2.legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_png(fig, path, dpi=110)


def summary_lines(summary, top: int = 5) -> List[str]:
    """What the command line prints about a search."""
    s = summary
    lines = [
        f"search: {s.starts} starts (seed {s.seed}), {s.tasks_run} tasks on {s.engine}: {s.tasks_succeeded} "
        f"converged, {s.tasks_in_basins} stopped in a known optimum's basin, {s.tasks_failed} failed, "
        f"{s.tasks_skipped} skipped near a better start, "
        f"{s.starts_without_assembly} starts without assembly; "
        f"{len(s.optima)} distinct optima ({s.wall_s:.1f} s, {s.tasks_per_second:.3g} tasks/s)"
    ]
    for o in s.optima[:top]:
        design = ", ".join(f"{k} {v:.6g}" for k, v in o.design.items())
        lines.append(f"  #{o.rank} objective {o.objective:.7g} reached by {o.tasks} tasks: {design}")
    lines.append(f"final design: {s.final}")
    if s.incomplete:
        lines.append(f"search incomplete: {s.incomplete}")
    lines += [f"note: {n}" for n in s.notes]
    return lines
