"""The monotonicity test of interval global optimisation (Hansen, "Global Optimization Using
Interval Analysis", 1992, ch. 12): a box's bound of one function taken on a face of the box.

Where the enclosure of ``df/dx_k`` over a box X is ``>= 0`` (``<= 0``), ``f`` does not decrease
(increase) along ``x_k`` anywhere in X, so the maximum of ``f`` over X is reached on the face
``x_k = hi_k`` (``lo_k``): moving a point of X to that face, coordinate by coordinate, never
lowers ``f``. The maximum over the box is the maximum over that face, and the face is enclosed
as a box with a degenerate coordinate; a box monotone in all six coordinates reduces to one
corner, whose point enclosure is tight to rounding. On the face the slopes are enclosed
again (over a smaller box, so more of them have a sign) and the face is reduced further, up
to ``ROUNDS`` times.

Without it a maximum on a corner of the box (the optimum's worst entries and its touching
joint cones are all there: measured on the H-811-class box, every coordinate of their
gradients nonzero) is bounded by the centred forms only to first or second order of the box
width, and a cone row touching 0 to the solver's tolerance needs boxes of ~1e-4 of the
box's width around the corner.

The functions (certify/box_eval.py, ``Bounded``): the objective's ``|e_l|`` (where the sign of
``e_l`` is proved on the box), the cone rows' ``-g_l`` and the strokes' excesses. Per box and
family the test follows the tightest function: its face ``R`` bounds it and every other
function of the family whose slopes agree on the coordinates fixed (its maximum over the box
is then also on ``R``), and when the tightest one changes to a function ``R`` does not bound,
the test starts again from the whole box for that function. Every face of a batch is
enclosed in one evaluation. The faces' midpoints are poses of the box, so their point
verdicts (values reached, constraints violated) hold for the box too.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

ROUNDS = 3  # face reductions per box and family (6 coordinates: a corner in 1-3 rounds, measured)
FAMILIES = ("objective", "strokes", "cones")


class _Chain:
    """The monotonicity test of one family over the boxes of a batch."""

    def __init__(self, enc, name: str, want, threshold: float):
        self.name = name
        self.base = getattr(enc, name)
        self.box_lo, self.box_hi = enc.lo, enc.hi
        self.lo, self.hi = enc.lo.copy(), enc.hi.copy()  # the face the test is on, per box
        self.upper = self.base.upper.copy()
        self.mask = np.ones(self.upper.shape, bool)  # function l's max over the box is on the face
        self.slope_lo, self.slope_hi = self.base.slope_lo.copy(), self.base.slope_hi.copy()
        self.smear = self.base.smear.copy()
        self.want = want
        self.threshold = threshold

    def plan(self):
        """The boxes to reduce (indices), their faces and which functions each face bounds."""
        n = self.upper.shape[0]
        rows = np.arange(n)
        worst = np.argmax(self.upper * self.base.scale, axis=1)
        need = self.want & (self.upper[rows, worst] > self.threshold)
        restart = need & ~self.mask[rows, worst]
        if restart.any():
            self.lo[restart], self.hi[restart] = self.box_lo[restart], self.box_hi[restart]
            self.mask[restart] = True
            self.slope_lo[restart], self.slope_hi[restart] = self.base.slope_lo[restart], self.base.slope_hi[restart]
            self.smear[restart] = self.base.smear[restart]
        s_lo, s_hi = self.slope_lo[rows, worst], self.slope_hi[rows, worst]
        free = self.lo < self.hi
        up = free & (s_lo >= 0)  # max on x_k = hi_k
        down = free & ~up & (s_hi <= 0)  # max on x_k = lo_k
        todo = np.flatnonzero(need & (up | down).any(axis=1))
        up, down = up[todo], down[todo]
        lo, hi = self.lo[todo], self.hi[todo]
        face_lo, face_hi = np.where(up, hi, lo), np.where(down, lo, hi)
        agrees = ((self.slope_lo[todo] >= 0) | ~up[:, None, :]) & ((self.slope_hi[todo] <= 0) | ~down[:, None, :])
        return todo, face_lo, face_hi, agrees.all(axis=2)

    def update(self, plan, fam) -> None:
        """Take the enclosures ``fam`` over the faces of ``plan``."""
        todo, face_lo, face_hi, agrees = plan
        self.lo[todo], self.hi[todo] = face_lo, face_hi
        mask = self.mask[todo] & agrees
        self.mask[todo] = mask
        self.upper[todo] = np.where(mask, np.minimum(self.upper[todo], fam.upper), self.upper[todo])
        self.slope_lo[todo], self.slope_hi[todo], self.smear[todo] = fam.slope_lo, fam.slope_hi, fam.smear

    def result(self):
        """The family with its refined bounds; the smear of each function bounded on a face is
        the face's (its fixed coordinates 0: bisecting them does not move the maximum)."""
        smear = np.where(self.mask[..., None], self.smear, self.base.smear)
        return replace(self.base, upper=self.upper, smear=smear)


def refine(enclose, enc, threshold: float, need=None):
    """``enc`` (a BoxEnclosure of n boxes) with the bounds of its families refined on faces;
    and per box the number of faces enclosed. ``enclose(lo, hi)`` encloses a batch of boxes;
    ``threshold``: the objective's bound that decides a box (no test below it); ``need``:
    per family an (n,) bool of the boxes for which it is still open (all by default)."""
    n = enc.mid.shape[0]
    reduced = np.zeros(n, int)
    need = {} if need is None else need
    chains = []
    for name in FAMILIES:
        if getattr(enc, name) is None:
            continue
        want = np.asarray(need.get(name, np.ones(n, bool)), bool)
        if name == "objective":  # |e| is differentiable on the box only where A is regular on it
            chains.append(_Chain(enc, name, want & enc.regular, threshold))
        else:
            chains.append(_Chain(enc, name, want, 0.0))
    for _ in range(ROUNDS):
        plans = [chain.plan() for chain in chains]
        todo = np.concatenate([p[0] for p in plans])
        if not todo.size:
            break
        faces = enclose(np.vstack([p[1] for p in plans]), np.vstack([p[2] for p in plans]))
        at = 0
        for chain, plan in zip(chains, plans):
            part = faces.take(slice(at, at + plan[0].size))
            at += plan[0].size
            chain.update(plan, getattr(part, chain.name))
            _merge_points(enc, plan[0], part)
        np.add.at(reduced, todo, 1)
    for chain in chains:
        setattr(enc, chain.name, chain.result())
    return enc, reduced


def _merge_points(enc, index, part) -> None:
    """The point verdicts of faces (their midpoints and corners are poses of the boxes)."""
    better = part.reached > enc.reached[index]
    enc.reached[index[better]] = part.reached[better]
    enc.reached_pose[index[better]] = part.reached_pose[better]
    for fail, pose in (("strokes_fail", "strokes_fail_pose"), ("cones_fail", "cones_fail_pose")):
        new = getattr(part, fail) & ~getattr(enc, fail)[index]
        if new.any():
            getattr(enc, fail)[index[new]] = True
            poses = getattr(enc, pose).copy()
            poses[index[new]] = getattr(part, pose)[new]
            setattr(enc, pose, poses)
