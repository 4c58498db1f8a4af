"""A certificate over a box of poses for one design: branch and bound on interval enclosures.

:func:`certify_box` proves, over the whole continuous box ``lo <= x <= hi`` of platform poses
``x = (X, Y, Z, phi, psi, theta)``, for the design ``p``:

- ``objective``: ``max |e(x)| <= target (1 + rtol)`` for the objective entries ``e`` of
  ``J = A^-1`` (the reported ``bound`` is a rigorous upper bound of the maximum over the box);
  without a target (or once the target is disproved), the target is the largest value
  certainly reached at a box's midpoint or corner, so the bound is refined to within ``rtol``
  of the true maximum; with a target, a box whose bound is below ``target (1 + rtol)`` is not
  refined further, so the bound of a proved target is not the maximum;
- ``strokes``: every actuator value within its stroke; ``joint_cones``: every cone row >= 0;
- ``regularity``: ``A = dq/dx`` nonsingular everywhere;
- ``leg_clearance``, ``interference``: every listed pair of leg bodies keeps its clearance, the
  paper's interference rule holds (certify/clearance_eval.py; enclosed in this process also
  when a Dask client encloses the rest).

Boxes are kept in a priority queue, worst upper bound first; each batch is enclosed at once
(certify/box_eval.py) and a box whose properties are all decided is dropped, the others are
bisected along the coordinate that widens the deciding enclosure most (its smear
``|df/dx_i| rad_i``, unit-free; for the objective plus the coordinate's share
``sum_l |J H_il J| rad_i rad_l`` of the second-order remainder, which dominates the bound of a
large box: measured on the H-811-class box, target 2.755796 rtol 1e-2, proved in 26,451 boxes
and 21 CPU s instead of 63,735 boxes and 45 CPU s with the first-order smear alone), or the
widest coordinate with angles scaled by the mean leg length. A property violated at a
midpoint (rigorously: the midpoint's enclosure lies outside) is disproved with that pose;
regularity is disproved by two midpoints whose ``det A`` signs differ (``det A`` is
continuous, so it vanishes on the segment between them, which the box contains; A is
continuous wherever no leg has zero length). What the budget (boxes, seconds) leaves open is
reported: the undecided boxes with their location and size, never dropped.

Measured (problems/hexapod_workspace.yaml, initial design, rtol 1e-3, no target): the grid's
box (x, y in [-0.2, 0.2], z in [1.0, 1.3], zero orientation) is proved in 71 boxes, 0.8 CPU s,
bound 1.15184 for 1.15123 reached (283 boxes, bound 1.15235, before the second-order forms and
the monotonicity test of certify/taylor.py, certify/monotone.py); with +-0.05 rad orientations
in 687 boxes, 1.1 CPU s, bound 1.19223 for 1.19111 reached (13571 boxes, 5-12 s before). The
H-811-class 6-D box (x, y +-17 mm, z 78.5..91.5, +-10 deg, its optimised design, rtol 1e-2):
every property proved in 26,451 boxes, 14-21 CPU s (~0.7 ms a box; the curvature graph is
symmetric and merged, certify/taylor.py), bound 2.78332 for 2.75580 reached, with or without
a target. At rtol 1e-3 (the box search's default) 28,651 boxes, bound 2.75854: 25.6 CPU s
before, 15.4 CPU s after the objective-only graphs, the 21 symmetric pairs of the curvature
products and dA over a box from its midpoint value (certify/box_eval.py), measured side by
side at load 24 (one thread each).
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..design.pose_map import PoseMap
from .box_eval import BoxEvaluator
from .clearance_eval import ClearanceEvaluator
from .runners import DaskRunner, LocalRunner, local_threads
from .verdicts import Certificate, cone_violation, locate_sign_change, stroke_violation

OBJECTIVE, REGULARITY, STROKES, CONES, CLEARANCE, INTERFERENCE = 1, 2, 4, 8, 16, 32
NAMES = {OBJECTIVE: "objective", REGULARITY: "regularity", STROKES: "strokes", CONES: "joint_cones"}
NAMES.update({CLEARANCE: "leg_clearance", INTERFERENCE: "interference"})
BITS = {name: bit for bit, name in NAMES.items()}
MIN_SCALED_WIDTH = 1e-9  # relative to the characteristic length: a box this small is not bisected
# boxes per interval evaluation: measured 2400-4800 boxes/s at 256, 1300-1600 at 64, 2000 at 1024
# (6-D workspace box, 8000 boxes, 2 shared cores); larger batches also bisect boxes a
# smaller one would have decided first
BATCH = 256
PROGRESS_SECONDS = 1.0  # between two calls of the progress callback


@dataclass
class _Search:
    """The state of one certification run."""

    lo: np.ndarray
    hi: np.ndarray
    target: Optional[float]
    rtol: float
    scale: np.ndarray  # per coordinate: length per unit (angles times the mean leg length)
    heap: list = field(default_factory=list)
    counter: itertools.count = field(default_factory=itertools.count)
    boxes: int = 0
    reached: float = -np.inf  # max |e| certainly reached somewhere
    reached_pose: Optional[np.ndarray] = None
    decided_bound: float = 0.0  # max of the bounds of the boxes dropped as decided
    disproved: dict = field(default_factory=dict)  # property -> counterexample
    sign: int = 0
    sign_pose: Optional[np.ndarray] = None
    undecided: list = field(default_factory=list)  # (bound, lo, hi, pending) of boxes too small to bisect
    reduced: int = 0  # faces enclosed by the monotonicity test (certify/monotone.py)
    reduced_boxes: int = 0  # boxes with at least one such face

    def threshold(self) -> float:
        """A box whose bound is at most this is decided for the objective: the target's
        tolerance, or (no target, or the target disproved) the tolerance of the largest value
        reached, so that the bound is then refined to within rtol of the true maximum."""
        if self.target is not None and self.reached <= self.target * (1 + self.rtol):
            return self.target * (1 + self.rtol)
        return self.reached * (1 + self.rtol) if np.isfinite(self.reached) else -np.inf

    def push(self, key, lo, hi, pending):
        heapq.heappush(self.heap, (-key, next(self.counter), lo, hi, pending))

    def live(self, pending: int) -> int:
        """The pending properties not already disproved (nothing more to learn about those)."""
        return pending & self.live_mask()

    def live_mask(self) -> int:
        """The bits :meth:`live` keeps (taken once per batch: ``disproved`` changes only
        between batches, in :func:`_learn`)."""
        mask = ~0
        for bit, name in NAMES.items():
            if name in self.disproved:
                mask &= ~bit
        if "regularity" in self.disproved:
            mask &= ~OBJECTIVE
        return mask


def certify_box(
    problem,
    design,
    lo,
    hi,
    *,
    target: Optional[float] = None,
    rtol: float = 1e-3,
    max_boxes: int = 20000,
    max_seconds: float = 60.0,
    progress: Optional[Callable[[dict], None]] = None,
    client=None,
    region_cells: int = 0,
    region_rtol: float = 0.05,
    region_seconds: float = 10.0,
    region_seeds=None,
    threads: Optional[int] = None,
) -> Certificate:
    """Certify ``design`` over the pose box ``[lo, hi]`` (see the module doc); never raises
    for an unproved property: what is not proved is reported as disproved or undecided.

    ``progress``: called about once a second with a dict (boxes, open, bound, reached,
    seconds). ``client``: a Dask ``distributed.Client`` whose workers enclose the batches
    (certify/runners.py); without it, this process does, on ``threads`` threads (default: one
    per core, at most 2; certify/runners.py)."""
    lo, hi = np.asarray(lo, float).ravel(), np.asarray(hi, float).ravel()
    if lo.shape != (6,) or hi.shape != (6,) or not np.all(lo <= hi) or not np.all(np.isfinite(lo + hi)):
        raise ValueError(f"certify: the box needs finite lo <= hi with 6 coordinates each, got lo={lo}, hi={hi}")
    if not rtol >= 0:
        raise ValueError(f"certify: rtol must be >= 0, got {rtol}")
    if target is not None and not (np.isfinite(target) and target > 0):
        raise ValueError(f"certify: target must be a positive number, got {target}")
    start = time.perf_counter()
    maps = PoseMap(problem)
    design = np.asarray(design, float).ravel()
    if design.shape != (len(problem.design),) or not np.all(np.isfinite(design)):
        raise ValueError(
            f"certify: the design needs {len(problem.design)} finite values ({', '.join(problem.design_names)}), "
            f"got {design.tolist()}"
        )
    centre = 0.5 * (lo + hi)
    b, c = (np.asarray(v) for v in maps.joints(design, centre))
    leg = float(np.mean(np.linalg.norm(c - b, axis=0)))
    evaluator = BoxEvaluator(maps, design, leg)
    properties = OBJECTIVE | REGULARITY
    if evaluator.stroke is not None:
        properties |= STROKES
    if evaluator.n_cones:
        properties |= CONES
    clearance = ClearanceEvaluator.build(maps, design)
    for kind in clearance.kinds if clearance else ():
        properties |= BITS[kind]
    search = _Search(lo, hi, target, rtol, np.array([1.0, 1.0, 1.0, leg, leg, leg]))
    search.push(np.inf, lo, hi, properties)
    runner = (
        LocalRunner(evaluator, threads if threads is not None else local_threads())
        if client is None
        else DaskRunner(client, problem, design, leg)
    )
    exhausted = False
    last_report = start
    in_flight: deque = deque()
    submitted = 0
    try:
        while True:
            while len(in_flight) < runner.depth and search.heap:
                if submitted >= max_boxes or time.perf_counter() - start >= max_seconds:
                    exhausted = True
                    break
                batch = _pop_batch(search, min(BATCH, max_boxes - submitted))
                if batch:
                    submitted += len(batch)
                    box_lo, box_hi = np.array([b[1] for b in batch]), np.array([b[2] for b in batch])
                    in_flight.append((batch, runner.submit(box_lo, box_hi, search.threshold(), _need(batch))))
            if not in_flight:
                break
            batch, handle = in_flight.popleft()
            verdicts = runner.result(handle)
            search.boxes += len(batch)
            clear = _clearance(clearance, batch)
            _learn(search, maps, design, batch, verdicts, clearance, clear)
            _split(search, batch, verdicts, clear)
            now = time.perf_counter()
            if progress is not None and now - last_report >= PROGRESS_SECONDS:
                last_report = now
                progress(_progress(search, now - start))
    finally:
        runner.close()
    exhausted = exhausted and bool(search.heap)
    seconds = time.perf_counter() - start
    cert = _certificate(problem, search, properties, exhausted, seconds, leg)
    from .volume_shares import volume_shares  # a record of the verdicts: per property, shares of the volume

    cert.shares = volume_shares(cert, evaluator, clearance, search.scale, maps, design)
    if region_cells > 0 and "regularity" not in search.disproved:
        from .region_map import certified_map

        seeds = [p for p in [cert.reached_pose, *(region_seeds if region_seeds is not None else [])] if p is not None]
        cert.region = certified_map(
            evaluator, lo, hi, region_cells, region_rtol, region_seconds, cap=cert.bound, seeds=np.array(seeds)
        )
    return cert


def _pop_batch(search: _Search, size: int) -> list:
    batch: list = []
    mask, threshold = search.live_mask(), search.threshold()  # neither changes while popping
    while search.heap and len(batch) < size:
        neg_key, _, lo, hi, pending = heapq.heappop(search.heap)
        pending &= mask
        if pending & OBJECTIVE and -neg_key <= threshold:
            search.decided_bound = max(search.decided_bound, -neg_key)
            pending &= ~OBJECTIVE
        if pending:
            batch.append((-neg_key, lo, hi, pending))
    return batch


def _clearance(clearance, batch):
    """The clearance verdicts of the batch's boxes that still need them (None: none do)."""
    bits = CLEARANCE | INTERFERENCE
    need = np.array([bool(b[3] & bits) for b in batch])
    if clearance is None or not need.any():
        return None
    lo, hi = np.array([b[1] for b in batch])[need], np.array([b[2] for b in batch])[need]
    part = clearance.evaluate(lo, hi)
    for store in (part.hold, part.fail, part.smear):
        for kind, v in store.items():
            full = np.zeros((len(batch),) + v.shape[1:], v.dtype)
            full[need] = v
            store[kind] = full
    return part


