"""The certificate of a design over its problem's workspace box, as result.json and the
run's lines say it: :func:`certify_box` within the file's budget (``workspace.box_search``:
``certify_seconds``, ``certify_boxes``) with progress on stderr."""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..design.box_loads import load_kinds
from ..design.pose_map import pose_vector
from ..notices import notice
from ..progress import Progress
from .certificate import certify_box
from .verdicts import format_pose, share_text


def certificate_section(problem, design, target: Optional[float], engine=None) -> Optional[dict]:
    """The interval certificate (casadi_pm/certify) of ``design`` over ``problem``'s box within
    its budget (``box_search.certify_seconds``, ``certify_boxes``; 0 s: none), with progress;
    the ``certificate`` entry of the ``workspace_box`` section, its report lines included.
    ``engine``: a Dask engine (search/cluster.py) whose workers enclose the boxes."""
    box = problem.workspace_box
    if box.certify_seconds <= 0:
        return None
    notice(
        f"certificate over the box (interval branch and bound, casadi_pm/certify): at most "
        f"{box.certify_seconds:g} s, {box.certify_boxes:,} boxes"
        + (f", on {engine.description}" if engine is not None else "")
    )
    with Progress("certificate", box.certify_boxes, "box", bound=True) as bar:
        done = [0]

        def step(info: dict) -> None:
            bar.step(int(info["boxes"]) - done[0], open=f"{int(info['open']):,}", bound=f"{info['bound']:.6g}")
            done[0] = int(info["boxes"])

        try:
            cert = certify_box(
                problem,
                np.asarray(design, float),
                box.lo,
                box.hi,
                target=target,
                rtol=box.rtol,
                max_boxes=box.certify_boxes,
                max_seconds=box.certify_seconds,
                progress=step,
                client=None if engine is None else engine.client,
                region_cells=box.map_cells if box.map_seconds > 0 else 0,
                region_rtol=box.map_rtol,
                region_seconds=box.map_seconds,
                region_seeds=[pose_vector(pose) for pose in problem.poses],
            )
        except ValueError as exc:  # what the certificate cannot treat (an op, a non-hexapod, robust)
            notice(f"certificate: not computed: {exc}")
            return {"computed": False, "why": str(exc)}
    out = cert.to_dict()
    out["computed"] = True
    out["engine"] = "in-process" if engine is None else engine.description
    c = problem.constraints
    uncovered = [name for name, present in (("joint limits", bool(c.joint_limits)),) if present]
    uncovered += load_kinds(problem)  # design/box_loads.py: the load case has no interval form here
    out["not_certified"] = uncovered
    length, degrees = problem.units.length, problem.units.degrees
    for name, cx in out.get("counterexamples", {}).items():  # the file's units beside the computed (rad) pose
        if isinstance(cx, dict) and cx.get("pose") is not None:
            cx["pose_file_units"] = file_units(cx["pose"], degrees)
    out["pose_units"] = (
        f"pose: x, y, z in {length}, phi, psi, theta in rad (as computed); pose_file_units: angles in "
        f"{'deg' if degrees else 'rad'} (units.angle)"
    )
    out["lines"] = cert.lines(length, degrees) + (
        [f"Not covered by the certificate (checked by the box search only): {', '.join(uncovered)}."]
        if uncovered
        else []
    )
    tight = map_bound(cert.region, box.lo, box.hi)
    out["map_bound"] = tight
    if tight is not None and np.isfinite(cert.bound) and tight < cert.bound:
        out["lines"].insert(
            2,
            f"The certified map's cells cover the whole box with finite bounds (each rigorous over its "
            f"slab): their largest, {tight:.6g}, bounds max |objective entry| over the box more tightly "
            f"than the branch and bound's {cert.bound:.6g}.",
        )
    if cert.region is not None:
        m = cert.region
        notice(
            f"certified accuracy map: {m['cells_within_rtol']} of {m['cells']} (x, y) cells bounded within "
            f"{m['rtol']:g} of a value reached there ({m['boxes']:,} boxes, {m['seconds']:.1f} s)"
        )
    states = ", ".join(f"{k} {v}" for k, v in cert.status.items())
    verdict = (
        "certified"
        if cert.proved
        else "NOT certified (" + ", ".join(f"{k} {v}" for k, v in cert.status.items() if v != "proved") + ")"
    )
    best = cert.bound if tight is None else min(cert.bound, tight)
    notice(
        f"certificate: {verdict}: {states}; bound {best:.6g}"
        + (f" (the map's cells; the branch and bound's {cert.bound:.6g})" if best < cert.bound else "")
        + f" ({cert.boxes:,} boxes, {cert.seconds:.1f} s)"
    )
    for name, cx in cert.counterexamples.items():
        if cert.status.get(name) == "disproved" and cx.get("pose") is not None:
            share = cert.shares.get(name)
            notice(
                f"certificate: {name} disproved at {format_pose(cx['pose'], length, degrees)}"
                + (f" ({cx['detail']})" if "detail" in cx else "")
                + (f"; {share_text(share, lambda x: format_pose(x, length, degrees))}" if share else "")
            )
    return out


