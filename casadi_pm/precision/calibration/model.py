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
  :mod:`.sensitivity` does for the error budget.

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
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Dict, List, Optional, Sequence, Tuple

import casadi as ca
import numpy as np
import scipy.linalg

from ...errors import KinematicsError, ProblemError
from ...model import ModelFunctions
from ...model.frontends import build_model, initial_guess
from ...model.geometric_errors import DH_FIELDS, error_names
from ...model.rotations import euler_angles, rotation
from ...numeric.evaluate import NumericFunction
from ...numeric.kinematics import Configuration, Kinematics
from ...progress import Progress
from ...spec.expr import resolve_all
from ...spec.measurements import Measurements
from ..calibration_inputs import check_magnitudes, copied_rows_warning
from ..calibration_outliers import outlier_warning, rows_following, suspect_rows

SV_THRESHOLD = 1e-8  # relative to the largest singular value: below it a direction is unidentifiable
RECOGNISED = 0.999  # |projection| of a named motion on the null space above which it is named
MAX_ITER = 30
ORTHOGONALITY_TOL = 1e-10  # |U_r^T r| / |r|: the residual is orthogonal to the Jacobian's range
STEP_TOL = 1e-10  # a Gauss-Newton step this small (scaled parameters, relative to 1 + |z|) changes nothing
# The fit has converged when the next Gauss-Newton step is below this fraction of the estimate's standard
# deviation in every direction (|U_r^T r_w| <= STD_TOL s0, the step in the metric of the covariance): its
# predicted decrease of the cost, (STD_TOL s0)^2, is then below the cost's rounding, where step halving
# could no longer tell a decrease from noise (noisy data with an outlier stopped there, "not converged")
STD_TOL = 1e-6
FK_TOL = 1e-12
FK_MAX_ITER = 40
MAX_CONDITION = 1e8
TINY = 1e-30  # relative size of a Jacobian entry below which it is a rounding-level zero


# ----------------------------------------------------------------------------- result types


@dataclass(frozen=True)
class Combination:
    """A parameter combination the measurements cannot identify."""

    description: str
    components: Tuple[Tuple[str, float], ...]  # (parameter, coefficient), unit vector in the scaled parameters
    recognised: bool  # a named motion of the frames (True) or a bare null direction (False)

    def formula(self, terms: int = 8) -> str:
        shown = [(n, c) for n, c in self.components if abs(c) >= 0.05 * abs(self.components[0][1])][:terms]
        text = " ".join(f"{'+' if c >= 0 else '-'} {abs(c):.3g} {n}" for n, c in shown).lstrip("+ ")
        more = len([c for _, c in self.components if abs(c) > 1e-12]) - len(shown)
        return text + (f" + ... ({more} more)" if more > 0 else "")


@dataclass(frozen=True)
class Residuals:
    rms: float  # natural units (leg length or point distance), unweighted
    max: float
    weighted_rms: float  # of the whitened residuals (~1 at the noise level when sigmas are given)


@dataclass(frozen=True)
class CalibrationResult:
    """Everything a calibration found; ``to_json()`` is calibration.json."""

    problem: str
    kind: str  # "pose" or "point"
    method: str
    n_measurements: int
    n_equations: int
    parameters: Tuple[str, ...]  # the identified deviations (columns), in order
    scale: np.ndarray  # reference scale of each parameter (tolerance or 1)
    estimate: np.ndarray  # identified deviation of each parameter (minimum-norm in the scaled parameters)
    std: np.ndarray  # standard deviation of each estimate (0 along what cannot be identified)
    covariance: np.ndarray
    singular_values: np.ndarray  # of the whitened, scaled identification Jacobian at the estimate
    threshold: float  # relative singular-value threshold
    rank: int
    identifiable_basis: np.ndarray  # (n, rank) orthonormal, scaled parameters: the identifiable combinations
    unidentifiable: Tuple[Combination, ...]
    before: Residuals
    after: Residuals
    variance_factor: float  # s0^2 of the fit
    weighted: bool  # sigma columns were given
    iterations: int
    converged: bool
    observability: Dict[str, float]
    residual_unit: str
    weakest: Optional[Tuple[Combination, float]] = None  # least well identified combination, its std (scaled)
    leg_offsets: Dict[str, float] = field(default_factory=dict)
    calibrated: Optional[dict] = None  # the calibrated problem mapping (calibrated.yaml)
    warnings: Tuple[str, ...] = ()  # what makes the estimate doubtful (see :func:`fit_warnings`)
    outliers: Tuple[Tuple[int, float], ...] = ()  # (file line, residual / robust scale) of suspect rows

    def deviation(self, name: str) -> float:
        return float(self.estimate[self.parameters.index(name)])

    def to_json(self) -> dict:
        return {
            "problem": self.problem,
            "kind": self.kind,
            "method": self.method,
            "n_measurements": self.n_measurements,
            "n_equations": self.n_equations,
            "residual_unit": self.residual_unit,
            "weighted": self.weighted,
            "variance_factor": self.variance_factor,
            "iterations": self.iterations,
            "converged": self.converged,
            "residuals": {"before": vars(self.before), "after": vars(self.after)},
            "identifiability": {
                "threshold": self.threshold,
                "rank": self.rank,
                "n_parameters": len(self.parameters),
                "singular_values": self.singular_values.tolist(),
                "observability": self.observability,
                "unidentifiable": [
                    {
                        "description": c.description,
                        "recognised": c.recognised,
                        "formula": c.formula(),
                        "components": dict(c.components),
                    }
                    for c in self.unidentifiable
                ],
            },
            "parameters": {
                n: {"estimate": float(e), "std": float(s), "scale": float(sc)}
                for n, e, s, sc in zip(self.parameters, self.estimate, self.std, self.scale)
            },
            "weakest": None
            if self.weakest is None
            else {
                "formula": self.weakest[0].formula(),
                "components": dict(self.weakest[0].components),
                "std_scaled": self.weakest[1],
                "about": "the identifiable combination of the scaled parameters (deviation / scale) with the "
                "largest standard deviation: the direction of the smallest identifiable singular value",
            },
            "covariance": self.covariance.tolist(),
            "leg_offsets": self.leg_offsets,
            "warnings": list(self.warnings),
            "outliers": [{"line": line, "residual_over_robust_scale": v} for line, v in self.outliers],
        }