def _need(batch) -> dict:
    """Per property the boxes of a batch for which it is open (the monotonicity test's work)."""
    pending = np.array([b[3] for b in batch], int)
    return {"objective": pending & OBJECTIVE > 0, "strokes": pending & STROKES > 0, "cones": pending & CONES > 0}


def _learn(search: _Search, maps, design, batch, v, clearance=None, clear=None) -> None:
    """Point verdicts (midpoints and corners): values reached, violations, det A signs."""
    search.reduced += int(v.reduced.sum())
    search.reduced_boxes += int(np.count_nonzero(v.reduced))
    k = int(np.argmax(v.reached))
    if v.reached[k] > search.reached:
        search.reached, search.reached_pose = float(v.reached[k]), v.reached_pose[k].copy()
    for name, fails, poses, describe in (
        ("strokes", v.strokes_fail, v.strokes_fail_pose, stroke_violation),
        ("joint_cones", v.cones_fail, v.cones_fail_pose, cone_violation),
    ):
        if name not in search.disproved and fails.any():
            search.disproved[name] = describe(maps, design, poses[int(np.argmax(fails))])
    for name, fails in clear.fail.items() if clear is not None else ():
        if name not in search.disproved and fails.any():
            search.disproved[name] = clearance.counterexample(name, v.mid[int(np.argmax(fails))])
    if "regularity" in search.disproved:
        return
    for i in np.flatnonzero(v.mid_sign):
        s = int(v.mid_sign[i])
        if search.sign == 0:
            search.sign, search.sign_pose = s, v.mid[i].copy()
        elif s != search.sign:
            search.disproved["regularity"] = locate_sign_change(maps, design, search.sign_pose, v.mid[i])
            return


