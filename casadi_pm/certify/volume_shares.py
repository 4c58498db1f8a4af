"""How much of a workspace box a certificate proved, disproved or left open, per property, as
shares of the box's volume (its non-degenerate coordinates), from interval boxes.

A proved property: the whole box. An undecided one: the certificate's open boxes pending it
(certify/certificate.py) are its undecided share, the rest proved. A disproved one: the
certificate stops refining a property at its first counterexample (the search is for a
verdict, not a map), so its boxes say nothing more; here the property alone is refined again
from the whole box, breadth first, within a small budget (2048 boxes): a box where it holds on the whole
box (interval enclosure) is proved, a box where a pose certainly violates it (a midpoint or
corner enclosure outside) holds a violation, the others are bisected along their widest
coordinate (angles scaled by the mean leg length) until the budget ends, then undecided.

So the proved share is a rigorous lower bound of the volume where the property holds, the
disproved share the volume of boxes each holding a violating pose (at the resolution
reached: an upper bound of where it fails, short of the undecided share), the undecided the rest.
"""

from __future__ import annotations

import time

import numpy as np

BATCH = 256  # boxes enclosed per call (certify/certificate.py measured this size)
MAX_BOXES = 2048  # per disproved property: the budget that decides (deterministic), ~1-2 s
MAX_SECONDS = 30.0  # per disproved property: a safety stop only (a loaded machine), said by ``boxes``


def volume_shares(
    cert, evaluator, clearance, scale, maps=None, design=None, max_boxes: int = MAX_BOXES, seconds: float = MAX_SECONDS
):
    """Per property of ``cert.status``: ``{"proved", "disproved", "undecided"}`` shares of the
    box's volume (module docstring); ``evaluator``: the certificate's BoxEvaluator,
    ``clearance``: its ClearanceEvaluator (or None), ``scale``: (6,) length per unit of each
    coordinate, for the widest coordinate. With ``maps`` (the PoseMap) and ``design``, a
    disproved stroke or cone also gets ``sampled``: the share of :data:`SAMPLES` Sobol poses of
    the box violating it and the worst violation among them (:func:`sampled_violations`)."""
    lo, hi = np.asarray(cert.lo, float), np.asarray(cert.hi, float)
    free = hi > lo
    total = float(np.prod((hi - lo)[free])) if free.any() else 0.0
    out = {}
    for name, state in cert.status.items():
        if state == "proved":
            out[name] = {"proved": 1.0, "disproved": 0.0, "undecided": 0.0}
        elif state == "undecided" or name == "objective":
            open_ = sum(float(np.prod((b - a)[free])) for _, a, b, names in cert.open_boxes if name in names)
            share = min(1.0, open_ / total) if total > 0 else 1.0
            if state == "undecided":
                out[name] = {"proved": 1.0 - share, "disproved": 0.0, "undecided": share}
            else:  # the objective is disproved with regularity: no share of it is drawn
                out[name] = {"proved": 0.0, "disproved": 0.0, "undecided": 1.0}
        else:
            test = _test(name, evaluator, clearance)
            if test is None or total <= 0:
                out[name] = {"proved": 0.0, "disproved": float(total <= 0), "undecided": float(total > 0)}
            else:
                out[name] = _refine(test, lo, hi, free, total, scale, max_boxes, seconds)
    if maps is not None and design is not None:
        for name, found in sampled_violations(cert, maps, design).items():
            out.setdefault(name, {})["sampled"] = found
    return out


SAMPLES = 4096  # Sobol poses of the box for the sampled share of a disproved stroke or cone