@dataclass(frozen=True)
class PoseSelection:
    """The N workspace poses that make the identification best conditioned."""

    kind: str
    indices: Tuple[int, ...]  # into the problem's poses
    points: np.ndarray  # (N, 3)
    euler: np.ndarray  # (N, 3)
    q: np.ndarray  # (N, m) nominal actuator values (inverse kinematics of the drawing)
    index: Dict[str, float]  # O1, O3 (smallest singular value), condition of the selected set
    index_all: Dict[str, float]  # the same for every usable candidate pose
    rank: int
    n_candidates: int
    skipped: Tuple[str, ...]  # candidate poses left out and why


# ----------------------------------------------------------------------------- the identification model


def _dense(x) -> np.ndarray:
    return np.array(ca.DM(x).full(), float)


def _blocks(mat: np.ndarray, n: int) -> np.ndarray:
    """(n, rows, cols) blocks of the horizontally concatenated output of a mapped Function."""
    rows, cols = mat.shape[0], mat.shape[1] // n
    return mat.reshape(rows, n, cols).transpose(1, 0, 2)


SUPPORTED = ("hexapod", "dh_loops")


def check_supported(problem) -> None:
    """Calibration is implemented for both front ends (a new one must say how its measured
    poses enter the residuals before it is accepted here)."""
    if problem.mechanism.kind not in SUPPORTED:
        raise ProblemError(
            "model",
            f"calibration is implemented for model: {' or '.join(SUPPORTED)}; this problem is {problem.mechanism.kind}",
            source=problem.source,
        )


class IdentificationModel:
    """The symbolic residuals of one problem, as named CasADi Functions."""

    def __init__(self, problem):
        check_supported(problem)
        self.problem = problem
        self.kind = problem.mechanism.kind
        self.model = build_model(problem, with_errors=True)
        self.names = error_names(problem)
        self.nd = len(problem.design)
        self.design = np.asarray(problem.design_initial, float)
        self.na = self.model.n_actuators

    def p_ext(self, e) -> np.ndarray:
        return np.concatenate([self.design, np.asarray(e, float)])

    @cached_property
    def kinematics(self) -> Kinematics:
        """Continuation and Newton on the with-errors model (generated C where enabled)."""
        return Kinematics(ModelFunctions(self.model), max_condition=self.problem.assembly.max_condition)

    @cached_property
    def reference(self) -> Configuration:
        """The analysed mode of the drawing at the problem's first pose (the analysis' mode
        rule): where the direct kinematics of every measurement starts (DH loops)."""
        from ...numeric.analysis import Analyzer

        first = replace(self.problem, poses=self.problem.poses[:1])
        return Analyzer(first).analyze_design(self.design)[0].configuration

    def start_configurations(self, q, lines=None) -> np.ndarray:
        """(n, n_unknowns) joint values of the drawing at the measured ``q`` (n, m): the
        continuation from :attr:`reference`, so all of them are on its assembly branch."""
        ref, kin, p = self.reference, self.kinematics, self.p_ext(np.zeros(len(self.names)))
        out = np.empty((q.shape[0], self.model.n_unknowns))
        for k, qk in enumerate(q):
            try:
                out[k] = kin.continuation(qk, p, ref.theta, ref.q).theta
            except KinematicsError as exc:
                where = f"line {lines[k]}" if lines else f"measurement {k + 1}"
                raise KinematicsError(
                    f"direct kinematics at the measurement on {where} (q = {np.round(qk, 6).tolist()}) by "
                    f"continuation from the analysed mode at q = {np.round(ref.q, 6).tolist()}: {exc}"
                ) from None
        return out

    # -- full poses: the closure with the pose known
    def _leg_residual(self) -> ca.Function:
        m, nd, na = self.model, self.nd, self.na
        meas = ca.SX.sym("measurement", na + 6)  # q, P, (phi, psi, theta)
        qm, pm, ang = meas[:na], meas[na : na + 3], meas[na + 3 :]
        conv = self.problem.platform.euler
        rot = rotation(ang, conv)
        i = nd + self.names.index("platform_point.x")
        point_in_platform = ca.DM(self.problem.platform.point) + m.p[i : i + 3]
        t = pm - ca.mtimes(rot, point_in_platform)
        if conv == "zyx":  # the hexapod's unknowns are (yaw, pitch, roll) = (phi, theta, psi)
            ypr = ca.vertcat(ang[0], ang[2], ang[1])
        else:  # yaw, pitch, roll of the same rotation
            zyx = euler_angles(rot, "zyx")
            ypr = ca.vertcat(zyx[0], zyx[2], zyx[1])
        r = ca.substitute([m.closure], [m.theta, m.q], [ca.vertcat(t, ypr), qm])[0]
        return ca.Function(
            "calibration_leg_residual",
            [meas, m.p],
            [r, ca.jacobian(r, m.p)[:, nd:], ca.jacobian(r, meas)],
            ["measurement", "p"],
            ["r", "r_e", "r_measurement"],
        )

    def leg_residuals(self, n: int) -> NumericFunction:
        """All ``n`` full-pose measurements in one call: ``calibration_leg_residual`` mapped."""
        if getattr(self, "_legs_n", None) != n:
            f = self._leg_residual()
            self._legs = NumericFunction(f.map("calibration_leg_residual_all", "serial", n, [1], []))
            self._legs_n = n
        return self._legs

    # -- points (and DH full poses): the direct kinematics inside
    def _point_parts(self) -> ca.Function:
        """Closure and output derivatives; the output G is P (rows 0-2) and vec(R) (rows
        3-11, column-major) of the platform."""
        m, nd = self.model, self.nd
        g = ca.vertcat(m.platform_point, ca.vec(m.platform_rotation))
        return ca.Function(
            "calibration_point_parts",
            [m.theta, m.q, m.p],
            [
                m.closure,
                ca.jacobian(m.closure, m.theta),
                ca.jacobian(m.closure, m.p)[:, nd:],
                ca.jacobian(m.closure, m.q),
                g,
                ca.jacobian(g, m.theta),
                ca.jacobian(g, m.p)[:, nd:],
                ca.jacobian(g, m.q),  # a DH platform frame may run through an actuated joint
            ],
            ["theta", "q", "p"],
            ["F", "F_theta", "F_e", "F_q", "G", "G_theta", "G_e", "G_q"],
        )

    def point_parts(self, n: int) -> NumericFunction:
        """The closure and point derivatives at ``n`` configurations in one call."""
        if getattr(self, "_parts_n", None) != n:
            f = self._point_parts()
            self._parts = NumericFunction(f.map("calibration_point_parts_all", "serial", n, [2], []))
            self._parts_n = n
        return self._parts

    def solve_fk(self, theta, q, e, lines=None):
        """Newton on the closure at every measurement at once, from ``theta`` (n, n_unknowns).
        Returns (theta, parts) with the parts of :meth:`point_parts` at the solution."""
        n = q.shape[0]
        fun, p = self.point_parts(n), self.p_ext(e)
        theta = np.array(theta, float)
        for _ in range(FK_MAX_ITER):
            parts = fun(theta.T, q.T, p)
            f = parts[0].T  # (n, n_unknowns)
            if np.max(np.abs(f)) < FK_TOL:
                break
            jac = _blocks(parts[1], n)
            theta = theta - np.linalg.solve(jac, f[:, :, None])[:, :, 0]
        else:
            parts = fun(theta.T, q.T, p)
        res = np.max(np.abs(parts[0]), axis=0)
        cond = np.linalg.cond(_blocks(parts[1], n))
        bad = np.flatnonzero(~(res < 1e-9) | ~(cond < MAX_CONDITION))
        if bad.size:
            k = int(bad[0])
            where = f"line {lines[k]}" if lines else f"measurement {k + 1}"
            raise KinematicsError(
                f"direct kinematics at the measurement on {where} (q = {np.round(q[k], 6).tolist()}): "
                f"closure residual {res[k]:.3g}, condition of dF/dtheta {cond[k]:.3g}; the machine does not "
                "assemble near the measured point there, or the pose is singular"
            )
        return theta, parts


