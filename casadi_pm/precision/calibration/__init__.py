"""Kinematic calibration: identify the geometric deviations of a built machine (a hexapod
or DH loops) from measurements, say what the measurements cannot identify, and where to
measure.

The model is the problem's, built with its geometric deviations
(:mod:`casadi_pm.model.geometric_errors`): ``p = [design; e]``, the design fixed at the
file's initial values.  Two kinds of measurement (:mod:`casadi_pm.spec.measurements`):

* **full poses** (q, P, orientation) of a **hexapod**: the residual is the closure itself
  with the pose known, the classic inverse-kinematics calibration.  Leg k:
  ``|t + R (c_k + dc_k) - (b_k + db_k)| - sign_k (q_k + offset_k + doffset_k)`` with
  ``t = P - R (P_platform + dP_platform)``: 6 residuals per measurement, no direct
  kinematics inside, exact derivatives by CasADi;
* **points** (q, P), and full poses of **DH loops** (whose unknowns are joint angles, not
  the pose, so the pose cannot be put into the closure): the residual is the modelled
  minus the measured P (3 per measurement), for a full pose followed by the rotation
  residual ``w = skew part of R_model R_measured^T`` (its vee: ``sin(angle) * axis``, the
  small rotation from the measured to the modelled orientation in the fixed frame, exactly
  differentiable), 6 per measurement.  The direct kinematics is inside: Newton on the
  closure, warm-started from the last iterate; the first iterate of a hexapod from the
  measured point, of DH loops by continuation in q (:meth:`Kinematics.continuation`) from
  the problem's analysed mode at its first pose, so every measurement is on that
  assembly branch.  Derivatives by the implicit-function theorem,
  ``dX/de = G_e - G_theta F_theta^-1 F_e`` (G: the platform point and vec R, F: the
  closure), and the rotation rows ``w_e = skew(dR/de R_measured^T)``, as
  :mod:`casadi_pm.precision.sensitivity` does for the error budget.

**Weights.**  Each row's measurement noise (``sigma`` on x, y, z; ``sigma_angle``;
``sigma_q``) is propagated to its residuals to first order,
``C_i = A_i diag(sigma^2) A_i^T`` with ``A_i`` the residual's Jacobian with respect to
the measured values; residuals and Jacobian are whitened by the Cholesky factor of
``C_i`` (generalised least squares).  Without sigma columns every residual has the same
weight and the variance is estimated from the fit.

**Which parameters.**  Those matching ``parameters`` (glob patterns); by default every
constant the ``tolerances`` section gives a tolerance > 0 (one without is exact on the
drawing), else every constant.  More equations than parameters are required.

**Identification.** Gauss-Newton in scaled parameters ``z = e / scale`` (``scale``: the
tolerance of each constant where the problem gives one, else one length unit), each step
the minimum-norm least-squares step of the truncated SVD of the whitened Jacobian ``J``:
singular values below :data:`SV_THRESHOLD` times the largest (exact derivatives put a
true null direction at ~1e-15 of it) span the *unidentifiable* combinations. They are
never absorbed silently: the estimate has no component along them (it stays at the
drawing there), and each is named, as a recognised motion (hexapod: the platform frame
shifted or rotated with every platform joint and P, the whole base shifted or rotated
against the base frame, one offset on every leg; DH loops: the offsets a passive joint's
own value absorbs, theta or s offsets traded between consecutive matrices about the same
z axis) or by a basis of what is left, each vector unit on one parameter and zero on the
other basis parameters (pivoted QR), named by its largest components. Steps are halved
while they do not reduce the cost with the weights of the current iterate held fixed (the
whitening depends on the geometry; re-computed at every trial point, the step need not be a
descent direction of what it is judged by); the weights are re-computed at each accepted
iterate, and the fit stops when the residual is orthogonal to the Jacobian's range or the
next step is below :data:`STD_TOL` of the estimate's standard deviation: the fit with the
weights of the estimate.

**Covariance** of the estimates: ``s0^2 scale (V_r S_r^-2 V_r^T) scale`` over the
identifiable subspace, with the variance factor ``s0^2 = |r_w|^2 / (M - rank)``
(a-posteriori; near 1 when the stated sigmas are right).

**Pose selection** (:func:`select_poses`): from the problem's workspace poses the N that
maximise the observability index O1 of Borm and Menq (1991),
``O1 = (s_1 s_2 ... s_r)^(1/r) / sqrt(N)`` over the r identifiable singular values of the
stacked identification Jacobian at the nominal geometry (unit weights), i.e. the
D-optimal design in the identifiable subspace: greedy addition, then exchange passes.
It needs platform poses to choose from: hexapods only (a DH problem's poses are actuator
values).

Modules, one concept each (the names above stay importable from this package):
:mod:`.result` (what a calibration returns), :mod:`.model` (the identification model),
:mod:`.parameters` (which deviations, their scales), :mod:`.residuals` (whitened
residuals and Jacobian), :mod:`.null_space` (naming the unidentifiable combinations),
:mod:`.identify` (Gauss-Newton, :func:`calibrate`), :mod:`.plausibility` (the fit's
warnings), :mod:`.calibrated` (the calibrated problem mapping), :mod:`.select` (pose
selection).  The report and the files are written by
:mod:`casadi_pm.output.calibration_report` and :mod:`casadi_pm.output.calibration_outputs`.
"""

from __future__ import annotations

from .calibrated import calibrated_mapping
from .identify import MAX_ITER, calibrate
from .model import SUPPORTED, IdentificationModel, check_supported, machine_size, nominal_geometry
from .null_space import name_null_space
from .parameters import reference_scales, select_columns
from .plausibility import fit_warnings
from .result import SV_THRESHOLD, CalibrationResult, Combination, PoseSelection, Residuals
from .select import PoseCandidates, observability, select_poses

__all__ = [
    "CalibrationResult",
    "Combination",
    "IdentificationModel",
    "MAX_ITER",
    "PoseCandidates",
    "PoseSelection",
    "Residuals",
    "SUPPORTED",
    "SV_THRESHOLD",
    "calibrate",
    "calibrated_mapping",
    "check_supported",
    "fit_warnings",
    "machine_size",
    "name_null_space",
    "nominal_geometry",
    "observability",
    "reference_scales",
    "select_columns",
    "select_poses",
]