def _split(search: _Search, batch, v, clear=None) -> None:
    """Drop what each box of the batch decided; bisect the others (one batch at once in NumPy,
    the heap pushes in Python)."""
    threshold = search.threshold()
    n = len(batch)
    pending = np.array([b[3] for b in batch], int) & search.live_mask()
    lo, hi = np.array([b[1] for b in batch]), np.array([b[2] for b in batch])
    bound = np.asarray(v.bound, float)
    pending[v.regular] &= ~REGULARITY
    pending[(pending & STROKES > 0) & v.strokes_hold] &= ~STROKES
    pending[(pending & CONES > 0) & v.cones_hold] &= ~CONES
    for name, hold in clear.hold.items() if clear is not None else ():
        pending[(pending & BITS[name] > 0) & hold] &= ~BITS[name]
    decided = (pending & OBJECTIVE > 0) & (bound <= threshold)
    if decided.any():
        search.decided_bound = max(search.decided_bound, float(bound[decided].max()))
        pending[decided] &= ~OBJECTIVE
    scaled = (hi - lo) * search.scale
    small = scaled.max(axis=1) <= MIN_SCALED_WIDTH * search.scale[3]
    # the smear of the property that decides the bisection, in this order of precedence
    smear = np.zeros((n, 6))
    rest = pending.copy()
    order = [(OBJECTIVE | REGULARITY, v.smear), (STROKES, v.stroke_smear), (CONES, v.cone_smear)]
    for bit, kind in ((CLEARANCE, "leg_clearance"), (INTERFERENCE, "interference")):
        if clear is not None and kind in clear.smear:
            order.append((bit, clear.smear[kind]))
    for bits, values in order:
        take = rest & bits > 0
        smear[take] = values[take]
        rest[take] = 0
    smear = np.where(hi > lo, smear, 0.0)
    dim = np.where(smear.max(axis=1) > 0, np.argmax(smear, axis=1), np.argmax(scaled, axis=1))
    key = np.where(np.isfinite(bound), bound, np.inf)
    rows = np.arange(n)
    cut = 0.5 * (lo[rows, dim] + hi[rows, dim])
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[rows, dim] = cut
    right_lo[rows, dim] = cut
    for i in np.flatnonzero(pending):
        if small[i]:
            search.undecided.append((float(bound[i]), lo[i], hi[i], int(pending[i])))
            continue
        search.push(float(key[i]), lo[i], left_hi[i], int(pending[i]))
        search.push(float(key[i]), right_lo[i], hi[i], int(pending[i]))


