"""``constraints.min_frequency`` from a start below it: a check before the solve and a
continuation on the bound.

Why: a start below f_min begins outside the frequency rows' feasible set.  With the rows as
the LDL pivots of A (before: :mod:`casadi_pm.precision.frequency` says why the leading minors
now) a pivot there has a pole where an earlier one vanishes, and IPOPT from such a start ended
at its iteration limit in the restoration phase (problems/hexapod_payload.yaml on 24 poses
with 27.2 or 27.5 Hz, start 26.88 Hz: 200 iterations, pivot rows of -1.17 at the start; now 19
and 21 iterations, tests/oracles/test_frequency_start.py).  The continuation is the fallback
for what the rows alone do not solve.

The check (:func:`frequency_reach`): the first frequency (min over the poses, NumPy's
eigensolver of results/loads.py's path) at the start, and at the corners and a few Sobol
points of the design box; it says how far the start is, and when none of those designs
meets f_min, that the bound may not be attainable within the bounds (a sample, not a proof:
the optimum may lie between them).

The continuation (:func:`continuation_bounds`, used by :mod:`.optimize` when the solve at the
file's bound from such a start does not converge; ``solver.frequency_continuation: false``
turns it off): the problem is solved first with the bound relaxed just below the start's
frequency f_0 (the start meets it strictly), then with the bound raised in ``STEPS`` even
steps to f_min, each solve warm-started from the previous one's design and configurations; a
step that does not converge is followed from the last converged one.  The last step is the
file's problem itself, and its outcome is the run's, converged or not (the steps recorded,
with each converged step's design: when the file's bound fails, the last of them is a design
that meets the highest bound reached).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from ..precision.stiffness import load_model
from .sobol import Sobol

STEPS = 3  # bounds f_0 + (f_min - f_0) j / STEPS, j = 0 .. STEPS (j = STEPS: the file's problem)
SOBOL_POINTS = 16  # designs of the check beside the box's corners
MAX_CORNERS = 64  # 2^6: more design variables, corners are not all tried
CONTINUE_BELOW = 1 - 1e-6  # the start's first frequency below f_min by more than this (relative)
RELAX = 1e-3  # the first bound this much below the start's frequency: its pivots then keep a margin (at
# the start's own frequency its last pivot is 0, below EPS, and IPOPT starts infeasible again)


def first_frequencies(problem, analyzer, design, poses) -> np.ndarray:
    """(K,) Hz: the first natural frequency at each analysed pose of ``design`` (the payload on
    the legs, NumPy's eigensolver: :meth:`~casadi_pm.precision.stiffness.LoadModel.batch`)."""
    kin = analyzer.kin
    p = np.asarray(design, float)
    confs = [pa.configuration for pa in poses]
    frames = [kin.pose(c.theta, c.q, p) for c in confs]
    jacs = [kin.jacobian(c.theta, c.q, p) for c in confs]
    rots = [np.asarray(f[1], float) for f in frames]
    euls = [np.asarray(f[2], float).ravel() for f in frames]
    plats = [np.asarray(f[4], float) for f in frames]
    points = [np.asarray(f[0], float).ravel() for f in frames]
    qs = [np.asarray(c.q, float) for c in confs]
    bases = [np.asarray(f[3], float) for f in frames]
    loads = load_model(problem).batch(jacs, qs, rots, euls, plats=plats, points=points, bases=bases)
    if loads.frequencies is None:
        raise ValueError("min_frequency needs a payload and six legs (spec/loads.py refuses the others)")
    return loads.frequencies[:, 0]


@dataclass
class FrequencyReach:
    """What :func:`frequency_reach` found, in Hz."""

    required: float  # f_min
    start: float  # min over the poses at the start
    start_pose: int  # 1-based
    best: Optional[float]  # the largest min-over-poses first frequency of the sampled designs
    best_design: Optional[dict]
    sampled: int  # designs analysed (the start not counted); failed analyses not counted
    failed: int
    continuation: bool = True  # solver.frequency_continuation

    @property
    def start_meets(self) -> bool:
        return self.start >= self.required * CONTINUE_BELOW

    @property
    def reachable(self) -> bool:
        """Whether the start or a sampled design meets the bound."""
        return self.start_meets or (self.best is not None and self.best >= self.required)

    def lines(self) -> List[str]:
        """The notice: empty when the start meets the bound."""
        if self.start_meets:
            return []
        f, s = self.required, self.start
        out = [
            f"min_frequency {f:.6g} Hz: the start's first natural frequency is {s:.6g} Hz (pose {self.start_pose}), "
            f"{100 * (f - s) / f:.3g} % below"
            + (
                f"; should the solve at {f:.6g} Hz fail, it is solved again with the bound relaxed to "
                f"{s * (1 - RELAX):.6g} Hz and raised to {f:.6g} Hz in {STEPS} warm-started steps"
                if self.continuation
                else ""
            )
        ]
        if self.best is None:
            out.append(f"  no design of the check's {self.sampled + self.failed} could be analysed")
        elif self.best >= f:
            out.append(f"  {self.sampled} designs sampled in the design bounds: the best reaches {self.best:.6g} Hz")
        else:
            out.append(
                f"  the bound may be out of reach: none of {self.sampled} designs sampled in the design bounds "
                f"(corners and Sobol points) meets it, the best has {self.best:.6g} Hz at "
                + ", ".join(f"{k} = {v:.6g}" for k, v in (self.best_design or {}).items())
                + "; lower constraints.min_frequency or widen the design bounds if the solve ends infeasible"
            )
        return out


def sampled_designs(problem) -> np.ndarray:
    """(N, d) the design box's corners (up to MAX_CORNERS) and SOBOL_POINTS Sobol points in it."""
    lo = np.array([d.lower for d in problem.design], float)
    hi = np.array([d.upper for d in problem.design], float)
    corners = [np.where(np.array(bits, bool), hi, lo) for bits in itertools.product((0, 1), repeat=len(lo))]
    inner = lo + (hi - lo) * Sobol(len(lo), scramble=True, seed=23).random(SOBOL_POINTS)
    return np.vstack([np.array(corners[:MAX_CORNERS]), inner])


def frequency_reach(problem, analyzer, initial_poses) -> Optional[FrequencyReach]:
    """The check of the module docstring; None without ``constraints.min_frequency``."""
    from ..errors import KinematicsError

    f_min = problem.constraints.min_frequency
    if f_min is None:
        return None
    p0 = np.asarray(problem.design_initial, float)
    firsts = first_frequencies(problem, analyzer, p0, initial_poses)
    k = int(np.argmin(firsts))
    reach = FrequencyReach(
        float(f_min), float(firsts[k]), k + 1, None, None, 0, 0, bool(problem.solver.frequency_continuation)
    )
    if reach.start_meets or not problem.design:
        return reach
    for p in sampled_designs(problem):
        try:
            value = float(np.min(first_frequencies(problem, analyzer, p, analyzer.analyze_design(p))))
        except (KinematicsError, ValueError, np.linalg.LinAlgError):
            reach.failed += 1
            continue
        reach.sampled += 1
        if reach.best is None or value > reach.best:
            reach.best, reach.best_design = value, {d.name: float(v) for d, v in zip(problem.design, p)}
    return reach


def continuation_bounds(f_start: float, f_min: float, steps: int = STEPS) -> List[float]:
    """The relaxed bounds solved before the file's: f_0, then the STEPS - 1 between f_0 and f_min."""
    f0 = f_start * (1 - RELAX)
    return [float(v) for v in np.linspace(f0, f_min, steps + 1)[:-1]]


def with_min_frequency(problem, f_min: float):
    """``problem`` with constraints.min_frequency = ``f_min``."""
    return dataclasses.replace(problem, constraints=dataclasses.replace(problem.constraints, min_frequency=f_min))