def sampled_violations(cert, maps, design, n: int = SAMPLES) -> dict:
    """Per disproved stroke or cone property: the share of ``n`` Sobol poses of the box that
    violate it (an estimate of the violating volume, not a bound) and the worst violation
    among them and the counterexample (a leg's excess beyond its stroke in the file's length
    unit, a joint's bend beyond its cone in deg), with its pose (angles in rad)."""
    from ..design.sobol import Sobol

    wanted = [k for k in ("strokes", "joint_cones") if cert.status.get(k) == "disproved"]
    if not wanted:
        return {}
    lo, hi = np.asarray(cert.lo, float), np.asarray(cert.hi, float)
    x = lo + (hi - lo) * Sobol(6, seed=0).random(n)
    extra = [cert.counterexamples[k]["pose"] for k in wanted if cert.counterexamples.get(k, {}).get("pose")]
    pts = np.vstack([x, np.array(extra, float).reshape(-1, 6)])
    p = np.asarray(design, float)
    out = {}
    for name in wanted:
        if name == "strokes":
            q = np.asarray(maps.actuators(p, pts.T), float)  # m x N (CasADi maps over the columns)
            stroke = np.asarray(maps.problem.constraints.stroke, float)
            excess = np.maximum(stroke[:, :1] - q, q - stroke[:, 1:])  # > 0 outside, file length unit
            worst = excess.max(axis=0)
            unit, what = maps.problem.units.length, "beyond its stroke"
        else:
            g = np.asarray(maps.cones(p, pts.T), float)  # u.n - cos(max angle), >= 0 inside
            limits = np.array([c.max_angle for c in maps.problem.constraints.joint_cones], float)[:, None]
            bend = np.degrees(np.arccos(np.clip(g + np.cos(limits), -1.0, 1.0)))
            excess = bend - np.degrees(limits)
            worst = excess.max(axis=0)
            unit, what = "deg", "beyond its cone"
        k = int(np.argmax(worst))
        row = int(np.argmax(excess[:, k]))
        joint = (
            f"q{row + 1}"
            if name == "strokes"
            else f"{maps.problem.constraints.joint_cones[row].side} {maps.problem.constraints.joint_cones[row].leg + 1}"
        )
        out[name] = {
            "share": float(np.mean(worst[:n] > 0)),
            "samples": n,
            "worst": float(worst[k]),
            "worst_unit": unit,
            "worst_at": joint,
            "worst_pose": pts[k].tolist(),
            "detail": f"{joint} {worst[k]:.6g} {unit} {what}",
        }
    return out


def _test(name: str, evaluator, clearance):
    """``f(lo, hi) -> (hold, fail)`` for property ``name``, or None where none is drawn here."""
    need_key = {"strokes": "strokes", "joint_cones": "cones"}.get(name)
    if need_key is not None:

        def boxes(lo, hi):
            n = len(lo)
            need = {"objective": np.zeros(n, bool), "strokes": np.zeros(n, bool), "cones": np.zeros(n, bool)}
            need[need_key] = np.ones(n, bool)
            v = evaluator.evaluate(lo, hi, need=need)
            if name == "strokes":
                return np.asarray(v.strokes_hold, bool), np.asarray(v.strokes_fail, bool)
            return np.asarray(v.cones_hold, bool), np.asarray(v.cones_fail, bool)

        return boxes
    if name == "regularity":

        def regular(lo, hi):
            v = evaluator.evaluate(lo, hi, need={k: np.zeros(len(lo), bool) for k in ("objective", "strokes", "cones")})
            return np.asarray(v.regular, bool), np.zeros(len(lo), bool)  # a sign change is between boxes

        return regular
    if clearance is not None and name in clearance.kinds:

        def pairs(lo, hi):
            v = clearance.evaluate(lo, hi)
            return np.asarray(v.hold[name], bool), np.asarray(v.fail[name], bool)

        return pairs
    return None


def _refine(test, lo, hi, free, total, scale, max_boxes, seconds) -> dict:
    """Breadth first: each box that does not hold is bisected (one holding a violating pose
    too: its halves may hold), its halves enclosed; when the budget ends, the boxes left are
    disproved (a violating pose in each) or undecided."""
    t0 = time.perf_counter()
    box_lo, box_hi = lo[None, :].copy(), hi[None, :].copy()
    hold, fail = test(box_lo, box_hi)
    used, proved = 1, 0.0
    keep = ~hold
    box_lo, box_hi, fail = box_lo[keep], box_hi[keep], fail[keep]
    proved += total * float(hold.any())
    while len(box_lo) and used + 2 * min(len(box_lo), BATCH // 2) <= max_boxes:
        if time.perf_counter() - t0 >= seconds:
            break
        take = min(len(box_lo), BATCH // 2)
        a, b = box_lo[:take], box_hi[:take]
        dim = np.argmax((b - a) * scale, axis=1)
        rows = np.arange(take)
        cut = 0.5 * (a[rows, dim] + b[rows, dim])
        left_hi, right_lo = b.copy(), a.copy()
        left_hi[rows, dim] = cut
        right_lo[rows, dim] = cut
        new_lo, new_hi = np.vstack([a, right_lo]), np.vstack([left_hi, b])
        h, f = test(new_lo, new_hi)
        used += len(new_lo)
        proved += float(np.prod((new_hi - new_lo)[h][:, free], axis=1).sum())
        box_lo = np.vstack([box_lo[take:], new_lo[~h]])
        box_hi = np.vstack([box_hi[take:], new_hi[~h]])
        fail = np.concatenate([fail[take:], f[~h]])
    vol = np.prod((box_hi - box_lo)[:, free], axis=1) if len(box_lo) else np.zeros(0)
    p, d = min(1.0, proved / total), min(1.0, float(vol[fail].sum()) / total)
    rest = 1.0 - p - d
    return {"proved": p, "disproved": d, "undecided": rest if rest > 1e-12 else 0.0, "boxes": used}
