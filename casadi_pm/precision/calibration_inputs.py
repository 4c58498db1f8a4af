"""What a calibration's measurement rows can be trusted to say, judged before and after the fit.

**Absurd values** (:func:`check_magnitudes`, before any computation): relative to the
machine's size S (the largest distance of a joint centre from its frame's origin, on the
drawing), an actuator value or a coordinate x, y, z beyond :data:`ABSURD_SIZES` x S, a
``sigma`` or ``sigma_q`` above S or other than 0 below :data:`EXACT_SIGMA` x S, a ``sigma_angle``
above :data:`ABSURD_SIGMA_ANGLE` rad or other than 0 below :data:`EXACT_SIGMA` rad, or an
angle beyond :data:`ABSURD_ANGLE` rad is no measurement of this machine (a unit or
column mix-up, a corrupted line): it is refused with its ``file:line:column``.  Left in,
such a value overflowed the residuals to inf (a "converged" fit with every deviation
"0 +- inf") or whitened every equation to zero ("0 +- 0").

**Copied rows** (:func:`copied_rows_warning`, after the fit): rows whose measured values
are identical to an earlier row's, to the last digit, are copies, not repeated
measurements (a repeated measurement differs by its noise).  The fit counts each copy as
an independent measurement, so its standard deviations are too small; when the distinct
rows give no more equations than identifiable combinations, the variance factor is
estimated from copies alone and no standard deviation means anything (50 copies of one
row gave 6 "identified" deviations with a standard deviation of 1e-17 m).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import ProblemError
from ..spec.measurements import ANGLES, POSITION, SIGMAS, MeasurementError, Measurements

ABSURD_SIZES = 1e3  # an actuator value or coordinate beyond this many machine sizes is refused
ABSURD_SIGMA_ANGLE = 1.0  # rad: an orientation known to worse than this is no measurement
ABSURD_ANGLE = 1e3  # rad: angles are read in radians; beyond this they are not angles of a pose
# a sigma other than 0 (exact) below this many S (rad for sigma_angle) is below the rounding of the
# values themselves (2e-16 S); whitened by it, the residuals overflowed ("converged", std nan)
EXACT_SIGMA = 1e-15


def _refuse(meas: Measurements, row: int, column: str, message: str) -> ProblemError:
    """The error for ``column`` of ``row``: ``file:line:column`` (as the file's other errors) when
    the measurements were read from a file, else the line and the column's name."""
    if meas.field_columns is not None and column in meas.canonical_columns:
        col = int(meas.field_columns[row, meas.canonical_columns.index(column)])
        return MeasurementError(meas.source, meas.lines[row], col, message)
    return ProblemError(f"line {meas.lines[row]}, column {column}", message, source=meas.source)


def check_magnitudes(meas: Measurements, size: float, actuators) -> None:
    """Refuse a non-finite or absurd value (see the module docstring) with its file:line:column."""
    limit = ABSURD_SIZES * size
    rule = f"(the machine's size S = {size:.3g}: the joint centres' largest distance from their frame's origin)"
    blocks = [(meas.q, list(actuators)), (meas.point, list(POSITION))]
    if meas.euler is not None:
        blocks.append((meas.euler, list(ANGLES)))
    if meas.sigma is not None:
        blocks.append((meas.sigma, list(SIGMAS)))
    for values, names in blocks:
        bad = ~np.isfinite(values)
        if bad.any():
            row, col = (int(v[0]) for v in np.nonzero(bad))
            raise _refuse(meas, row, names[col], f"{names[col]}: expected a finite number, found {values[row, col]}")
    checks = [(meas.q, list(actuators), 0.0, limit, f"|value| <= {ABSURD_SIZES:g} S {rule}")]
    checks.append((meas.point, list(POSITION), 0.0, limit, f"|coordinate| <= {ABSURD_SIZES:g} S {rule}"))
    if meas.euler is not None:
        checks.append((meas.euler, list(ANGLES), 0.0, ABSURD_ANGLE, f"|angle| <= {ABSURD_ANGLE:g} rad"))
    if meas.sigma is not None:
        sig, exact = meas.sigma, EXACT_SIGMA
        length = f"0 or a standard deviation between {exact:g} S and S {rule}"
        checks.append((sig[:, [0]], ["sigma"], exact * size, size, length))
        checks.append((sig[:, [2]], ["sigma_q"], exact * size, size, length))
        checks.append((sig[:, [1]], ["sigma_angle"], exact, ABSURD_SIGMA_ANGLE, f"0 or between {exact:g} and 1 rad"))
    for values, names, low, high, expected in checks:
        magnitude = np.abs(values)
        out = (magnitude > high) | ((magnitude > 0) & (magnitude < low))
        if out.any():
            row = int(np.flatnonzero(out.any(axis=1))[0])
            col = int(np.flatnonzero(out[row])[0])
            raise _refuse(
                meas,
                row,
                names[col],
                f"{names[col]}: expected {expected}, found {values[row, col]:.6g}: no measurement of this machine "
                "(other units? a column mix-up?)",
            )


def copied_rows_warning(meas: Measurements, equations_per_row: int, rank: int) -> Optional[str]:
    """A warning when rows are exact copies of earlier ones (see the module docstring), else None."""
    values = [meas.q, meas.point] + ([meas.euler] if meas.euler is not None else [])
    rows = np.hstack(values)
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    inverse = np.asarray(inverse).ravel()
    copies = [k for k in range(meas.n) if first[inverse[k]] != k]
    if not copies:
        return None
    shown = ", ".join(f"line {meas.lines[k]} = line {meas.lines[first[inverse[k]]]}" for k in copies[:5])
    more = f" and {len(copies) - 5} more" if len(copies) > 5 else ""
    distinct = meas.n - len(copies)
    text = (
        f"{len(copies)} of the {meas.n} rows are exact copies of earlier rows ({shown}{more}) of {meas.source}: "
        "a copy is not an independent measurement (a repeated one differs by its noise), but the fit counts it "
        "as one"
    )
    if distinct * equations_per_row <= rank:
        return text + (
            f"; the {distinct} distinct row(s) give {distinct * equations_per_row} equations for {rank} identified "
            "combinations, no redundancy: the residuals, the variance factor and every standard deviation are "
            "not meaningful"
        )
    return text + ", so the standard deviations are too small and not meaningful: remove the copies and calibrate again"
