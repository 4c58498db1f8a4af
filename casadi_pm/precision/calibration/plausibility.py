"""What makes a calibration doubtful, in words a user can act on (:func:`fit_warnings`):
no convergence, residuals far above the stated noise, outlier rows, angles that look like
degrees, deviations far beyond their tolerances or the machine's size."""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from ..calibration_outliers import outlier_warning
from .model import machine_size
from .parameters import _tolerance_values

# An identified deviation this many times its tolerance (or, without tolerances, this share
# of the machine's size for a length, this many rad for an angle) is implausible.
IMPLAUSIBLE_TOLERANCES = 10.0
IMPLAUSIBLE_SIZE_SHARE = 0.05
IMPLAUSIBLE_ANGLE = 0.05


def fit_warnings(
    problem, im, meas, names, estimate, converged, iterations, s0sq, outliers, explained=((), ())
) -> Tuple[str, ...]:
    """What makes a calibration doubtful, in words a user can act on: no convergence,
    residuals far above the stated noise, rows that look like outliers (the most likely one
    first, ``explained``: the others that follow from it, those that do not), angles that
    look like degrees, deviations far beyond their tolerances or the machine's size."""
    out = []
    if not converged:
        out.append(
            f"Gauss-Newton did not converge in {iterations} iterations: the estimate is the last iterate, not a fit"
        )
    if meas.sigma is not None and s0sq > 9.0:
        out.append(
            f"the residuals are {math.sqrt(s0sq):.3g} times the stated noise (variance factor {s0sq:.3g}): outliers, "
            "a measurement in other units, or the wrong problem file"
        )
    if outliers:
        following, still_off = explained
        out.append(outlier_warning(outliers, following, still_off, meas.source))
    if meas.euler is not None and np.max(np.abs(meas.euler)) > 2 * math.pi:
        out.append(
            f"measured angles up to {np.max(np.abs(meas.euler)):.3g}: angles are read in radians; were these degrees?"
        )
    tol = _tolerance_values(problem, list(names))
    size = machine_size(im)
    far = []
    for i, n in enumerate(names):
        v = abs(float(estimate[i]))
        angle = n.endswith((".theta", ".alpha"))
        if tol is not None and tol[i] > 0:
            if v > IMPLAUSIBLE_TOLERANCES * tol[i]:
                far.append((v / tol[i], f"{n} = {estimate[i]:.3g} ({v / tol[i]:.3g} x its tolerance {tol[i]:.3g})"))
        elif (angle and v > IMPLAUSIBLE_ANGLE) or (not angle and v > IMPLAUSIBLE_SIZE_SHARE * size):
            share = f"{v:.3g} rad" if angle else f"{100 * v / size:.3g} % of the machine's size {size:.3g}"
            far.append((v, f"{n} = {estimate[i]:.3g} ({share})"))
    if far:
        far.sort(key=lambda t: -t[0])
        out.append(
            "implausibly large deviations: "
            + "; ".join(t[1] for t in far[:5])
            + (f"; and {len(far) - 5} more" if len(far) > 5 else "")
            + ": check the problem file, the units and the measurements before using calibrated.yaml"
        )
    return tuple(out)
