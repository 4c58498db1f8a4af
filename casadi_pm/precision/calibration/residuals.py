"""The whitened residuals and identification Jacobian of one set of measurements: the
closure with the measured pose (hexapod full poses), or the modelled minus the measured
point and the small rotation between the orientations with the direct kinematics inside
(implicit-function derivatives); each row whitened by the Cholesky factor of its residual
covariance, propagated from the stated sigmas to first order."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...errors import ProblemError
from ...model.frontends import initial_guess
from ...model.rotations import rotation
from ...spec.measurements import Measurements
from .model import IdentificationModel, _blocks

TINY = 1e-30  # relative size of a Jacobian entry below which it is a rounding-level zero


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
