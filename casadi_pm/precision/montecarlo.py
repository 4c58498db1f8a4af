"""Monte Carlo on the exact kinematics: the check of the first-order error budget.

A built machine has deviations e (sampled, seeded, from the tolerances' distribution) and
its actuators err by dq (uniform in [-res, res]).  The controller commands the actuator
values of the nominal pose (for a platform pose: the nominal inverse kinematics' q), so
the machine goes to the exact direct kinematics of the perturbed model
(``Kinematics`` on ``p_ext = [design; e]``) at q + dq, solved by Newton from the nominal
configuration; the platform error is that pose minus the nominal one: the position
difference and the rotation vector of R' R^T (exact, by the matrix logarithm).

What is compared with the budget (:mod:`.budget`), per axis:

* the sample standard deviation with the linear sigma (``std_rel_error``: their ratio - 1;
  for N samples the sampling error alone is about 1/sqrt(2N): 1.6 % at 2000);
* the nonlinearity: the rms of (exact - linear prediction A e + J dq) over the same samples,
  divided by the linear sigma; free of sampling noise, it is what grows with the
  tolerances (second-order terms) and says where the linearisation stops holding;
* the sample max |error| (at most the worst case to first order: the worst case is a
  vertex of the tolerance box, which random samples seldom come near), and the exact error
  at that vertex against the first-order worst case (``vertex_rel_error``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import KinematicsError
from ..memo import Memo
from ..numeric.evaluate import NumericFunction
from ..numeric.kinematics import Kinematics
from .budget import ErrorBudget, PoseBudget

RESIDUAL_TOL = 1e-10  # a batched Newton solution with a larger closure residual is solved again, alone
# samples per batched call: the progress a chunk (about 0.2 s on the workspace hexapod); the samples
# are independent, so the chunks give the figures of one call (at most two sizes of mapped Function)
CHUNK = 5000


def rotation_vector(r) -> np.ndarray:
    """The rotation vector (axis times angle) of rotation matrices ``r`` (..., 3, 3), by the
    matrix logarithm; accurate for small angles (the series of angle / (2 sin angle))."""
    r = np.asarray(r, float)
    vee = np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1)
    s = np.linalg.norm(vee, axis=-1) / 2  # sin(angle)
    c = (np.trace(r, axis1=-2, axis2=-1) - 1) / 2  # cos(angle)
    angle = np.arctan2(s, c)
    small = angle < 1e-4
    factor = np.where(small, 0.5 * (1 + angle**2 / 6), angle / (2 * np.where(small, 1.0, np.sin(angle))))
    return vee * factor[..., None]


@dataclass
class MonteCarloResult:
    pose: int  # 0-based
    samples: int  # solved samples
    seed: int
    failed: int  # samples whose perturbed machine did not assemble near the nominal configuration
    errors: np.ndarray  # (samples, 6) exact platform errors, rows X Y Z rx ry rz
    linear: np.ndarray  # (samples, 6) the first-order prediction on the same samples
    budget: PoseBudget
    vertex_error: np.ndarray  # (6,) exact |error| of each axis at its worst-case vertex

    @property
    def std(self) -> np.ndarray:
        return self.errors.std(axis=0, ddof=1)

    @property
    def mean(self) -> np.ndarray:
        return self.errors.mean(axis=0)

    @property
    def max_abs(self) -> np.ndarray:
        return np.abs(self.errors).max(axis=0)

    @property
    def std_rel_error(self) -> np.ndarray:
        sig = self.budget.sigma
        return np.where(sig > 0, self.std / np.where(sig > 0, sig, 1) - 1, 0.0)

    @property
    def nonlinearity(self) -> np.ndarray:
        sig = self.budget.sigma
        rms = np.sqrt(np.mean((self.errors - self.linear) ** 2, axis=0))
        return np.where(sig > 0, rms / np.where(sig > 0, sig, 1), 0.0)

    @property
    def vertex_rel_error(self) -> np.ndarray:
        w = self.budget.worst
        return np.where(w > 0, self.vertex_error / np.where(w > 0, w, 1) - 1, 0.0)


class MonteCarlo:
    """Exact direct kinematics of perturbed machines of one problem (the with-errors model)."""

    def __init__(self, budget: ErrorBudget, max_condition=np.inf, codegen=True):
        self.budget = budget
        self.kin = Kinematics(budget.sensitivity.functions, max_condition=max_condition, codegen=codegen)
        self._maps: Memo = Memo("montecarlo_map", 4, "the mapped FK and pose per batch size (the batch, the rest)")

    def _batched(self, n):
        ev = self.kin.evaluators
        return self._maps.get(
            (n,), lambda: (NumericFunction(ev["fk_newton"].map(n)), NumericFunction(ev["platform_pose"].map(n)))
        )

    def solve(self, theta0, q, p_ext):
        """Exact perturbed configurations from ``theta0`` for actuator values ``q`` (m, N) and
        ``p_ext`` (d, N): (theta (n, N), ok (N,)), batched Newton first, then one by one."""
        n_s = q.shape[1]
        fk, _ = self._batched(n_s)
        th0 = np.tile(np.asarray(theta0, float)[:, None], (1, n_s))
        theta, res = fk(th0, q, p_ext)
        ok = np.isfinite(res.ravel()) & (res.ravel() < RESIDUAL_TOL)
        for s in np.where(~ok)[0]:
            try:
                theta[:, s] = self.kin.solve_fk(q[:, s], p_ext[:, s], theta0).theta
                ok[s] = True
            except KinematicsError:
                pass
        return theta, ok

    def errors(self, theta, q, p_ext, point0, rot0) -> np.ndarray:
        """(N, 6) platform errors of solved configurations against the nominal (point0, rot0)."""
        _, pose = self._batched(q.shape[1])
        point, rot = pose(theta, q, p_ext)[:2]
        n_s = q.shape[1]
        rots = rot.reshape(3, n_s, 3).transpose(1, 0, 2)  # the mapped 3x3 blocks side by side
        dp = point.T - np.asarray(point0, float)[None, :]
        return np.hstack([dp, rotation_vector(rots @ np.asarray(rot0, float).T)])

    def run(self, conf, design, samples, seed, pose=0, budget=None, progress=None) -> MonteCarloResult:
        """``samples`` seeded perturbed machines at the nominal configuration ``conf``, solved
        :data:`CHUNK` at a time (each chunk a step of ``progress``, a :class:`~casadi_pm.progress.Progress`)."""
        b = self.budget
        pb = budget or b.at(conf.theta, conf.q, design)
        rng = np.random.default_rng(seed)
        ne, m = len(b.names), len(b.actuators)
        if b.tolerances.distribution == "uniform":
            e = rng.uniform(-1.0, 1.0, (samples, ne)) * b.tol
        else:
            e = rng.standard_normal((samples, ne)) * (b.tol / 3.0)
        dq = rng.uniform(-1.0, 1.0, (samples, m)) * b.res
        p_ext = np.vstack([np.tile(np.asarray(design, float)[:, None], (1, samples)), e.T])
        q = np.asarray(conf.q, float)[:, None] + dq.T
        point0, rot0 = self.kin.pose(conf.theta, conf.q, b.p_ext(design))[:2]
        err, ok = np.zeros((samples, 6)), np.zeros(samples, bool)
        for lo in range(0, samples, CHUNK):
            part = slice(lo, min(lo + CHUNK, samples))
            theta, ok[part] = self.solve(conf.theta, q[:, part], p_ext[:, part])
            err[part] = self.errors(theta, q[:, part], p_ext[:, part], point0, rot0)
            if progress is not None:
                progress.step(part.stop - part.start)
        err = err[ok]
        linear = (e @ pb.dX_de.T + dq @ pb.dX_dq.T)[ok]
        vertex = np.zeros(6)
        for i in range(6):
            ev, dqv = pb.vertex(i)
            pv = b.p_ext(design, ev)[:, None]
            qv = (np.asarray(conf.q, float) + dqv)[:, None]
            th, good = self.solve(conf.theta, qv, pv)
            vertex[i] = abs(self.errors(th, qv, pv, point0, rot0)[0, i]) if good[0] else np.nan
        return MonteCarloResult(pose, int(ok.sum()), seed, int((~ok).sum()), err, linear, pb, vertex)