def _measurement_matrix(meas: Measurements) -> np.ndarray:
    assert meas.euler is not None, "full poses"
    return np.hstack([meas.q, meas.point, meas.euler])


def _skew_vee(a):
    """vee of the skew part of 3x3 matrices ``a`` (..., 3, 3): 0.5 (a_21 - a_12, a_02 - a_20,
    a_10 - a_01).  Of R_model R_measured^T it is sin(angle) * axis of the rotation between
    them (the small-rotation vector to first order), and it is linear in each factor."""
    return 0.5 * np.stack([a[..., 2, 1] - a[..., 1, 2], a[..., 0, 2] - a[..., 2, 0], a[..., 1, 0] - a[..., 0, 1]], -1)


def _unvec(v):
    """(..., 9) column-major vec(R) -> (..., 3, 3) R (the layout of ``ca.vec``)."""
    return np.swapaxes(v.reshape(*v.shape[:-1], 3, 3), -1, -2)


class _Residuals:
    """Whitened residuals and Jacobian of one set of measurements (one evaluation per call)."""

    def __init__(self, im: IdentificationModel, meas: Measurements, columns: np.ndarray, scale: np.ndarray):
        self.im, self.meas, self.cols, self.scale = im, meas, columns, scale
        self.theta = None
        # the hexapod's full poses fix its unknowns: the closure with the pose known, no FK
        self.closure_path = im.kind == "hexapod" and meas.kind == "pose"
        if meas.kind == "point" and im.kind == "hexapod":
            rot0 = rotation(tuple(getattr(im.problem.poses[0], "euler", (0.0, 0.0, 0.0))), im.problem.platform.euler)
            self.theta = np.array([initial_guess(im.problem, pt, rot0) for pt in meas.point])
        elif not self.closure_path:
            self.theta = im.start_configurations(meas.q, meas.lines)
        if meas.kind == "pose" and not self.closure_path:
            # the measured rotations and their derivatives in the measured angles, once
            ang = ca.SX.sym("angles", 3)
            rot = rotation(ang, im.problem.platform.euler)
            f = ca.Function("measured_rotation", [ang], [ca.vec(rot), ca.jacobian(ca.vec(rot), ang)])
            assert meas.euler is not None
            vec_rm, dvec_rm = (np.array(v.full()) for v in f.map(meas.n)(meas.euler.T))
            self.r_meas = _unvec(vec_rm.T)  # (n, 3, 3)
            self.dr_meas = _unvec(np.swapaxes(_blocks(dvec_rm, meas.n), 1, 2))  # (n, 3 angles, 3, 3)

    def __call__(self, e, weights=None):
        """(natural residuals (M,), whitened residuals (M,), whitened Jacobian wrt the scaled columns (M, n),
        the whitening: per row the Cholesky factor of its residual covariance at ``e``, or None without
        sigmas).  ``weights``: whiten with these (from another ``e``) instead, the weights held fixed."""
        im, meas, n = self.im, self.meas, self.meas.n
        if self.closure_path:
            r, r_e, r_m = im.leg_residuals(n)(_measurement_matrix(meas).T, im.p_ext(e))
            res = r.T  # (n, 6)
            jac = _blocks(r_e, n)  # (n, 6, ne)
            dmeas = _blocks(r_m, n)  # (n, 6, na + 6): q, P, angles
            groups = [(slice(0, im.na), 2), (slice(im.na, im.na + 3), 0), (slice(im.na + 3, im.na + 6), 1)]
        else:
            self.theta, parts = im.solve_fk(self.theta, meas.q, e, meas.lines)
            f_th, f_e, f_q = _blocks(parts[1], n), _blocks(parts[2], n), _blocks(parts[3], n)
            g_th, g_e, g_q = _blocks(parts[5], n), _blocks(parts[6], n), _blocks(parts[7], n)
            ne = f_e.shape[2]
            sol = np.linalg.solve(f_th, np.concatenate([f_e, f_q], axis=2))
            total = np.concatenate([g_e, g_q], axis=2) - g_th @ sol  # d(P, vec R)/d(e, q) at the FK solution
            x = parts[4].T  # (n, 12)
            res = x[:, :3] - meas.point
            jac, dpdq = total[:, :3, :ne], total[:, :3, ne:]
            if meas.kind == "point":
                dmeas = np.concatenate([dpdq, -np.broadcast_to(np.eye(3), (n, 3, 3))], axis=2)  # q, P
                groups = [(slice(0, im.na), 2), (slice(im.na, im.na + 3), 0)]
            else:
                rm_t = np.swapaxes(self.r_meas, 1, 2)
                w = _skew_vee(_unvec(x[:, 3:]) @ rm_t)
                d_rot = _unvec(np.swapaxes(total[:, 3:, :], 1, 2))  # (n, ne + na, 3, 3): dR per column
                dw = np.swapaxes(_skew_vee(d_rot @ rm_t[:, None]), 1, 2)  # (n, 3, ne + na)
                dw_ang = np.swapaxes(
                    _skew_vee(_unvec(x[:, 3:])[:, None] @ np.swapaxes(self.dr_meas, 2, 3)), 1, 2
                )  # (n, 3, 3 angles)
                res = np.concatenate([res, w], axis=1)
                jac = np.concatenate([jac, dw[:, :, :ne]], axis=1)
                zero = np.zeros((n, 3, 3))
                dmeas = np.concatenate(
                    [
                        np.concatenate([dpdq, dw[:, :, ne:]], axis=1),  # q
                        np.concatenate([-np.broadcast_to(np.eye(3), (n, 3, 3)), zero], axis=1),  # P
                        np.concatenate([zero, dw_ang], axis=1),  # angles
                    ],
                    axis=2,
                )
                groups = [(slice(0, im.na), 2), (slice(im.na, im.na + 3), 0), (slice(im.na + 3, im.na + 6), 1)]
        jac = jac[:, :, self.cols] * self.scale
        chol = weights
        if meas.sigma is not None and chol is None:
            cov = np.zeros((n, res.shape[1], res.shape[1]))
            for sl, s in groups:
                a = dmeas[:, :, sl]
                cov += (a @ np.swapaxes(a, 1, 2)) * (meas.sigma[:, s] ** 2)[:, None, None]
            try:
                chol = np.linalg.cholesky(cov)
            except np.linalg.LinAlgError:
                k = int(np.argmin(np.linalg.eigvalsh(cov)[:, 0]))
                raise ProblemError(
                    f"line {meas.lines[k]}",
                    "the stated sigmas make this measurement's residual covariance singular (e.g. a full pose "
                    "with only sigma: the angles and actuators exact); give sigma_q > 0 or sigma_angle > 0",
                    source=meas.source,
                ) from None
        if chol is not None:
            res_w = np.linalg.solve(chol, res[:, :, None])[:, :, 0]
            jac_w = np.linalg.solve(chol, jac)
        else:
            res_w, jac_w = res, jac
        jac_w = jac_w.reshape(-1, jac.shape[2])
        # entries 1e-30 below the largest are rounding-level zeros (a DH model's exact null
        # directions leave values like 1e-63); kept, the SVD's products of them underflow to
        # subnormal numbers, which made it several times slower
        jac_w[np.abs(jac_w) < TINY * np.max(np.abs(jac_w), initial=0.0)] = 0.0
        return res.ravel(), res_w.ravel(), jac_w, chol


