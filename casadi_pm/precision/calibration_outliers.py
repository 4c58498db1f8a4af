"""Measurement rows far off a calibration's fit, and which of them is most likely wrong.

A row is *suspect* when its largest whitened residual is more than :data:`OUTLIER_SIGMAS`
robust standard deviations (1.4826 x the median absolute whitened residual, which one bad
row cannot inflate) from zero.  One gross error flags more rows than its own: least squares
leans the estimate towards the bad row, which pushes rows that constrain the same
combinations off the fit (an actuator-reading error of 1 mm in the shipped example flags 13
rows).  So the row with the largest residual is named as the most likely outlier, and the
fit is redone without it, linearised at the estimate (the whitened Jacobian restricted to
the identifiable combinations, the other rows' residuals moved by the least-squares step
that drops it): the rows then back within the rule are said to follow from it, those still
off are suspects of their own.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

# A row whose largest whitened residual is this many robust standard deviations from zero is named.
OUTLIER_SIGMAS = 6.0
ROBUST_SIGMA = 1.4826  # the median absolute deviation of a normal sample times this is its standard deviation


def _row_scores(res_w, n_rows: int) -> np.ndarray:
    """Per row its largest |whitened residual| over the robust scale of them all (0 if the scale is 0)."""
    rows = np.abs(np.asarray(res_w, float)).reshape(n_rows, -1)
    scale = ROBUST_SIGMA * float(np.median(rows))
    return rows.max(axis=1) / scale if scale > 0 else np.zeros(n_rows)


def suspect_rows(res_w, lines) -> Tuple[Tuple[int, float], ...]:
    """(file line, largest |whitened residual| / robust scale) of the rows beyond
    :data:`OUTLIER_SIGMAS`, largest first."""
    worst = _row_scores(res_w, len(lines))
    bad = np.flatnonzero(worst > OUTLIER_SIGMAS)
    return tuple((int(lines[i]), float(worst[i])) for i in bad[np.argsort(-worst[bad])])


def rows_following(res_w, jac_identifiable, lines, outliers) -> Tuple[Tuple[int, ...], Tuple[int, ...]]:
    """Of the suspect rows other than the most likely one (``outliers[0]``): (the lines back
    within :data:`OUTLIER_SIGMAS` once it is left out of the fit, the lines still beyond).

    ``jac_identifiable``: the whitened Jacobian times the identifiable basis (M, rank), at
    the estimate, whose residuals ``res_w`` it is orthogonal to."""
    if len(outliers) < 2:
        return (), ()
    n = len(lines)
    per = len(res_w) // n
    worst = list(lines).index(outliers[0][0])
    keep = np.ones(n, bool)
    keep[worst] = False
    rows = np.repeat(keep, per)
    a, r = jac_identifiable[rows], np.asarray(res_w, float)[rows]
    step = np.linalg.lstsq(a, -r, rcond=None)[0]  # the least-squares step of the fit without the row
    kept_lines = [line for line, k in zip(lines, keep) if k]
    still = {line for line, _ in suspect_rows(r + a @ step, kept_lines)}
    others = [line for line, _ in outliers[1:]]
    return tuple(x for x in others if x not in still), tuple(x for x in others if x in still)


def outlier_warning(outliers, following, still_off, source) -> str:
    """The warning about the suspect rows: the most likely one and why the others are named."""
    first, ratio = outliers[0]
    text = (
        f"{len(outliers)} measurement(s) far off the fit (largest whitened residual over the robust scale above "
        f"{OUTLIER_SIGMAS:g}) in {source}: line {first} ({ratio:.3g} x) is the most likely outlier, the largest"
    )
    if len(outliers) == 1:
        return text + "; check or remove it and calibrate again"

    def shown(found):
        return ", ".join(f"line {line} ({v:.3g} x)" for line, v in found[:10]) + (
            f" and {len(found) - 10} more" if len(found) > 10 else ""
        )

    ratio_of = dict(outliers)
    if following:
        text += (
            f"; {shown([(x, ratio_of[x]) for x in following])} follow from it: the fit leans towards line {first}, "
            f"which pushes them off, and without line {first} (the fit redone, linearised) they are within "
            f"{OUTLIER_SIGMAS:g}"
        )
    if still_off:
        rest = shown([(x, ratio_of[x]) for x in still_off])
        text += f"; still off without line {first}, suspects of their own: {rest}"
    return text + f"; check or remove line {first} first and calibrate again"
