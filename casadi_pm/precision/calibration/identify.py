"""The identification: Gauss-Newton in scaled parameters on the truncated SVD of the
whitened Jacobian (step halving with the weights held fixed, the weights re-computed at
each accepted iterate), the covariance over the identifiable subspace, and the
:class:`~.result.CalibrationResult` (:func:`calibrate`)."""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from ...errors import KinematicsError, ProblemError
from ...progress import Progress
from ...spec.measurements import Measurements
from ..calibration_inputs import check_magnitudes, copied_rows_warning
from ..calibration_outliers import rows_following, suspect_rows
from .model import IdentificationModel, machine_size
from .null_space import _components, name_null_space
from .parameters import reference_scales, select_columns
from .plausibility import fit_warnings
from .residuals import _Residuals
from .result import SV_THRESHOLD, CalibrationResult, Combination, Residuals

MAX_ITER = 30
ORTHOGONALITY_TOL = 1e-10  # |U_r^T r| / |r|: the residual is orthogonal to the Jacobian's range
STEP_TOL = 1e-10  # a Gauss-Newton step this small (scaled parameters, relative to 1 + |z|) changes nothing
# The fit has converged when the next Gauss-Newton step is below this fraction of the estimate's standard
# deviation in every direction (|U_r^T r_w| <= STD_TOL s0, the step in the metric of the covariance): its
# predicted decrease of the cost, (STD_TOL s0)^2, is then below the cost's rounding, where step halving
# could no longer tell a decrease from noise (noisy data with an outlier stopped there, "not converged")
STD_TOL = 1e-6


def _stats(res, res_w) -> Residuals:
    return Residuals(
        rms=float(np.sqrt(np.mean(res**2))),
        max=float(np.max(np.abs(res))),
        weighted_rms=float(np.sqrt(np.mean(res_w**2))),
    )


