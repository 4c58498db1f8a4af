"""The identification model: the problem's model built with its geometric deviations
(``p = [design; e]``, the design fixed at the file's initial values), its residual parts as
named CasADi Functions (the leg-length closure with the pose known; the closure and the
platform outputs for the direct kinematics), Newton on the closure at every measurement at
once, and the geometry of the drawing with deviations (joint centres, the machine's size)."""

from __future__ import annotations

from dataclasses import replace
from functools import cached_property
from typing import Tuple

import casadi as ca
import numpy as np

from ...errors import KinematicsError, ProblemError
from ...model import ModelFunctions
from ...model.frontends import build_model
from ...model.geometric_errors import error_names
from ...model.rotations import euler_angles, rotation
from ...numeric.evaluate import NumericFunction
from ...numeric.kinematics import Configuration, Kinematics

FK_TOL = 1e-12
FK_MAX_ITER = 40
MAX_CONDITION = 1e8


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