def _stats(res, res_w) -> Residuals:
    return Residuals(
        rms=float(np.sqrt(np.mean(res**2))),
        max=float(np.max(np.abs(res))),
        weighted_rms=float(np.sqrt(np.mean(res_w**2))),
    )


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


# ----------------------------------------------------------------------------- naming the null space


def _named_motions(im: IdentificationModel) -> List[Tuple[str, np.ndarray]]:
    """Candidate unidentifiable motions of the front end, as deviation vectors at the
    drawing; each is named only where it lies in the measured null space."""
    return _hexapod_motions(im) if im.kind == "hexapod" else _dh_motions(im)


def _dh_field_values(problem) -> Tuple[Dict[str, ca.SX], Dict[Tuple[str, str], ca.SX]]:
    """(joint and actuator symbols, every DH field as SX in them), the design at its initial values."""
    mech = problem.mechanism
    syms = {n: ca.SX.sym(n) for n in mech.joints + mech.actuators}
    env: Dict[str, object] = dict(syms)
    env.update(zip(problem.design_names, problem.design_initial))
    resolve_all(problem.parameters, env)
    fields = {(m, f): ca.SX(getattr(mat, f).build(env)) for m, mat in mech.matrices.items() for f in DH_FIELDS}
    return syms, fields


def _constant(x) -> Optional[float]:
    """The value of an SX that depends on no symbol, else None."""
    x = ca.SX(x)
    return float(ca.evalf(x)) if not ca.symvar(x) else None


