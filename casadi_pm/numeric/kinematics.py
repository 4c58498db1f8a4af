"""Numerical kinematics of a model: direct kinematics (Newton on the closure,
continuation in q, multi-start enumeration of assembly modes), inverse kinematics, the
platform Jacobian by the implicit-function theorem and driving forces by virtual work.

The symbolic Functions come from :class:`~casadi_pm.model.functions.ModelFunctions`;
this module only evaluates them (as generated C where it can).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..codegen.cache import compile_derived
from ..codegen.evaluation import Choice, kinematics_choice
from ..errors import AssemblyError, SingularPoseError
from ..memo import Memo
from ..model.functions import FK_NEWTON_STEPS, HOT, ModelFunctions
from ..model.statics import driving_forces
from .damped_step import damped_steps
from .evaluate import NumericFunction


@dataclass(frozen=True)
class Configuration:
    """A solved configuration: all joint values plus the numbers that vouch for it."""

    theta: np.ndarray
    q: np.ndarray
    residual: float  # max |F|
    loop_error: float  # max |A_i1 ... A_i,12 - I| over all loops
    sigma_min: float  # smallest singular value of dF/dtheta
    condition: float  # condition number of dF/dtheta
    iterations: int


def _vouched(theta, q, f, sv, prods, iterations) -> Configuration:
    """The :class:`Configuration` of (theta, q) from its closure residual ``f``, the singular
    values ``sv`` of dF/dtheta and the 4x4 loop products ``prods`` (stacked; may be empty)."""
    eye = np.tile(np.eye(4), (prods.shape[0] // 4, 1)) if prods.size else prods
    return Configuration(
        theta=np.asarray(theta, float).ravel(),
        q=np.asarray(q, float).ravel(),
        residual=float(np.max(np.abs(f))),
        loop_error=float(np.max(np.abs(prods - eye), initial=0.0)),
        sigma_min=float(sv[-1]),
        condition=float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf"),
        iterations=int(iterations),
    )


def wrap(angles, periodic=None):
    """Angles wrapped to [-pi, pi); entries not marked ``periodic`` are left alone."""
    a = np.asarray(angles, float)
    w = (a + np.pi) % (2 * np.pi) - np.pi
    return w if periodic is None else np.where(np.asarray(periodic, bool), w, a)


def poses_match(a, b, tol=1e-6):
    """Same physical assembly: platform positions and rotations ``(point, rotation)`` agree to ``tol``."""
    return max(np.max(np.abs(a[0] - b[0])), np.max(np.abs(a[1] - b[1]))) < tol


class Kinematics:
    """Numerical kinematics of one model.

    ``functions`` are the model's named symbolic Functions
    (:class:`~casadi_pm.model.functions.ModelFunctions`); the hot ones are evaluated as
    generated C (compiled on first use and cached by content, see
    :mod:`casadi_pm.codegen.cache`) or, without a C compiler or with ``codegen=False``,
    on CasADi's virtual machine.  ``backend`` says which.
    """

    def __init__(
        self, functions: ModelFunctions, max_condition: float = 1e8, codegen: bool = True, platform_offset=None
    ):
        self.functions = functions
        self.model = functions.model
        self.max_condition = max_condition
        # X_P, the point P in the platform frame: modes are told apart by the platform frame
        # (see placement), which P does not move
        self.platform_offset = np.zeros(3) if platform_offset is None else np.asarray(platform_offset, float)
        self.codegen = codegen  # run the hot Functions as generated C where a compiler is found
        # mapped Functions per batch size (casadi_pm/memo.py): the sizes vary (the poses, the
        # starts, the exchange's candidates), a map with its buffers per size must not pile up
        self._newton_maps: Memo = Memo("newton_map", 8, "a mapped closure Newton per batch size")
        self._batch_maps: Memo = Memo("kinematics_batch_map", 8, "a mapped hot Function per (name, batch size)")

    @cached_property
    def _compiled(self) -> tuple:
        """({name: Function} of the hot Functions, backend description): compiled C where
        possible, else CasADi's virtual machine."""
        fns = self.functions
        sources, texts = fns.hot_recipe()
        compiled = compile_derived(HOT, sources, texts, fns.hot) if self.codegen else None
        choice = kinematics_choice(bool(self.codegen), compiled is not None)
        if compiled:
            return compiled, choice
        return {f.name(): f for f in fns.hot()}, choice

    @property
    def evaluators(self) -> dict:
        return self._compiled[0]

    @property
    def evaluation(self) -> Choice:
        """The path the hot Functions run on (:mod:`casadi_pm.codegen.evaluation`; compiles
        them if not done yet)."""
        return self._compiled[1]

    @property
    def backend(self) -> str:
        """How the hot Functions are evaluated, for people (:attr:`evaluation`'s description)."""
        return self._compiled[1].description

    @cached_property
    def num(self) -> dict:
        return {k: NumericFunction(f) for k, f in self.evaluators.items()}

    @cached_property
    def _ik(self) -> NumericFunction:
        return NumericFunction(self.functions.inverse_kinematics_newton)

    # ------------------------------------------------------------------ numeric evaluation

    def closure_and_jacobian(self, theta, q, p):
        f, jac = self.num["closure_newton"](theta, q, p)
        return f.ravel(), jac

    def pose(self, theta, q, p):
        """(point (3,), rotation (3, 3), euler (3,), base centres (m, 3), platform centres (m, 3))."""
        point, rot, eul, base, plat = self.num["platform_pose"](theta, q, p)
        return point.ravel(), rot, eul.ravel(), base, plat

    def placement(self, theta, q, p):
        """(origin (3,), rotation (3, 3)) of the platform frame: the assembly, whatever P is.
        Comparing P itself would scale the rotation's rounding and Newton error by |X_P|
        (issue 20: modes lost or doubled once P is far from the frame); P - R X_P with the
        same R cancels that error and leaves a rounding of eps |X_P| only."""
        point, rot = self.pose(theta, q, p)[:2]
        return point - rot @ self.platform_offset, rot

    def jacobian(self, theta, q, p):
        """6 x m matrix d(X, Y, Z, phi, psi, theta)/dq at a solved configuration."""
        return self.num["platform_jacobian"](theta, q, p)[0]

    def sensitivity(self, theta, q, p):
        """(J, dtheta/dq) at a solved configuration."""
        jac, dth = self.num["platform_jacobian"](theta, q, p)
        return jac, dth

    def loop_products(self, theta, q, p):
        return self.num["loop_products"](theta, q, p)[0]

    # ------------------------------------------------------------------ checks

    def check(self, theta, q, p, iterations=0):
        f, jac = self.closure_and_jacobian(theta, q, p)
        # a Newton iterate that ran off to inf/NaN (a loop product at a half-turn, where the
        # Gibbs vector is undefined): no singular values, vouched for as singular, never as solved
        finite = np.all(np.isfinite(jac)) and np.all(np.isfinite(theta))
        sv = np.linalg.svd(jac, compute_uv=False) if finite else np.array([np.inf, 0.0])
        return _vouched(theta, q, f, sv, self.loop_products(theta, q, p), iterations)

    def _require_regular(self, conf, what):
        if not (conf.condition < self.max_condition):
            raise SingularPoseError(
                f"{what}: the closure Jacobian dF/dtheta is near-singular (condition {conf.condition:.3g}, "
                f"smallest singular value {conf.sigma_min:.3g}); the platform derivatives are not defined here. "
                f"Move q away from this configuration or raise assembly.max_condition.",
                condition=conf.condition,
                sigma_min=conf.sigma_min,
            )
        return conf

    # ------------------------------------------------------------------ direct kinematics

    def solve_fk(self, q, p, theta0, tol=1e-12, max_iter=50):
        """Newton on F(theta, q, p) = 0 from ``theta0``.

        First the generated fixed-iteration Newton (one call); where that has not reached
        ``tol`` (a far start), a damped Newton with backtracking continues from ``theta0``.
        """
        theta = np.array(theta0, float).ravel()
        q = np.asarray(q, float).ravel()
        fast, res = self.num["fk_newton"](theta, q, p)
        if float(res[0, 0]) < tol and np.all(np.isfinite(fast)):  # ca.mmax skips NaN: a NaN iterate is no solution
            conf = self.check(fast.ravel(), q, p, iterations=FK_NEWTON_STEPS)
            if conf.loop_error < 1e-8:
                return self._require_regular(conf, f"at q = {np.round(q, 6).tolist()}")
        f, jac = self.closure_and_jacobian(theta, q, p)
        norm = np.linalg.norm(f)
        for it in range(1, max_iter + 1):
            if np.max(np.abs(f)) < tol:
                break
            try:
                step = np.linalg.solve(jac, -f)
            except np.linalg.LinAlgError:
                step = np.linalg.lstsq(jac, -f, rcond=None)[0]
            lam = 1.0
            while lam > 1e-4:
                cand = theta + lam * step
                fc, jc = self.closure_and_jacobian(cand, q, p)
                if np.linalg.norm(fc) < (1 - 1e-4 * lam) * norm or np.max(np.abs(fc)) < tol:
                    break
                lam /= 2
            else:
                break
            theta, f, jac, norm = cand, fc, jc, np.linalg.norm(fc)
        else:
            it = max_iter
        conf = self.check(theta, q, p, iterations=it)
        if not conf.residual < 1e-9 or not conf.loop_error < 1e-8:
            raise AssemblyError(
                f"direct kinematics did not converge at q = {np.round(q, 6).tolist()}: closure residual "
                f"{conf.residual:.3g}, loop products off identity by {conf.loop_error:.3g} after {it} Newton steps. "
                f"The mechanism may not assemble at this q; start closer (continuation) or enumerate modes."
            )
        return self._require_regular(conf, f"at q = {np.round(q, 6).tolist()}")

    def continuation(self, q_target, p, theta_known, q_known, steps=10):
        """The paper's continuation: step q from a known configuration, reuse each solution.

        Each step is predicted along the tangent dtheta/dq before Newton corrects it.
        """
        theta = np.asarray(theta_known, float).ravel()
        q0, q1 = np.asarray(q_known, float).ravel(), np.asarray(q_target, float).ravel()
        conf = None
        for k in range(1, steps + 1):
            qa = q0 + (q1 - q0) * (k - 1) / steps
            qb = q0 + (q1 - q0) * k / steps
            dth = self.sensitivity(theta, qa, p)[1]
            try:
                conf = self.solve_fk(qb, p, theta + dth @ (qb - qa))
            except AssemblyError as exc:
                raise AssemblyError(f"step {k} of {steps} of the way: {exc}") from None
            theta = conf.theta
        return conf

    def _newton_map(self, n):
        return self._newton_maps.get((n,), lambda: NumericFunction(self.evaluators["closure_newton"].map(n)))

    def enumerate_modes(self, q, p, starts=300, seed=0, iterations=60, pose_tol=1e-6):
        """Assembly modes at ``q`` by seeded multi-start Levenberg-Marquardt.

        All starts run as one batch (one CasADi call per iteration).  Converged points are
        polished by Newton, checked (residual, 4x4 loops, regularity) and deduplicated by
        platform pose: several joint-angle sets describe the same physical assembly
        (each spherical joint has two angle triples for one orientation), so two solutions
        are the same mode when their platform frames (:meth:`placement`) agree to ``pose_tol``.
        Returns (modes, stats); modes are sorted by how often they were reached.
        """
        rng = np.random.default_rng(seed)
        n = self.model.n_unknowns
        q = np.asarray(q, float).ravel()
        ranges = np.asarray(self.model.sample_ranges or [(-np.pi, np.pi)] * n, float)
        th = rng.uniform(ranges[:, :1], ranges[:, 1:], (n, starts))
        fmap = self._newton_map(starts)
        qq = np.tile(q[:, None], (1, starts))
        pp = np.tile(np.asarray(p, float).ravel()[:, None], (1, starts))
        lam = np.full(starts, 1e-2)
        f, jac = fmap(th, qq, pp)
        f = f.T  # (N, n)
        jac = jac.reshape(n, starts, n).transpose(1, 0, 2)  # (N, n, n)
        cost = np.sum(f * f, axis=1)
        for _ in range(iterations):
            # only starts still moving take a step (converged to 1e-24 or stalled with a huge
            # damping are frozen); the batch evaluation itself stays one call
            active = np.where((cost > 1e-24) & (lam < 1e8))[0]
            if active.size == 0:
                break
            cand = th.copy()
            # by SVD: the normal equations are singular to rounding where the Gibbs rows blow up
            cand[:, active] += damped_steps(jac[active], f[active], lam[active]).T
            fc, jc = fmap(cand, qq, pp)
            fc = fc.T
            jc = jc.reshape(n, starts, n).transpose(1, 0, 2)
            cc = np.sum(fc * fc, axis=1)
            ok = np.zeros(starts, bool)
            ok[active] = cc[active] < cost[active]
            th[:, ok] = cand[:, ok]
            f[ok], jac[ok], cost[ok] = fc[ok], jc[ok], cc[ok]
            lam[active] = np.where(ok[active], np.maximum(lam[active] / 3, 1e-12), np.minimum(lam[active] * 4, 1e8))
        candidates = np.where(cost < 1e-8)[0]
        modes: list = []
        hits: list = []
        rejected = {"singular": 0, "no_polish": 0}
        first: list = []  # per mode: the index of the first start that reached it (for adaptive stopping rules)
        # coarse dedupe by platform pose before polishing: polish one start per cluster
        clusters: list = []
        for k in candidates:
            origin, rot = self.placement(th[:, k], q, p)
            key = np.concatenate([origin, rot.ravel()])
            for c in clusters:
                if np.max(np.abs(c[0] - key)) < 1e-3:
                    c[1].append(k)
                    break
            else:
                clusters.append((key, [k]))
        for _, members in clusters:
            k = members[0]
            try:
                conf = self.solve_fk(q, p, wrap(th[:, k], self.model.periodic))
            except SingularPoseError:
                rejected["singular"] += 1
                continue
            except AssemblyError:
                rejected["no_polish"] += 1
                continue
            pose = self.placement(conf.theta, q, p)
            for i, (_, other) in enumerate(modes):
                if poses_match(pose, other, pose_tol):
                    hits[i] += len(members)
                    first[i] = min(first[i], int(min(members)))
                    break
            else:
                modes.append((conf, pose))
                hits.append(len(members))
                first.append(int(min(members)))
        order = np.argsort(-np.asarray(hits), kind="stable")
        out = [modes[i][0] for i in order]
        stats = {
            "starts": starts,
            "seed": seed,
            "converged": int(len(candidates)),
            "hits": [int(hits[i]) for i in order],
            "first_start": [first[i] for i in order],
            **rejected,
        }
        return out, stats

    # ------------------------------------------------------------------ outputs

    def driving_forces(self, jac, force, moment):
        """Actuator forces by virtual work (section 3, eq. 7): F_i = -sum_r load_r dout_r/dq_i."""
        return driving_forces(jac, np.concatenate([np.asarray(force, float), np.asarray(moment, float)]))

    # ------------------------------------------------------------------ inverse kinematics

    def solve_ik_batch(self, points, rotations, p, theta0s, q0s, tol=1e-12, max_iter=20) -> list:
        """:meth:`solve_ik` for many poses at once: one mapped evaluation per Newton step.

        A pose is answered (a checked, regular :class:`Configuration`: one :meth:`solve_ik`
        would return) only where every full Newton step met the sufficient decrease that
        :meth:`solve_ik` asks of its first, undamped trial: there both take the same steps
        to the same solution.  Elsewhere (a damped step was needed, no convergence, a
        singular pose, a non-square system) the entry is None and the caller solves that
        pose by :meth:`solve_ik`, which also reports what went wrong.  On a 10,000-pose
        workspace the per-pose Python loop cost ~2 s per analysis."""
        n, na = self.model.n_unknowns, self.model.n_actuators
        k = len(points)
        ik = self.functions.inverse_kinematics_newton
        if k == 0 or ik.size1_out(0) != n + na or self.model.closure.numel() != n:
            return [None] * k
        fun = self._ik_map(k)
        z = np.vstack([np.asarray(theta0s, float).reshape(k, n).T, np.asarray(q0s, float).reshape(k, na).T])
        pts = np.asarray(points, float).reshape(k, 3).T
        rots = np.concatenate([np.asarray(r, float).reshape(3, 3) for r in rotations], axis=1)
        pp = np.tile(np.asarray(p, float).reshape(-1, 1), (1, k))
        g, gz = fun(z, pp, pts, rots)
        norm = np.linalg.norm(g, axis=0)
        ok = np.isfinite(norm)
        done = ok & (np.max(np.abs(g), axis=0, initial=0) < tol)
        steps = np.zeros(k, int)
        for _ in range(max_iter):
            todo = ok & ~done
            if not todo.any():
                break
            steps[todo] += 1
            jac = gz.reshape(n + na, k, n + na).transpose(1, 0, 2)[todo]
            try:
                step = np.linalg.solve(jac, -g[:, todo].T[..., None])[..., 0].T
            except np.linalg.LinAlgError:  # one singular system: leave the lot to solve_ik
                ok &= done
                break
            cand = z.copy()
            cand[:, todo] += step
            gc, gzc = fun(cand, pp, pts, rots)
            nc = np.linalg.norm(gc, axis=0)
            reached = np.max(np.abs(gc), axis=0, initial=0) < tol
            good = todo & np.isfinite(nc) & ((nc < (1 - 1e-4) * norm) | reached)
            ok &= ~todo | good
            z, g, gz, norm = cand, gc, gzc, nc  # rejected columns are no longer ok: their values do not matter
            done |= good & reached
        out: list = [None] * k
        idx = np.where(ok & done)[0]
        if idx.size:
            confs = self._check_batch(z[:n, idx], z[n:, idx], pp[:, idx], steps[idx])
            pose_pts, pose_rots = self._pose_batch(z[:n, idx], z[n:, idx], pp[:, idx])
            for j, i in enumerate(idx):
                if self.model.task_dof is None:
                    off_rot = np.max(np.abs(pose_rots[j] - rots[:, 3 * i : 3 * i + 3]))
                    err = max(np.max(np.abs(pose_pts[j] - pts[:, i])), off_rot)
                else:  # a lower-mobility platform: its task coordinates, the pose rows of G
                    err = float(np.max(np.abs(g[n:, i])))
                c = confs[j]
                if c.residual <= 1e-9 and c.loop_error <= 1e-8 and err <= 1e-8 and c.condition < self.max_condition:
                    out[i] = c
        return out

    def _ik_map(self, k):
        return self._batch_map("inverse_kinematics_newton", self.functions.inverse_kinematics_newton, k)

    def _mapped_evaluator(self, name, k):
        return self._batch_map(name, self.evaluators[name], k)

    def _batch_map(self, name, fn, k):
        """``fn`` mapped over k poses, kept for the 8 (name, k) used last (the batch sizes vary:
        a map with its buffers per size would grow without bound)."""
        return self._batch_maps.get((name, k), lambda: NumericFunction(fn.map(k)))

    def _check_batch(self, thetas, qs, pp, iterations) -> list:
        """:meth:`check` of the columns of ``thetas``, ``qs`` (design columns ``pp``), with one
        mapped call per Function."""
        k, n = thetas.shape[1], thetas.shape[0]
        f, jac = self._mapped_evaluator("closure_newton", k)(thetas, qs, pp)
        sv = np.linalg.svd(jac.reshape(f.shape[0], k, n).transpose(1, 0, 2), compute_uv=False)
        if self.model.loop_products:
            prods = self._mapped_evaluator("loop_products", k)(thetas, qs, pp)[0]
            per_pose = [prods[:, 4 * j : 4 * j + 4] for j in range(k)]
        else:
            per_pose = [np.zeros((0, 4))] * k
        return [_vouched(thetas[:, j], qs[:, j], f[:, j], sv[j], per_pose[j], iterations[j]) for j in range(k)]

    def _pose_batch(self, thetas, qs, pp):
        """Platform points (k, 3) and rotations (k, 3, 3) of the columns of ``thetas``, ``qs``."""
        k = thetas.shape[1]
        point, rot = self._mapped_evaluator("platform_pose", k)(thetas, qs, pp)[:2]
        return point.T, rot.reshape(3, k, 3).transpose(1, 0, 2)

    def solve_ik(self, point, rotation, p, theta0, q0, tol=1e-12, max_iter=60):
        """Solve closure + pose (eqs. 1, 2, 5) for all joint variables, actuators included."""
        fun = self._ik
        n = self.model.n_unknowns
        z = np.concatenate([np.asarray(theta0, float).ravel(), np.asarray(q0, float).ravel()])
        point = np.asarray(point, float).ravel()
        rotation = np.asarray(rotation, float).reshape(3, 3)
        g, gz = fun(z, p, point, rotation)
        g = g.ravel()
        for it in range(max_iter):
            if np.max(np.abs(g)) < tol:
                break
            step = np.linalg.lstsq(gz, -g, rcond=None)[0]
            lam, norm = 1.0, np.linalg.norm(g)
            while lam > 1e-4:
                cand = z + lam * step
                gc, gzc = fun(cand, p, point, rotation)
                if np.linalg.norm(gc) < (1 - 1e-4 * lam) * norm or np.max(np.abs(gc)) < tol:
                    break
                lam /= 2
            else:
                break
            z, g, gz = cand, gc.ravel(), gzc
        theta, q = z[:n], z[n:]
        pt, rot = self.pose(theta, q, p)[:2]
        if self.model.task_dof is None:
            pose_err = max(np.max(np.abs(pt - point)), np.max(np.abs(rot - rotation)))
        else:  # a lower-mobility platform: its task coordinates (the pose rows of G) hold the pose
            pose_err = float(np.max(np.abs(np.asarray(fun(z, p, point, rotation)[0]).ravel()[n:])))
        conf = self.check(theta, q, p, iterations=it)
        if conf.residual > 1e-9 or conf.loop_error > 1e-8 or pose_err > 1e-8:
            raise AssemblyError(
                f"inverse kinematics did not converge: closure residual {conf.residual:.3g}, pose error "
                f"{pose_err:.3g}. The pose may be beyond what this design can reach; start from a nearer configuration."
            )
        return self._require_regular(conf, "inverse kinematics")