def map_bound(region, lo, hi) -> Optional[float]:
    """The largest cell bound of the certified map (certify/region_map.py) where its cells cover
    the whole box and every one is finite (each a rigorous bound over its slab: x, y cell times
    every z and orientation), else None: then a valid bound of max |entry| over the box."""
    if not region:
        return None
    cells = [v for row in region["certified"] for v in row]
    covers = all(
        np.isclose(edges[0], lo[k]) and np.isclose(edges[-1], hi[k])
        for k, edges in ((0, region["x_edges"]), (1, region["y_edges"]))
    )
    if not cells or not covers or any(v is None or not np.isfinite(v) for v in cells):
        return None
    return float(max(cells))


def file_units(pose, degrees: bool) -> list:
    """A computed pose (angles in rad) in the file's units."""
    return [float(v) if i < 3 or not degrees else float(np.degrees(v)) for i, v in enumerate(pose)]


def certificate_record(problem, section: dict, box_summary: dict, pose_set_objective) -> dict:
    """result.json's ``certificate``: what is proved over which region, in the names the
    designer reads (issue 22), from the certificate ``section`` and the box search's summary.

    ``singularity.margin`` is evidence, not proved: the smallest singular value of A = dq/dx
    (in the file's units, angle columns per rad) over the box search's samples at the design
    (``box_summary["min_singular_value"]``, design/box_exchange.py); the proof of regularity
    is ``singularity.certified``."""
    status = section.get("status", {})
    box = problem.workspace_box
    undecided = section.get("undecided_boxes", {}).get("count", 0)
    degrees = problem.units.degrees
    angle = "deg" if degrees else "rad"
    bounds = [b for b in (section.get("bound"), section.get("map_bound")) if b is not None]
    shares = section.get("volume_shares", {})

    def verdict(name: str) -> dict:
        """A constraint's state, its shares of the box's volume and its counterexample."""
        out = {
            "status": status[name],
            "volume_shares": {
                k: v for k, v in shares.get(name, {}).items() if k in ("proved", "disproved", "undecided")
            },
        }
        cx = section.get("counterexamples", {}).get(name)
        if cx and cx.get("pose") is not None:
            out["counterexample"] = {"pose": file_units(cx["pose"], degrees), "detail": cx.get("detail")}
        found = shares.get(name, {}).get("sampled")
        if found:
            out["sampled"] = {
                "share_violating": found["share"],
                "samples": found["samples"],
                "worst_violation": found["worst"],
                "worst_violation_unit": found["worst_unit"],
                "worst_at": found["worst_at"],
                "worst_pose": file_units(found["worst_pose"], degrees),
            }
        return out

    per = {name: verdict(name) for name in status if name != "objective"}
    return {
        "region": {
            "lo": list(box.lo),
            "hi": list(box.hi),
            "coordinates": ["x", "y", "z", "phi", "psi", "theta"],
            "units": f"{problem.units.length} for x, y, z; rad for phi, psi, theta",
        },
        "objective_bound": min(bounds) if bounds else None,
        "objective_bound_from": (
            None
            if not bounds
            else "the certified map's cells (they cover the box, each rigorous over its cell)"
            if len(bounds) == 2 and bounds[1] < bounds[0]
            else "the branch and bound"
        ),
        "objective_sampled_max": box_summary.get("largest_found"),
        "objective_pose_set": pose_set_objective,
        "certified": bool(section.get("proved")),
        "constraints": {
            "stroke": status.get("strokes", "none in the problem"),
            "joint_cones": status.get("joint_cones", "none in the problem"),
            "clearance": status.get("leg_clearance", "none in the problem"),
            "interference": status.get("interference", "none in the problem"),
            "singularity": {
                "certified": status.get("regularity") == "proved",
                "status": status.get("regularity"),
                "margin": box_summary.get("min_singular_value"),
                "margin_is": "a sampled value, not a bound: the smallest singular value of dq/dx (angle columns "
                "per rad) over the box search's samples and the final pose set's poses",
            },
        },
        # per constraint: proved / disproved / undecided shares of the box's volume (certify/volume_shares.py),
        # its counterexample and, where disproved, the worst violation among Sobol samples; poses in the
        # file's units (x, y, z in its length unit, phi, psi, theta in pose_units)
        "verdicts": per,
        "pose_units": f"{problem.units.length} for x, y, z; {angle} for phi, psi, theta",
        "boxes_proven": int(section.get("boxes_processed", 0)) - int(undecided),
        "boxes_undecided": int(undecided),
        "rounds": len(box_summary.get("rounds", [])),
        "poses_used": problem.n_poses,
        "wall_s": section.get("seconds"),
        "not_covered": list(section.get("not_certified", [])),
    }