def _dh_motions(im: IdentificationModel) -> List[Tuple[str, np.ndarray]]:
    """DH deviations the closure cannot tell from a joint motion:

    * a passive joint j enters its fields linearly (theta = theta_11 + u_2, ...): offsets
      of those fields in the ratio of j's coefficients are the joint taking another value;
    * matrix i with a_i = alpha_i = 0 is Rz(theta_i) Tz(s_i), and every loop goes on with
      the same matrix k, which starts with Rz(theta_k) Tz(s_k): both rotate and slide about
      one z axis, so theta_i + d, theta_k - d (and the same for s) is the same chain (the
      loop product is cyclic, so the last matrix is followed by the first)."""
    problem, names = im.problem, {n: i for i, n in enumerate(im.names)}
    mech = problem.mechanism
    syms, fields = _dh_field_values(problem)
    out = []
    for j in mech.joints:
        v = np.zeros(len(names))
        for (m, f), val in fields.items():
            if not ca.depends_on(val, syms[j]):
                continue
            coef = _constant(ca.jacobian(val, syms[j]))
            if coef is None:  # j enters nonlinearly: no constant motion
                v[:] = 0
                break
            v[names[f"{m}.{f}"]] = coef
        if np.any(v):
            which = sorted({n.rsplit(".", 1)[1] for n, i in names.items() if v[i]})
            out.append((f"{' and '.join(which)} offsets absorbed by the value of passive joint {j}", v))
    succ: Dict[str, set] = {}
    for loop in mech.loops:
        for a, b in zip(loop, loop[1:] + loop[:1]):
            succ.setdefault(a, set()).add(b)
    for m, nxt in succ.items():
        k = next(iter(nxt))
        if len(nxt) != 1 or k == m or any(_constant(fields[(m, f)]) != 0.0 for f in ("a", "alpha")):
            continue
        for f in ("theta", "s"):
            v = np.zeros(len(names))
            v[names[f"{m}.{f}"]], v[names[f"{k}.{f}"]] = 1.0, -1.0
            out.append((f"{f} offsets traded between {m} and {k} about the same z axis (a = alpha = 0 in {m})", v))
    return out


def _hexapod_motions(im: IdentificationModel) -> List[Tuple[str, np.ndarray]]:
    """Motions of the frames every hexapod has, as deviation vectors at the drawing."""
    names = {n: i for i, n in enumerate(im.names)}
    base, plat, point = nominal_geometry(im, np.zeros(len(im.names)))
    acts = im.problem.mechanism.actuators
    out = []
    for a, axis in enumerate("xyz"):
        unit = np.eye(3)[a]
        v = np.zeros(len(names))
        for k in acts:
            v[names[f"platform_joint_{k}.{axis}"]] = 1.0
        v[names[f"platform_point.{axis}"]] = 1.0
        out.append(
            (
                f"a shift of the platform frame along its {axis} axis: every platform joint and the platform point "
                f"P moved together",
                v,
            )
        )
        v = np.zeros(len(names))
        for j, k in enumerate(acts):
            for b, ax2 in enumerate("xyz"):
                v[names[f"platform_joint_{k}.{ax2}"]] = np.cross(unit, plat[j])[b]
        for b, ax2 in enumerate("xyz"):
            v[names[f"platform_point.{ax2}"]] = np.cross(unit, point)[b]
        out.append(
            (
                f"a rotation of the platform frame about its {axis} axis: every platform joint and P rotated together",
                v,
            )
        )
        v = np.zeros(len(names))
        for k in acts:
            v[names[f"base_joint_{k}.{axis}"]] = 1.0
        out.append((f"a shift of the whole base against the base frame along {axis}", v))
        v = np.zeros(len(names))
        for j, k in enumerate(acts):
            for b, ax2 in enumerate("xyz"):
                v[names[f"base_joint_{k}.{ax2}"]] = np.cross(unit, base[j])[b]
        out.append((f"a rotation of the whole base against the base frame about {axis}", v))
    v = np.zeros(len(names))
    for k in acts:
        v[names[f"leg_offset_{k}"]] = 1.0
    out.append(("the same length offset on every leg", v))
    return out


def nominal_geometry(im: IdentificationModel, e) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(base joints (m, 3) in the base frame, platform joints (m, 3) and P in the platform
    frame) of the geometry with deviations ``e``: the model's outputs at the platform pose 0."""
    m = im.model
    f = ca.Function(
        "calibration_geometry",
        [m.theta, m.q, m.p],
        [m.base_centres, m.platform_centres, m.platform_point],
        ["theta", "q", "p"],
        ["base_centres", "platform_centres", "point"],
    )
    b, c, pt = f(np.zeros(m.n_unknowns), np.zeros(m.n_actuators), im.p_ext(e))
    return _dense(b), _dense(c), _dense(pt).ravel()


def machine_size(im: IdentificationModel) -> float:
    """The machine's characteristic size: the largest distance of a joint centre (base or
    platform) from its frame's origin, on the drawing."""
    base, plat, _ = nominal_geometry(im, np.zeros(len(im.names)))
    return float(max(np.max(np.linalg.norm(base, axis=1)), np.max(np.linalg.norm(plat, axis=1)), 1e-300))


