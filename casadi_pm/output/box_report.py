"""report.md's paragraph on a continuous workspace (``workspace.box``): how the
semi-infinite exchange went (design/box_exchange.py) and, when present, the interval
certificate over the box."""

from __future__ import annotations

import math
from typing import Optional

from ..results.box_types import CertificateDetail

AXES = ("x", "y", "z", "phi", "psi", "theta")


def _pose(x, length: str) -> str:
    """A box pose as the designer reads it: lengths in the file's unit, angles in degrees."""
    if x is None:
        return "-"
    point = ", ".join(f"{v:.6g}" for v in x[:3])
    angles = ", ".join(f"{math.degrees(v):.4g}" for v in x[3:])
    return f"({point}) {length}, (phi, psi, theta) = ({angles}) deg"


def certificate_lines(cert: Optional[CertificateDetail], converged=None) -> list:
    """The certificate's sentences (casadi_pm/certify), or why there is none (``converged``
    False: the exchange did not converge, so there was no final design to certify)."""
    if cert is None:
        if converged is False:
            return ["No interval certificate: the exchange did not converge, so there is no final design to certify."]
        return ["No interval certificate was computed (workspace.box_search.certify_seconds: 0)."]
    if not cert.computed:
        return [f"No interval certificate: {cert.why or 'not computed'}."]
    status = cert.status or {}
    names = {"objective": "max |entry| <= the objective (1 + rtol)", "regularity": "regularity of dq/dx"}
    proved = [names.get(k, k.replace("_", " ")) for k, v in status.items() if v == "proved"]
    other = [f"{names.get(k, k.replace('_', ' '))} {v}" for k, v in status.items() if v != "proved"]
    bound = cert.bound
    if bound is not None and cert.map_bound is not None:  # the map's cells cover the box: tighter, rigorous
        bound = min(bound, cert.map_bound)
    uncovered = cert.not_certified or []
    one = (
        "**Certified over the whole box**"
        + (f" (the properties it covers; not {', '.join(uncovered)}: see below)" if uncovered else "")
        if cert.proved
        else "**Not certified over the whole box**" + (f" ({', '.join(other)})" if other else "")
    )
    one += (f": proved {', '.join(proved)}" if proved else "") + (
        f"; rigorous bound of max |entry| {bound:.6g}" if bound is not None else "; no finite bound of max |entry|"
    )
    out = [one + ".", "", "Interval certificate: " + " ".join(cert.lines or [])]
    m = cert.region_map
    if m:
        bounds = [v for row in m["certified"] for v in row if v is not None]
        reached = [v for row in m["reached"] for v in row if v is not None]
        out += [
            "",
            f"Certified accuracy map over (x, y) (region.png, certify/region_map.py): per cell the worst "
            f"max |entry| over every z and orientation of the box lies between a value a pose of the cell "
            f"reaches and a rigorous bound; {m['cells_within_rtol']} of {m['cells']} cells within "
            f"{m['rtol']:g} ({m['boxes']:,} boxes, {m['seconds']:.1f} s); reached "
            + (f"{min(reached):.6g} .. {max(reached):.6g}" if reached else "-")
            + ", bounds "
            + (f"{min(bounds):.6g} .. {max(bounds):.6g}" if bounds else "-")
            + ".",
        ]
    return out


def load_checks_line(summary) -> list:
    """The sentence on the load constraints of a box (design/box_loads.py): where they are
    checked, and that no certificate covers them (empty without any)."""
    kinds = getattr(summary, "checked_at_found_poses_only", None) or []
    if not kinds:
        return []
    return [
        f"Load constraints ({', '.join(kinds)}): met at the pose set's poses (NLP rows) and checked by the box "
        "search (its Sobol samples and local minima of each slack) at each round's design; **not certified** "
        "over the box: no interval bound of the leg forces, deflections or frequencies is computed, so between "
        "the poses checked nothing is proved (the smallest slack found per round is in result.json's "
        "workspace_box.rounds[].worst_slack).",
        "",
    ]


def box_paragraph(summary, length: str) -> list:
    """The lines of report.md on ``result.workspace_box`` (empty without one)."""
    if not summary:
        return []
    ranges = "; ".join(
        f"{k} {lo:.6g} .. {hi:.6g}" + ("" if i < 3 else f" rad ({math.degrees(lo):.4g} .. {math.degrees(hi):.4g} deg)")
        for i, (k, lo, hi) in enumerate(zip(AXES, summary.lo, summary.hi))
        if hi > lo
    ) or "of the single pose " + _pose(summary.lo, length)
    rounds = summary.rounds
    parts = [
        f"round {r['round']}: {r['poses']} poses, objective {r['objective_start']:.6g} -> "
        + (f"{r['objective']:.6g}" if r["objective"] is not None else "-")
        + (f", largest found {r['largest_found']:.6g}" if r["largest_found"] is not None else "")
        + f", {r['added']} added"
        + (f" ({r['violating']} violating a constraint)" if r["violating"] else "")
        for r in rounds
    ]
    if summary.converged is None:  # an analysis: no design was solved
        return [
            "## Continuous workspace",
            "",
            f"The workspace is the box {ranges} ({length} for lengths). The poses analysed below are its "
            f"centre and corners; a box search ({summary.samples_per_round} Sobol samples and local "
            f"maximisation) at this design: {summary.stop_reason.split(': ', 1)[1]}; the largest at "
            f"{_pose(summary.largest_pose, length)}. Evidence, not a proof.",
            "",
            *load_checks_line(summary),
            *certificate_lines(summary.certificate),
            "",
        ]
    verdict = f"converged: {summary.stop_reason}" if summary.converged else f"**not converged**: {summary.stop_reason}"
    lines = [
        "## Continuous workspace",
        "",
        f"The workspace is the box {ranges} ({length} for lengths), not a grid. Designed by semi-infinite "
        f"exchange (design/box_exchange.py): the NLP on a pose set grown by the poses of the box that beat "
        f"its objective or violate a constraint, found each round by {summary.samples_per_round} Sobol "
        f"samples and local maximisation from the worst of them; {verdict}. Rounds: {'; '.join(parts)}. "
        f"The final pose set has {summary.final_poses} poses (result.json lists every one).",
        "",
        (
            f"Largest entry the search found over the box at the final design: {summary.largest_found:.6g} "
            f"at {_pose(summary.largest_pose, length)}. The search is evidence, not a proof; the certificate "
            "below is one where it says proved."
            if summary.largest_found is not None
            else "No box search ran at the last design (the round's solve stopped before it)."
        ),
        "",
        *load_checks_line(summary),
        *certificate_lines(summary.certificate, summary.converged),
        "",
    ]
    return lines
