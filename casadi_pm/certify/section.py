"""The certificate of a design over its problem's workspace box, as result.json and the
run's lines say it: :func:`certify_box` within the file's budget (``workspace.box_search``:
``certify_seconds``, ``certify_boxes``) with progress on stderr."""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..design.pose_map import pose_vector
from ..notices import notice
from ..progress import Progress
from .certificate import certify_box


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
    out["not_certified"] = uncovered
    out["lines"] = cert.lines() + (
        [f"Not covered by the certificate (checked by the box search only): {', '.join(uncovered)}."]
        if uncovered
        else []
    )
    if cert.region is not None:
        m = cert.region
        notice(
            f"certified accuracy map: {m['cells_within_rtol']} of {m['cells']} (x, y) cells bounded within "
            f"{m['rtol']:g} of a value reached there ({m['boxes']:,} boxes, {m['seconds']:.1f} s)"
        )
    states = ", ".join(f"{k} {v}" for k, v in cert.status.items())
    notice(f"certificate: {states}; bound {cert.bound:.6g} ({cert.boxes:,} boxes, {cert.seconds:.1f} s)")
    return out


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
    return {
        "region": {
            "lo": list(box.lo),
            "hi": list(box.hi),
            "coordinates": ["x", "y", "z", "phi", "psi", "theta"],
            "units": f"{problem.units.length} for x, y, z; rad for phi, psi, theta",
        },
        "objective_bound": section.get("bound"),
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
                "margin_is": "the smallest singular value of dq/dx over the box search's samples (evidence)",
            },
        },
        "boxes_proven": int(section.get("boxes_processed", 0)) - int(undecided),
        "boxes_undecided": int(undecided),
        "rounds": len(box_summary.get("rounds", [])),
        "poses_used": problem.n_poses,
        "wall_s": section.get("seconds"),
    }