def calibrate(
    problem,
    measurements: Measurements,
    parameters: Optional[Sequence[str]] = None,
    threshold: float = SV_THRESHOLD,
    max_iter: int = MAX_ITER,
) -> CalibrationResult:
    """Identify the deviations named by ``parameters`` (glob patterns; all by default)."""
    im = IdentificationModel(problem)
    if measurements.q.shape[1] != im.na:
        raise ProblemError("measurements", f"expected {im.na} actuator columns, found {measurements.q.shape[1]}")
    check_magnitudes(measurements, machine_size(im), problem.actuators)  # before anything is computed from them
    cols = select_columns(problem, parameters)
    names = tuple(im.names[i] for i in cols)
    scale = reference_scales(problem, names)
    fun = _Residuals(im, measurements, cols, scale)
    e = np.zeros(len(im.names))
    res, res_w, jac, weights = fun(e)
    before = _stats(res, res_w)
    m_eq = res.size
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    rank = int(np.sum(s > threshold * s[0])) if s.size and s[0] > 0 else 0
    per = m_eq // measurements.n
    if m_eq <= len(cols):  # fewer equations than parameters: "unidentifiable" would only mean "too few rows"
        raise ProblemError(
            "measurements",
            f"{measurements.n} measurements give {m_eq} equations for {len(cols)} parameters; measure at least "
            f"{len(cols) // per + 1} poses (more equations than parameters), or identify fewer (--parameters)",
            source=measurements.source,
        )
    z = np.zeros(len(cols))
    cost = float(res_w @ res_w)
    converged, it = False, 0
    with Progress("calibration (Gauss-Newton)", max_iter, "iteration", bound=True) as prog:
        for it in range(1, max_iter + 1):
            ur = u[:, :rank].T @ res_w
            if np.linalg.norm(ur) <= max(
                ORTHOGONALITY_TOL * float(np.linalg.norm(res_w)), STD_TOL * math.sqrt(cost / (m_eq - rank)), 1e-300
            ):
                converged, it = True, it - 1
                break
            dz = -vt[:rank].T @ (ur / s[:rank])
            if np.linalg.norm(dz) <= STEP_TOL * (1 + np.linalg.norm(z)):  # rounding level (exact data): done
                converged, it = True, it - 1
                break
            lam = 1.0
            while lam > 1e-6:
                zc = z + lam * dz
                ec = e.copy()
                ec[cols] = zc * scale
                # the weights of this iterate held fixed: the step is a Gauss-Newton step of this cost, so
                # halving it finds a decrease (with the weights re-computed at each trial point it need not,
                # and near the fit it did not, an outlier's weight changing more than the cost)
                rc, rwc, jc, _ = fun(ec, weights)
                cc = float(rwc @ rwc)
                if cc <= cost or lam * np.linalg.norm(dz) < 1e-14 * (1 + np.linalg.norm(z)):
                    break
                lam /= 2
            else:
                break
            step = np.linalg.norm(zc - z)
            z, e, res, res_w, jac = zc, ec, rc, rwc, jc
            if weights is not None:  # the next outer iteration: the weights of the new iterate
                res, res_w, jac, weights = fun(e)
            cost = float(res_w @ res_w)
            u, s, vt = np.linalg.svd(jac, full_matrices=False)
            prog.step(cost=f"{cost:.6g}")
            if step <= 1e-13 * (1 + np.linalg.norm(z)):
                converged = True
                break
    if not (np.all(np.isfinite(res_w)) and math.isfinite(cost)):  # never a "converged" fit of inf residuals
        rows = np.abs(res_w.reshape(measurements.n, -1))
        k = int(np.argmax(np.where(np.isfinite(rows), rows, np.inf).max(axis=1)))
        raise KinematicsError(
            f"the whitened residuals overflow (largest on line {measurements.lines[k]} of {measurements.source}): "
            "the values and sigmas together are beyond floating point; check that row's units and sigmas"
        )
    after = _stats(res, res_w)
    dof = m_eq - rank
    s0sq = cost / dof
    vr, sr = vt[:rank].T, s[:rank]
    cov_z = s0sq * (vr / sr**2) @ vr.T
    cov = cov_z * np.outer(scale, scale)
    null = vt[rank:].T
    o1 = float(np.exp(np.mean(np.log(sr))) / math.sqrt(measurements.n)) if rank else 0.0
    offsets = {n: float(e[im.names.index(n)]) for n in im.names if n.startswith("leg_offset_")}
    outliers = suspect_rows(res_w, measurements.lines)
    explained = rows_following(res_w, jac @ vr, measurements.lines, outliers)
    warnings = fit_warnings(problem, im, measurements, names, z * scale, converged, it, s0sq, outliers, explained)
    copied = copied_rows_warning(measurements, per, rank)
    warnings += (copied,) if copied else ()
    return CalibrationResult(
        problem=problem.name,
        kind=measurements.kind,
        method=_method(im, measurements.kind),
        n_measurements=measurements.n,
        n_equations=m_eq,
        parameters=names,
        scale=scale,
        estimate=z * scale,
        std=np.sqrt(np.clip(np.diag(cov), 0, None)),
        covariance=cov,
        singular_values=s,
        threshold=threshold,
        rank=rank,
        identifiable_basis=vr,
        unidentifiable=name_null_space(im, null, cols, scale),
        before=before,
        after=after,
        variance_factor=float(s0sq),
        weighted=measurements.sigma is not None,
        iterations=it,
        converged=converged,
        observability={
            "O1": o1,
            "O3_smallest_sv": float(sr[-1]) if rank else 0.0,
            "condition": float(sr[0] / sr[-1]) if rank else math.inf,
        },
        residual_unit=_residual_unit(im, measurements.kind),
        weakest=(
            Combination("least well identified", _components(names, vr[:, -1]), False),
            float(math.sqrt(s0sq) / sr[-1]),
        )
        if rank
        else None,
        leg_offsets=offsets,
        calibrated=None,
        warnings=warnings,
        outliers=outliers,
    )


def _method(im: IdentificationModel, kind: str) -> str:
    if kind == "point":
        return "direct kinematics: measured point against the modelled point"
    if im.kind == "hexapod":
        return "inverse kinematics: leg-length closure with the measured pose"
    return "direct kinematics: measured pose against the modelled pose (point and small rotation)"


def _residual_unit(im: IdentificationModel, kind: str) -> str:
    if kind == "point":
        return "point position"
    return "leg length" if im.kind == "hexapod" else "point position and rotation (rad), together"
