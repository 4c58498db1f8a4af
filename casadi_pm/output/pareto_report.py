"""A Pareto front's record (``pareto`` in result.json), pareto.md and pareto.png.

The front's points come from :mod:`casadi_pm.search.pareto_run`; what is marked on them
(dominated, the knee, non-convex stretches) from :mod:`casadi_pm.design.pareto`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from ..design import pareto as front
from ..results.types import Record

EPSILON_NOTE = (
    "the interior points are epsilon-constraint solves (eps evenly in objective 2); where the front bends "
    "sharply or is not convex, --pareto-method nbi spreads them evenly along the anchors' utopia line instead"
)
NBI_NOTE = (
    "normal boundary intersection: point k's foot is F* + Phi beta_k on the utopia line (b1 from 1 at anchor 1 "
    "to 0 at anchor 2, evenly), t its distance along the quasi-normal n = -Phi e (t < 0: the front lies beyond "
    "the utopia line, away from the utopia point, as on a non-convex stretch); *off normal*: "
    "|Phi beta + t n - (F - F*)| / D2, 0 on the quasi-normal, > 0 where the bound on objective 2 is slack (the "
    "equality relaxed to <=, so the point is at least as good as the one on the normal)"
)


@dataclass(repr=False)
class ParetoFront(Record):
    kinds: List[str]  # [objective 1 (minimised), objective 2 (bounded by eps)(, objective 3 (bounded))]
    units: List[str]  # what each objective's values are, with its unit where known
    points_asked: int
    points: list  # ParetoPoint records, anchor 1 first
    knee: Optional[int]  # index of the knee point, None when there is none
    main: str  # which point the run's main result (objective.final, design.final) is, and how it was solved
    engine: str
    workers: int
    wall_s: float
    method: str = "epsilon constraint: min objective 1 s.t. max |objective-2 entries| <= eps at every pose"
    non_convex: List[int] = field(default_factory=list)  # indices of points above their neighbours' chord
    notes: List[str] = field(default_factory=list)
    incomplete: Optional[str] = field(default=None, metadata={"omit_none": True})


def values_of(points, kinds) -> np.ndarray:
    """(n, len(kinds)) objectives of the points, NaN where a point has none."""
    out = np.full((len(points), len(kinds)), np.nan)
    for i, p in enumerate(points):
        if p.objectives and p.success:
            out[i] = [p.objectives[k] for k in kinds]
    return out


def mark(points, kinds) -> tuple:
    """Set each point's ``dominated``, ``knee`` and ``non_convex``; (knee index or None, non-convex
    indices).  Three objectives: dominance only (the knee and the chords are a two-objective front's)."""
    v = values_of(points, kinds)
    usable = np.all(np.isfinite(v), axis=1)
    for p, d in zip(points, front.dominated(v)):
        p.dominated = bool(d)
    if len(kinds) == 3:
        return None, []
    k = front.knee(v, usable) if len(points) >= 3 else -1
    bumps = front.non_convex(v, usable & ~np.array([p.dominated for p in points]))
    for i in bumps:
        points[i].non_convex = True
    if k >= 0:
        points[k].knee = True
    return (k if k >= 0 else None), bumps


def render_markdown(pf: ParetoFront, problem) -> str:
    k1, k2 = pf.kinds[:2]
    three = len(pf.kinds) == 3
    names = list(problem.design_names)
    lines = [f"# Pareto front: {problem.name}", ""]
    lines += [
        f"- objective {i + 1} ({'minimised' if i == 0 else 'bounded'}): **{k}**, {u}"
        for i, (k, u) in enumerate(zip(pf.kinds, pf.units))
    ]
    lines += [
        f"- method: {pf.method}; each point warm-started from its neighbour along the front (column *from*)",
        f"- {len(pf.points)} points ({pf.points_asked} asked), engine {pf.engine}, {pf.workers} worker(s), "
        f"{pf.wall_s:.1f} s",
        f"- main result (result.json objective.final, design.final, report.md): {pf.main}",
        f"- {'all three' if len(pf.kinds) == 3 else 'both'} objectives recomputed in NumPy at every pose of each "
        "point's final design; *feasible*: every "
        "constraint of the problem by the report's independent re-checks at every pose ("
        + ", ".join(checked_constraints(problem))
        + "); when not, the constraint farthest beyond its limit (relative) is named",
    ]
    if pf.incomplete:
        lines.append(f"- **incomplete**: {pf.incomplete}")
    lines += [f"- {n}" for n in pf.notes]
    failed = [p for p in pf.points if not p.success]
    if failed:
        lines.append(
            f"- **{len(failed)} point(s) failed** (kept in the table): " + ", ".join(str(p.index) for p in failed)
        )
    dom = [p.index for p in pf.points if p.dominated]
    lines.append(
        "- dominated (another point at least as good in every objective, better in one): "
        + (", ".join(map(str, dom)) if dom else "none")
    )
    if three:
        pass
    elif pf.non_convex:
        lines.append(
            "- **non-convex**: point(s) "
            + ", ".join(map(str, pf.non_convex))
            + " lie above the chord of their neighbours (normalised objectives): the front is not convex "
            "there (it bulges away from the ideal point, so a weighted sum of the objectives would miss these "
            "points; the epsilon constraint reaches them), or a point is a local optimum worse than its neighbours"
        )
    else:
        lines.append("- convex: no point lies above the chord of its neighbours (normalised objectives)")
    lines += (
        []
        if three
        else [
            "- knee: the point farthest from the straight line through the two anchors, with both objectives "
            "normalised by the anchors' values: where the front bends most, so that moving away from it along "
            "the front costs more of one objective per unit of the other gained"
            + (f" (point {pf.knee})" if pf.knee is not None else " (none: fewer than 3 usable points)")
        ]
    )
    # by the method, not by the points: with a failed anchor no point has a beta (trial 12 read the
    # epsilon note under an NBI front)
    is_nbi = pf.method.startswith("normal boundary") or any(p.beta is not None for p in pf.points)
    lines += [f"- {NBI_NOTE if is_nbi else EPSILON_NOTE}", ""]
    extra = load_columns(pf, problem)
    head = ["point", "role", f"bound on {k2}"] + ([f"bound on {pf.kinds[2]}"] if three else []) + list(pf.kinds)
    head += ["status", "iter", "KKT", "viol", "from", "feasible", "marks"]
    if is_nbi:
        head += ["beta", "t", "off normal"]
    head += [title for title, _ in extra] + names
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p in pf.points:
        o = p.objectives or {}
        marks = [m for m, on in (("knee", p.knee), ("dominated", p.dominated), ("non-convex", p.non_convex)) if on]
        if p.eps is not None and p.bound_met is False:
            marks.append("bound exceeded")
        row = [
            str(p.index),
            p.role,
            _bound(p.eps, p.slope, k1),
            *([_bound(p.eps_3, p.slope_3, k1)] if three else []),
            *(_num(o.get(k)) for k in pf.kinds),
            p.status or "failed",
            "-" if p.iterations is None else str(p.iterations),
            _num(p.kkt_stationarity, ".1e"),
            _num(p.max_violation, ".1e"),
            p.warm_start,
            _feasible(p),
            ", ".join(marks),
        ]
        if is_nbi:
            beta = "-" if p.beta is None else "(" + ", ".join(f"{b:.3g}" for b in p.beta) + ")"
            row += [beta, _num(p.nbi_t, ".4g"), _num(p.normal_residual, ".1e")]
        row += [_num(getattr(p, attr), ".5g") for _, attr in extra]
        row += [_num((p.design or {}).get(n), ".6g") for n in names]
        lines.append("| " + " | ".join(row) + " |")
    for p in pf.points:
        if p.error:
            lines.append(f"\npoint {p.index}: {p.error}")
        if p.worst_violation:
            lines.append(f"\npoint {p.index}: {len(p.violations or [])} violation(s); worst: {p.worst_violation}")
        for v in (p.violations or [])[:5]:
            lines.append(f"\npoint {p.index} violates: {v}")
    return "\n".join(lines) + "\n"


def checked_constraints(problem) -> list:
    """The constraints of ``problem`` a point's feasibility covers (pareto.md's wording)."""
    c = problem.constraints
    out = ["strokes" if c.stroke else None, "joint limits" if c.joint_limits else None]
    out += ["interference rule" if c.interference else None, "joint cones" if c.joint_cones else None]
    out += ["leg clearance" if c.leg_clearance else None]
    out += [
        f"max_deflection {c.max_deflection:g} {problem.units.length}" if c.max_deflection is not None else None,
        f"max_leg_force {c.max_leg_force:g} N" if c.max_leg_force is not None else None,
        f"min_frequency {c.min_frequency:g} Hz" if c.min_frequency is not None else None,
    ]
    found = [x for x in out if x]
    return found or ["the problem has no constraints beyond closure"]


def load_columns(pf: ParetoFront, problem) -> list:
    """(column title, ParetoPoint attribute) of the load numbers the problem defines."""
    u = problem.units.length
    cols = [
        ("f1 [Hz]", "first_frequency_hz"),
        ("worst static leg force [N]", "worst_leg_force"),
        ("worst dynamic leg force [N]", "worst_dynamic_leg_force"),
        (f"worst deflection [{u}]", "worst_deflection"),
    ]
    return [(t, a) for t, a in cols if any(getattr(p, a, None) is not None for p in pf.points)]


def _bound(eps, slope, k1) -> str:
    if eps is None:
        return "-"
    return f"{eps:.6g}" if not slope else f"{eps:.6g} + {slope:.6g} x {k1}"


def _feasible(p) -> str:
    if p.violations is None:
        return "-"
    if not p.violations:
        return "yes"
    kind = (p.worst_violation or "").split(":", 1)[0]
    return f"no ({len(p.violations)}; worst {kind})"


def _num(v, fmt=".7g") -> str:
    return "-" if v is None or not np.isfinite(v) else format(v, fmt)


def plot_pareto(path, pf: ParetoFront, title: str) -> None:
    """The front: objective 2 against objective 1, the knee marked, dominated points faded,
    failed points named in the legend."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plots import save_png

    fig = Figure(figsize=(7, 5))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    v = values_of(pf.points, pf.kinds)
    if len(pf.kinds) == 3:
        _scatter_three(fig, ax, v, pf, title)
        save_png(fig, path, dpi=110)
        return
    ok = np.all(np.isfinite(v), axis=1)
    dom = np.array([p.dominated for p in pf.points], bool)
    keep = ok & ~dom
    if keep.any():
        how = "normal boundary intersection" if any(p.beta is not None for p in pf.points) else "epsilon constraint"
        ax.plot(v[keep, 0], v[keep, 1], "o-", color="C0", ms=5, label=f"front ({how})")
    if (ok & dom).any():
        ax.plot(v[ok & dom, 0], v[ok & dom, 1], "o", color="C0", alpha=0.25, ms=5, label="dominated")
    for i in (0, len(pf.points) - 1):
        if ok[i]:
            ax.plot(v[i, 0], v[i, 1], "s", color="C2", ms=8, mfc="none")
    if pf.knee is not None and ok[pf.knee]:
        ax.plot(v[pf.knee, 0], v[pf.knee, 1], "*", color="C3", ms=16, label=f"knee (point {pf.knee})")
    nc = [i for i in pf.non_convex if ok[i]]
    if nc:
        ax.plot(v[nc, 0], v[nc, 1], "x", color="C1", ms=10, label="non-convex")
    failed = [p.index for p in pf.points if not p.success]
    if failed:
        ax.plot([], [], " ", label=f"failed: points {', '.join(map(str, failed))}")
    ax.set_xlabel(_wrapped(f"objective 1: {pf.units[0]}"), fontsize=8)
    ax.set_ylabel(_wrapped(f"objective 2: {pf.units[1]}"), fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_png(fig, path, dpi=110)


def _scatter_three(fig, ax, v, pf: ParetoFront, title: str) -> None:
    """Three objectives: objective 2 against objective 1, coloured by objective 3; anchors boxed,
    dominated points faded, failed points named in the legend."""
    ok = np.all(np.isfinite(v), axis=1)
    dom = np.array([p.dominated for p in pf.points], bool)
    keep = ok & ~dom
    art = None
    if keep.any():
        art = ax.scatter(v[keep, 0], v[keep, 1], c=v[keep, 2], cmap="viridis", s=36, label="front (NBI, simplex)")
    if (ok & dom).any():
        ax.scatter(v[ok & dom, 0], v[ok & dom, 1], c="C0", alpha=0.25, s=30, label="dominated")
    anchors = [i for i, p in enumerate(pf.points) if p.role.startswith("anchor") and ok[i]]
    if anchors:
        ax.plot(v[anchors, 0], v[anchors, 1], "s", color="C2", ms=10, mfc="none", label="anchors")
    failed = [p.index for p in pf.points if not p.success]
    if failed:
        ax.plot([], [], " ", label=f"failed: points {', '.join(map(str, failed))}")
    if art is not None:
        fig.colorbar(art, ax=ax).set_label(_wrapped(f"objective 3: {pf.units[2]}"), fontsize=8)
    ax.set_xlabel(_wrapped(f"objective 1: {pf.units[0]}"), fontsize=8)
    ax.set_ylabel(_wrapped(f"objective 2: {pf.units[1]}"), fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()


def _wrapped(label: str, width: int = 55) -> str:
    """An axis label on lines of at most ``width`` characters (the honest labels are long)."""
    import textwrap

    return "\n".join(textwrap.wrap(label, width))
