"""Which deviations a calibration identifies (glob patterns, else those with a tolerance > 0,
else all) and the scale of each (its tolerance, else one length unit)."""

from __future__ import annotations

import fnmatch
from typing import Optional, Sequence

import numpy as np

from ...errors import ProblemError
from ...model.geometric_errors import error_names


def _tolerance_values(problem, names) -> Optional[np.ndarray]:
    tol = getattr(problem, "tolerances", None)
    if tol is None or not callable(getattr(tol, "value", None)):
        return None
    return np.array([float(tol.value(n)) for n in names])


def select_columns(problem, patterns: Optional[Sequence[str]]) -> np.ndarray:
    """Indices into ``error_names(problem)`` of the deviations to identify: those matching
    any glob pattern (``base_joint_*``); without patterns, those the ``tolerances`` section
    gives a tolerance > 0 (a constant without one is exact on the drawing), else every one."""
    names = error_names(problem)
    if not patterns:
        tol = _tolerance_values(problem, names)
        if tol is not None and np.any(tol > 0):
            return np.flatnonzero(tol > 0)
        return np.arange(len(names))
    for p in patterns:
        if not any(fnmatch.fnmatchcase(n, p) for n in names):
            raise ProblemError(
                "parameters", f"{p!r} matches no geometric constant; they are named like {names[0]}, {names[-1]}"
            )
    return np.asarray([i for i, n in enumerate(names) if any(fnmatch.fnmatchcase(n, p) for p in patterns)], int)


def reference_scales(problem, names: Sequence[str]) -> np.ndarray:
    """Scale of each identified deviation (the columns of the Jacobian are multiplied by it, so
    singular values compare like with like): its tolerance (``tolerances:``) where > 0, else 1
    length unit."""
    tol = _tolerance_values(problem, names)
    if tol is None:
        return np.ones(len(names))
    return np.where(tol > 0, tol, 1.0)