def name_null_space(im: IdentificationModel, null: np.ndarray, cols, scale) -> Tuple[Combination, ...]:
    """The unidentifiable combinations: ``null`` (n, k) orthonormal in the scaled parameters."""
    if null.shape[1] == 0:
        return ()
    names = [im.names[i] for i in cols]
    chosen: List[Tuple[str, np.ndarray]] = []
    span = np.zeros((null.shape[0], 0))
    for text, v in _named_motions(im):
        if np.any(np.abs(np.delete(v, cols)) > 0):  # moves a constant that is not identified: not a direction here
            continue
        vz = v[cols] / scale
        if not np.any(vz):
            continue
        vz = vz / np.linalg.norm(vz)
        if np.linalg.norm(null.T @ vz) < RECOGNISED:
            continue
        # independent of the motions already named (the null space is a space: name a basis)
        rest = vz - span @ (span.T @ vz)
        if np.linalg.norm(rest) < 1e-6:
            continue
        chosen.append((text, vz))
        span = np.column_stack([span, rest / np.linalg.norm(rest)])
    out = [Combination(t, _components(names, v), True) for t, v in chosen]
    # what the named motions leave of the null space: a basis in which each vector moves one
    # parameter of its own (unit there, zero on the other basis parameters, chosen by pivoted
    # QR as the best conditioned), so it reads "this parameter trades against those"
    proj = null - span @ (span.T @ null)
    u, s, _ = np.linalg.svd(proj, full_matrices=False)
    rest = u[:, : int(np.sum(s[: null.shape[1] - len(chosen)] >= 1e-6))]
    if rest.shape[1]:
        piv = scipy.linalg.qr(rest.T, pivoting=True, mode="economic")[2][: rest.shape[1]]
        basis = rest @ np.linalg.inv(rest[piv, :])
        for j, i in enumerate(piv):
            out.append(
                Combination(
                    f"a combination the measurements cannot see (moving {names[i]})",
                    _components(names, basis[:, j]),
                    False,
                )
            )
    return tuple(out)


def _components(names, v) -> Tuple[Tuple[str, float], ...]:
    v = np.asarray(v, float)
    v = v / np.linalg.norm(v)
    order = np.argsort(-np.abs(v), kind="stable")
    if v[order[0]] < 0:
        v = -v
    return tuple((names[i], float(v[i])) for i in order if abs(v[i]) > 1e-12)


# ----------------------------------------------------------------------------- calibration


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


# ----------------------------------------------------------------------------- the calibrated problem file


def calibrated_mapping(problem, raw: dict, result: CalibrationResult) -> dict:
    """The problem mapping of the calibrated machine, a fixed geometry (the search dropped).

    Hexapod: explicit ``legs:`` with the identified joint coordinates (a ``semi_regular``
    layout becomes explicit legs), ``offsets`` the drawing's plus the identified leg offsets,
    ``platform.point`` with its deviation; design variables evaluated at their initial values
    and dropped with the parameters.  DH loops: each DH field with a deviation becomes
    ``<drawing's expression> + deviation``; the design variables become parameters with their
    initial values (the fields are expressions of them)."""
    im = IdentificationModel(problem)
    e = np.zeros(len(im.names))
    for n, v in zip(result.parameters, result.estimate):
        e[im.names.index(n)] = v
    dropped = ("extends", "design", "parameters", "search")
    data = {k: v for k, v in raw.items() if k not in dropped}
    data["name"] = f"{problem.name}_calibrated"
    data["description"] = (
        f"{problem.name} with the geometric deviations identified by pm-calibrate from {result.n_measurements} "
        f"{'full-pose' if result.kind == 'pose' else 'point'} measurements (rank {result.rank} of "
        f"{len(result.parameters)} parameters)."
    )
    dev = {n: float(v) for n, v in zip(im.names, e)}  # plain floats: YAML cannot write NumPy's
    platform = dict(raw.get("platform") or {})
    if im.kind == "dh_loops":
        data = {k: v for k, v in data.items() if k not in ("matrices", "platform")}
        fixed = {d.name: float(d.initial) for d in problem.design}
        data["parameters"] = {**fixed, **(raw.get("parameters") or {})}  # the fixed design first: it is used
        data["matrices"] = {
            m: {f: _plus(fields.get(f, 0), dev[f"{m}.{f}"]) for f in DH_FIELDS if f in fields or dev[f"{m}.{f}"] != 0.0}
            for m, fields in (raw.get("matrices") or {}).items()
        }
        base_point = [float(v) for v in problem.platform.point]
        platform["point"] = [v + dev[f"platform_point.{a}"] for v, a in zip(base_point, "xyz")]
        data["platform"] = platform
        return _ordered(data, raw)
    base, plat, point = nominal_geometry(im, e)
    mech = problem.mechanism
    hexapod = {
        "leg_type": (raw.get("hexapod") or {}).get("leg_type", mech.legs[0].type),
        "signs": [int(leg.sign) for leg in mech.legs],
        # leg length = sign (q + offset): the identified offset deviation adds to the drawing's
        "offsets": [float(leg.offset) + dev[f"leg_offset_{k}"] for leg, k in zip(mech.legs, mech.actuators)],
        "legs": [
            {"base": [float(v) for v in base[k]], "platform": [float(v) for v in plat[k]], "type": leg.type}
            for k, leg in enumerate(mech.legs)
        ],
    }
    data["hexapod"] = hexapod
    platform["point"] = [float(v) for v in point]
    data["platform"] = platform
    return data


def _plus(value, deviation: float):
    """A DH field of the file plus its identified deviation: a number stays a number, an
    expression gets ``+ (deviation)`` (repr: read back exactly)."""
    if deviation == 0.0:
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value) + deviation
    return f"{value} + ({deviation!r})"


def _ordered(data: dict, raw: dict) -> dict:
    """``data`` with its keys in the order of the original file (new ones where they were)."""
    order = [k for k in raw if k in data] + [k for k in data if k not in raw]
    if "parameters" in data and "parameters" not in raw:
        order.remove("parameters")
        order.insert(order.index("matrices") if "matrices" in order else len(order), "parameters")
    return {k: data[k] for k in order}


# ----------------------------------------------------------------------------- pose selection


