"""The accuracy map over a workspace box, certified: per (x, y) cell, the worst objective entry
over every z and every orientation of the box, as an interval between two numbers:

- ``reached``: a value of max |e| some pose of the cell's slab certainly attains (a point
  enclosure at a box's midpoint or corner, certify/box_eval.py), a lower bound;
- ``certified``: a rigorous upper bound over the whole slab cell x [z range] x [orientations].

Its own branch and bound over the slabs, after the certificate (certify/certificate.py): the
certificate stops refining a box as soon as its bound is below the objective's, so its boxes
say little about where the design is worse or better (its map was one colour on
problems/hexapod_region.yaml). Here every slab starts as one box, and the boxes of a cell whose
bound exceeds ``(1 + rtol)`` times the cell's reached value are bisected (along the coordinate
that widens their bound most, as the certificate does), worst gap first, in batches, until
every cell is within ``rtol`` or the budget (seconds, boxes) ends; what is left is said
(``cells_within_rtol``). Only the objective is bounded here: strokes, cones and regularity are
the certificate's.
"""

from __future__ import annotations

import time

import numpy as np

BATCH = 256  # boxes enclosed per call (certify/certificate.py measured this size)
MAX_BOXES = 400_000


def _evaluate(evaluator, lo, hi) -> tuple:
    bounds, reached, smear = [], [], []
    for s in range(0, len(lo), BATCH):
        v = evaluator.evaluate(lo[s : s + BATCH], hi[s : s + BATCH])
        bounds.append(v.bound)
        reached.append(v.reached)
        smear.append(v.smear)
    return np.concatenate(bounds), np.concatenate(reached), np.vstack(smear)


def certified_map(evaluator, lo, hi, cells: int, rtol: float, seconds: float, cap: float = np.inf, seeds=None) -> dict:
    """The map of the module docstring, for result.json (grids [y][x], null where not finite);
    ``cap``: an upper bound over the whole box already proved (the certificate's), which no
    cell's bound needs to exceed; ``seeds``: poses (k, 6) whose values are known to matter
    (the pose set, the worst poses found): their point values (rigorous, as a box's midpoint)
    start their cells' reached values, so a cell holding the box's worst pose shows it."""
    t0 = time.perf_counter()
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = [cells if hi[k] > lo[k] else 1 for k in range(2)]
    edges = [np.linspace(lo[k], hi[k], n[k] + 1) for k in range(2)]
    j, i = np.divmod(np.arange(n[0] * n[1]), n[0])
    box_lo, box_hi = np.tile(lo, (len(i), 1)), np.tile(hi, (len(i), 1))
    box_lo[:, 0], box_hi[:, 0] = edges[0][i], edges[0][i + 1]
    box_lo[:, 1], box_hi[:, 1] = edges[1][j], edges[1][j + 1]
    cell = j * n[0] + i
    bound, reached, smear = _evaluate(evaluator, box_lo, box_hi)
    bound = np.minimum(bound, cap)
    best = np.full(len(i), -np.inf)
    np.maximum.at(best, cell, reached)
    if seeds is not None and len(seeds):
        pts = np.clip(np.asarray(seeds, float).reshape(-1, 6), lo, hi)
        _, at, _ = _evaluate(evaluator, pts, pts)
        si, sj = (np.clip(np.searchsorted(edges[k], pts[:, k], side="right") - 1, 0, n[k] - 1) for k in range(2))
        np.maximum.at(best, sj * n[0] + si, at)
    boxes = len(i)
    while time.perf_counter() - t0 < seconds and boxes < MAX_BOXES:
        gap = bound / np.where(best[cell] > 0, best[cell], np.nan)  # inf / nan: no value reached yet
        gap = np.where(np.isnan(gap), np.inf, gap)
        open_ = np.flatnonzero(gap > 1 + rtol)
        if not open_.size:
            break
        pick = open_[np.argsort(-gap[open_], kind="stable")[: BATCH // 2]]
        free = box_hi[pick] > box_lo[pick]
        s = np.where(free, smear[pick], 0.0)
        widest = np.argmax(np.where(free, (box_hi[pick] - box_lo[pick]) / np.where(hi > lo, hi - lo, 1.0), -1), axis=1)
        dim = np.where(s.max(axis=1) > 0, np.argmax(s, axis=1), widest)
        rows = np.arange(len(pick))
        cut = 0.5 * (box_lo[pick, dim] + box_hi[pick, dim])
        left_lo, left_hi = box_lo[pick].copy(), box_hi[pick].copy()
        right_lo, right_hi = box_lo[pick].copy(), box_hi[pick].copy()
        left_hi[rows, dim] = cut
        right_lo[rows, dim] = cut
        new_lo, new_hi = np.vstack([left_lo, right_lo]), np.vstack([left_hi, right_hi])
        new_cell = np.concatenate([cell[pick], cell[pick]])
        b, r, sm = _evaluate(evaluator, new_lo, new_hi)
        b = np.minimum(b, cap)
        boxes += len(new_lo)
        np.maximum.at(best, new_cell, r)
        keep = np.ones(len(cell), bool)
        keep[pick] = False
        box_lo, box_hi = np.vstack([box_lo[keep], new_lo]), np.vstack([box_hi[keep], new_hi])
        cell, bound = np.concatenate([cell[keep], new_cell]), np.concatenate([bound[keep], b])
        smear = np.vstack([smear[keep], sm])
    top = np.full(len(i), -np.inf)
    np.maximum.at(top, cell, bound)
    within = top <= (1 + rtol) * best

    def grid(values, up: bool):
        """Six significant digits, rounded outward (a bound up, a reached value down)."""

        def rounded(v):
            r = float(f"{v:.6g}")
            if (r < v) if up else (r > v):
                r = float(f"{v * (1 + 1e-6 if up else 1 - 1e-6):.6g}")
            return r

        return [[rounded(v) if np.isfinite(v) else None for v in row] for row in values.reshape(n[1], n[0])]

    return {
        "x_edges": [float(v) for v in edges[0]],
        "y_edges": [float(v) for v in edges[1]],
        "certified": grid(top, up=True),
        "reached": grid(best, up=False),
        "rtol": rtol,
        "cells_within_rtol": int(within.sum()),
        "cells": int(len(i)),
        "boxes": int(boxes),
        "seconds": round(time.perf_counter() - t0, 3),
        "over": "per (x, y) cell: max |objective entry| over every z and orientation of the box",
    }