def _progress(search: _Search, seconds: float) -> dict:
    open_bound = -search.heap[0][0] if search.heap else -np.inf  # a heap: worst bound first
    return {
        "boxes": search.boxes,
        "open": len(search.heap),
        "bound": max(open_bound, search.decided_bound),
        "reached": search.reached,
        "seconds": seconds,
    }


def _certificate(problem, search: _Search, properties, exhausted, seconds, leg) -> Certificate:
    open_boxes = []
    threshold = search.threshold()
    for key, lo, hi, pending in [(-k, lo, hi, p) for k, _, lo, hi, p in search.heap] + search.undecided:
        pending = search.live(pending)
        if pending & OBJECTIVE and key <= threshold:  # decided by a threshold raised after it was queued
            search.decided_bound = max(search.decided_bound, key)
            pending &= ~OBJECTIVE
        if pending:
            open_boxes.append((key, lo, hi, pending))
    bound = search.decided_bound
    for b, _, _, pending in open_boxes:
        bound = max(bound, b if pending & OBJECTIVE else bound)
    if "regularity" in search.disproved or any(p & REGULARITY for *_, p in open_boxes):
        bound = np.inf
    status = {}
    for bit, name in NAMES.items():
        if not properties & bit:
            continue
        if name in search.disproved:
            status[name] = "disproved"
        elif any(p & bit for *_, p in open_boxes):
            status[name] = "undecided"
        else:
            status[name] = "proved"
    counterexamples = dict(search.disproved)
    if "regularity" in search.disproved:
        status["objective"] = "disproved"
        counterexamples["objective"] = {"pose": search.disproved["regularity"]["pose"], "value": float("inf")}
    elif (
        search.target is not None
        and search.reached_pose is not None
        and search.reached > search.target * (1 + search.rtol)
    ):
        status["objective"] = "disproved"
        counterexamples["objective"] = {"pose": list(map(float, search.reached_pose)), "value": search.reached}
    elif search.target is not None and bound > search.target * (1 + search.rtol):
        status["objective"] = "undecided"
    return Certificate(
        problem=problem.name,
        lo=search.lo,
        hi=search.hi,
        target=search.target,
        rtol=search.rtol,
        bound=float(bound),
        reached=float(search.reached),
        reached_pose=None if search.reached_pose is None else search.reached_pose.tolist(),
        status=status,
        counterexamples=counterexamples,
        open_boxes=[(b, lo, hi, [NAMES[k] for k in NAMES if p & k]) for b, lo, hi, p in open_boxes],
        boxes=search.boxes,
        seconds=seconds,
        budget_exhausted=exhausted,
        leg_length=leg,
        monotone_faces=search.reduced,
        monotone_boxes=search.reduced_boxes,
    )