def _candidate_jacobians(im: IdentificationModel, kind: str, cols, scale):
    """Per usable platform pose: its identification Jacobian block at the drawing (unit weights)."""
    problem = im.problem
    if im.kind != "hexapod":
        raise ProblemError(
            "--select-poses",
            f"pose selection chooses among platform poses, which only model: hexapod has; this problem is "
            f"{im.kind} (its poses are actuator values): measure around them and run pm-calibrate on the file",
        )
    if not problem.platform_poses:
        raise ProblemError("poses", "pose selection needs platform poses (poses with point/euler, or a workspace)")
    poses = problem.poses
    n = len(poses)
    e0 = np.zeros(len(im.names))
    conv = problem.platform.euler
    theta = np.array([initial_guess(problem, p.point, rotation(p.euler, conv)) for p in poses])
    meas0 = np.hstack([np.zeros((n, im.na)), [p.point for p in poses], [p.euler for p in poses]])
    # with q = 0 the residual is length_k - sign_k offset_k, so sign_k r_k = sign_k length_k - offset_k,
    # the q_k of length_k = sign_k (q_k + offset_k) on the drawing
    r0 = im.leg_residuals(n)(meas0.T, im.p_ext(e0))[0].T
    signs = np.array([leg.sign for leg in problem.mechanism.legs])
    q = r0 * signs
    meas = meas0.copy()
    meas[:, : im.na] = q
    skipped = []
    ok = np.ones(n, bool)
    stroke = problem.constraints.stroke
    if stroke is not None:
        lo, hi = np.array(stroke).T
        out = np.any((q < lo - 1e-12) | (q > hi + 1e-12), axis=1)
        for i in np.flatnonzero(out):
            skipped.append(f"pose {i + 1}: an actuator outside its stroke")
        ok &= ~out
    parts = im.point_parts(n)(theta.T, q.T, im.p_ext(e0))
    cond = np.linalg.cond(_blocks(parts[1], n))
    sing = ~(cond < MAX_CONDITION)
    for i in np.flatnonzero(sing & ok):
        skipped.append(f"pose {i + 1}: singular (condition {cond[i]:.3g})")
    ok &= ~sing
    if kind == "pose":
        jac = _blocks(im.leg_residuals(n)(meas.T, im.p_ext(e0))[1], n)
    else:
        f_th, f_e = _blocks(parts[1], n), _blocks(parts[2], n)
        g_th, g_e = _blocks(parts[5], n)[:, :3], _blocks(parts[6], n)[:, :3]  # the point rows
        jac = g_e - g_th @ np.linalg.solve(f_th, f_e)
    jac = jac[:, :, cols] * scale
    return np.flatnonzero(ok), jac, q, skipped


def _index(blocks: np.ndarray, basis: np.ndarray, n_meas: int) -> Dict[str, float]:
    a = (blocks @ basis).reshape(-1, basis.shape[1])
    s = np.linalg.svd(a, compute_uv=False)
    r = basis.shape[1]
    if s.size < r or s[r - 1] <= 0:
        return {"O1": 0.0, "O3_smallest_sv": 0.0, "condition": math.inf}
    s = s[:r]
    return {
        "O1": float(np.exp(np.mean(np.log(s))) / math.sqrt(n_meas)),
        "O3_smallest_sv": float(s[-1]),
        "condition": float(s[0] / s[-1]),
    }


class PoseCandidates:
    """The identification Jacobian blocks of every usable platform pose of a problem, at the
    drawing, and the subspace identifiable from all of them: compares pose sets cheaply."""

    def __init__(self, problem, kind: str = "pose", parameters=None, threshold: float = SV_THRESHOLD):
        if kind not in ("pose", "point"):
            raise ProblemError("kind", f"expected pose or point, found {kind!r}")
        self.kind = kind
        im = IdentificationModel(problem)
        cols = select_columns(problem, parameters)
        scale = reference_scales(problem, [im.names[i] for i in cols])
        self.usable, self.jac, self.q, self.skipped = _candidate_jacobians(im, kind, cols, scale)
        if self.usable.size == 0:
            raise ProblemError("poses", "no usable candidate pose: " + "; ".join(self.skipped[:3]))
        self.basis = _identifiable_basis(self.jac[self.usable], threshold)

    @property
    def rank(self) -> int:
        return int(self.basis.shape[1])

    def index(self, indices: Sequence[int]) -> Dict[str, float]:
        """O1, O3 (smallest singular value) and the condition of measuring the poses ``indices``
        (0-based into the problem's poses), in the subspace identifiable from all of them."""
        idx = [int(i) for i in indices]
        return _index(self.jac[idx], self.basis, len(idx))


def observability(problem, kind: str, indices: Sequence[int], parameters=None, threshold=SV_THRESHOLD):
    """O1, O3 and the condition of measuring ``problem``'s poses ``indices`` (0-based)."""
    return PoseCandidates(problem, kind, parameters, threshold).index(indices)


def _identifiable_basis(blocks, threshold) -> np.ndarray:
    _, s, vt = np.linalg.svd(blocks.reshape(-1, blocks.shape[2]), full_matrices=False)
    r = int(np.sum(s > threshold * s[0]))
    return vt[:r].T


def select_poses(
    problem, n: int, kind: str = "pose", parameters=None, threshold: float = SV_THRESHOLD, passes: int = 5
) -> PoseSelection:
    """The ``n`` platform poses of ``problem`` maximising O1 (D-optimal in the identifiable subspace)."""
    cands = PoseCandidates(problem, kind, parameters, threshold)
    usable, jac, q, skipped, basis = cands.usable, cands.jac, cands.q, cands.skipped, cands.basis
    r = basis.shape[1]
    rows = jac.shape[1]
    need = -(-r // rows)
    if not need <= n <= usable.size:
        raise ProblemError(
            "--select-poses",
            f"expected N between {need} (the {r} identifiable combinations need {r} equations, {rows} per pose) "
            f"and {usable.size} (the usable poses), found {n}",
        )
    info = np.einsum("kij,kil->kjl", jac[usable] @ basis, jac[usable] @ basis)  # per pose A^T A, (c, r, r)
    ridge = 1e-9 * np.trace(info.sum(axis=0)) / r * np.eye(r)  # lets the first poses (rank < r) be compared

    def logdet(mat):
        sign, val = np.linalg.slogdet(mat + ridge)
        return val if sign > 0 else -np.inf

    chosen: List[int] = list(range(n)) if n == usable.size else []  # every usable pose: nothing to choose
    total = info.sum(axis=0) if chosen else np.zeros((r, r))
    exchanges = passes if n < usable.size else 0
    # a step: one pose chosen, then one chosen pose offered for exchange (at most `passes` rounds of n)
    with Progress("calibration pose selection", n - len(chosen) + exchanges * n, "step", bound=True) as prog:
        for _ in range(n - len(chosen)):
            best = max((i for i in range(usable.size) if i not in chosen), key=lambda i: logdet(total + info[i]))
            chosen.append(best)
            total += info[best]
            prog.step()
        # exchange: swap a chosen pose for an unchosen one while it raises det (none left when every
        # usable pose is chosen)
        for _ in range(exchanges):
            improved = False
            for j in range(n):
                current = logdet(total)
                base = total - info[chosen[j]]
                cand = max((i for i in range(usable.size) if i not in chosen), key=lambda i: logdet(base + info[i]))
                if logdet(base + info[cand]) > current + 1e-12 * abs(current):
                    total = base + info[cand]
                    chosen[j] = cand
                    improved = True
                prog.step()
            if not improved:
                break
    idx = tuple(int(usable[i]) for i in chosen)
    poses = problem.poses
    return PoseSelection(
        kind=kind,
        indices=idx,
        points=np.array([poses[i].point for i in idx]),
        euler=np.array([poses[i].euler for i in idx]),
        q=q[list(idx)],
        index=_index(jac[list(idx)], basis, n),
        index_all=_index(jac[usable], basis, usable.size),
        rank=r,
        n_candidates=int(usable.size),
        skipped=tuple(skipped),
    )


# ----------------------------------------------------------------------------- reports


def _g(v) -> str:
    return f"{v:.4g}"


def render_markdown(result: CalibrationResult, files: Sequence[str] = ()) -> str:
    """calibration.md: what was identified, what could not be, the residuals."""
    r = result
    out = [f"# Calibration of {r.problem}", ""]
    if r.warnings:
        out += ["## Warnings", ""] + [f"- **{w}**" for w in r.warnings] + [""]
    out += [
        f"- measurements: {r.n_measurements} {'full poses' if r.kind == 'pose' else 'points'} "
        f"({r.n_equations} equations); {r.method}",
        f"- parameters: {len(r.parameters)}, identifiable combinations: {r.rank} "
        f"(singular values below {r.threshold:g} x the largest count as unidentifiable)",
        f"- Gauss-Newton: {r.iterations} iterations, {'converged' if r.converged else 'NOT converged'}",
        f"- residual RMS {_g(r.before.rms)} -> {_g(r.after.rms)}, max {_g(r.before.max)} -> {_g(r.after.max)} "
        f"({r.residual_unit}); weighted RMS {_g(r.before.weighted_rms)} -> {_g(r.after.weighted_rms)}",
        f"- variance factor s0^2 = {_g(r.variance_factor)}"
        + (" (near 1 when the stated sigmas are right)" if r.weighted else " (no sigmas: the residual variance)"),
        f"- observability: O1 = {_g(r.observability['O1'])}, smallest identifiable singular value "
        f"{_g(r.observability['O3_smallest_sv'])}, condition {_g(r.observability['condition'])}",
        "",
    ]
    if r.weakest is not None:
        out += [
            f"Least well identified combination (of deviation / scale): `{r.weakest[0].formula()}`, "
            f"standard deviation {r.weakest[1]:.3g} (scale units: the tolerance, else 1); measure where it "
            "moves the residuals most (pm-calibrate --select-poses) to shrink it.",
            "",
        ]
    if r.unidentifiable:
        out += ["## Not identifiable from these measurements", ""]
        out += [
            "Left at the drawing (the estimate has no component along them); the measurements are the same "
            "whatever their value.  The estimates of the parameters they involve hold in that convention "
            "(e.g. P relative to the platform joints), and so does calibrated.yaml:",
            "",
        ]
        for c in r.unidentifiable:
            out.append(f"- {c.description}: `{c.formula()}`")
        out.append("")
    out += ["## Identified deviations", "", "| parameter | estimate | std |", "|---|---:|---:|"]
    for n, e, s in zip(r.parameters, r.estimate, r.std):
        out.append(f"| {n} | {e:.4g} | {s:.3g} |")
    out += ["", "## Singular values of the identification Jacobian", ""]
    out.append(", ".join(f"{v:.3g}" for v in r.singular_values))
    out.append("")
    if r.leg_offsets:
        out += [
            "Leg offsets identified (leg length = sign * (q + offset); calibrated.yaml adds them to "
            "`hexapod.offsets`): " + ", ".join(f"{k} {v:.4g}" for k, v in r.leg_offsets.items()),
            "",
        ]
    if files:
        out += ["Files: " + ", ".join(files), ""]
    return "\n".join(out)


def selection_markdown(problem_name: str, sel: PoseSelection) -> str:
    idx = sel.index
    lines = [
        f"# Calibration poses for {problem_name}",
        "",
        f"{len(sel.indices)} of {sel.n_candidates} usable workspace poses, measured as "
        f"{'full poses' if sel.kind == 'pose' else 'points'}, chosen to maximise the observability index "
        "O1 = (s_1 ... s_r)^(1/r) / sqrt(N) (Borm and Menq 1991) over the "
        f"{sel.rank} identifiable singular values (greedy D-optimal selection, then exchanges).",
        "",
        f"- selected: O1 = {idx['O1']:.4g}, smallest singular value {idx['O3_smallest_sv']:.4g}, "
        f"condition {idx['condition']:.4g}",
        f"- all {sel.n_candidates} candidates: O1 = {sel.index_all['O1']:.4g}, condition "
        f"{sel.index_all['condition']:.4g}",
        "",
    ]
    if sel.skipped:
        lines += ["Left out: " + "; ".join(sel.skipped[:20]) + (" ..." if len(sel.skipped) > 20 else ""), ""]
    return "\n".join(lines)
