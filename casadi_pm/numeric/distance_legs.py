"""DH mechanisms whose legs are distance constraints: detection, and the way back from a
platform pose to the model's joint values.

Why
---
The homotopy of :mod:`.homotopy` finds every solution of ``|t + R c_k - b_k| = L_k``.
A DH-loop model (the paper's, section 2.1) is such a platform when each leg joins a
point ``b_k`` fixed in the base frame to a point ``c_k`` fixed in the platform frame
and the distance between them depends on that leg's actuator ``q_k`` only (U-P-S and
S-P-U legs whose joint axes meet at the joint centres).  Then every assembly of the
model is a solution of the distance problem, and each real solution is an assembly as
soon as every leg's chain reaches it (checked per pose by :meth:`DistanceLegs.joint_values`
and a Newton polish on the model's own closure).

Detection (numerical, for the design ``p`` at hand)
---------------------------------------------------
A joint centre given as the origin of the frame after the first ``i`` matrices of a
loop has two expressions: the forward product ``A_1 ... A_i`` and the inverse of the
rest of the loop ``(A_i+1 ... A_n)^-1``; at an assembly they agree (the loop product is
I).  Evaluated at random joint values (not assemblies), an expression that gives the same
point every time depends on no joint: the forward one for a centre next to the base, the
backward one for a centre at the far end of a loop.  So, on random ``(theta, q)``:

* base centre ``k``: one of its two expressions is constant, or (a crank, the 6-RUS of
  spec/rus_hexapod.py) constant over random ``theta`` and random ``q_j`` (j != k) with
  ``q_k`` held: a point ``b_k(q_k)`` that its own actuator moves, evaluated at each ``q``;
* platform centre ``k``: one of the four ``R_P^T (c_k - o_P)`` (forward or backward
  platform frame ``(o_P, R_P)`` x forward or backward centre) is constant;
* leg length: one of the four ``|c_k - b_k|`` is constant over random ``theta`` and
  random ``q_j`` (j != k) with ``q_k`` held, so it is a function ``L_k(q_k)``.

Rotational invariance of the norm is why the forward-forward distance of two centres in
the same loop passes the test (it is the norm of the sub-chain between them).  A model
fails the test (and keeps the multi-start) when a centre moves with the joints or a leg
length depends on other joints, e.g. an R-S leg or a leg with a joint offset.

From a pose to the joint values
-------------------------------
Given the platform pose, the closure splits into small independent problems, read from
the structural sparsity of the model's Functions: first the joints the platform frame
depends on (stage 1: the platform frame ``(o_P, R_P)`` equal to the target, 12
equations, in the paper the 5 joints of leg 1), then, with those fixed, each connected
block of the closure in the remaining joints (stage 2: in the paper one block of 5 per
loop, one leg each).  Each block is a tiny inverse kinematics solved by batched
Levenberg-Marquardt from random starts, block by block (a start is kept for a block
when that block converges, whatever the others do), so the chance of success does not
decay with the number of legs.  Which branch a block reaches (U-joint angles +-pi,
the two angle triples of a spherical joint) does not matter: every branch is the same
physical assembly, and the caller polishes by Newton on the full closure with ``q``
fixed and checks the pose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Tuple

import casadi as ca
import numpy as np

from ..memo import Memo
from ..model import dh
from ..spec.expr import resolve_all
from .damped_step import damped_steps
from .evaluate import NumericFunction

N_LEGS = 6  # the homotopy is for 6-6 platforms
CONSTANT_TOL = 1e-9  # relative spread of an expression that "depends on no joint"
_SAMPLES = 3  # random joint sets per test: one would do generically, three leave no doubt


@dataclass(frozen=True)
class LegGeometry:
    """The distance form of a model at one design: what :func:`~.homotopy.solve_distance_fk` needs."""

    base: np.ndarray  # (6, 3) base joint centres b_k, fixed frame (at the detection's q where they move)
    platform: np.ndarray  # (6, 3) platform joint centres c_k in the platform frame (origin o_P)
    # no point P: P is where the error is measured, not part of the geometry (the modes do not depend on it)
    length_form: Tuple[int, ...]  # per leg: which |c - b| expression gives L_k(q)
    description: str
    # per leg: which base expression gives b_k, and whether it moves with q_k (then read by bases())
    base_form: Tuple[int, ...] = ()
    moving_base: Tuple[bool, ...] = ()


def _inverse(c):
    """Inverse of a compact [t | R]."""
    r = c[:, 1:4]
    return ca.horzcat(-ca.mtimes(r.T, c[:, 0]), r.T)


def _identity():
    return ca.horzcat(ca.DM.zeros(3, 1), ca.DM.eye(3))


def _spread(values):
    """max deviation across samples (axis 0) relative to the size of the values."""
    return np.max(np.abs(values - values[:1]), axis=0) / (1.0 + np.max(np.abs(values), axis=0))


class DistanceLegs:
    """Detection and pose-to-joints map for one DH-loop problem (see the module docstring)."""

    def __init__(self, problem, model, seed=24680):
        self.problem = problem
        self.model = model
        self.seed = seed
        mech = problem.mechanism
        m = model
        env = {}
        env.update({n: m.theta[i] for i, n in enumerate(mech.joints)})
        env.update({n: m.q[i] for i, n in enumerate(mech.actuators)})
        env.update({n: m.p[i] for i, n in enumerate(problem.design_names)})
        resolve_all(problem.parameters, env)
        # the same matrices as the front end builds (model/dh_loops.py), on the model's symbols
        compact = {
            name: dh.dh_compact(*(getattr(mat, f).build(env) for f in ("theta", "s", "a", "alpha")))
            for name, mat in mech.matrices.items()
        }
        loops = [[compact[n] for n in loop] for loop in mech.loops]

        def frames(fp):
            """(forward, backward) compact frame after ``fp.index`` matrices of loop ``fp.loop``."""
            mats = loops[fp.loop]
            fwd = dh.chain_compact(mats[: fp.index]) if fp.index > 0 else _identity()
            bwd = _inverse(dh.chain_compact(mats[fp.index :])) if fp.index < len(mats) else _identity()
            return fwd, bwd

        plat_frames = frames(mech.platform_frame)
        rows = []
        for leg in mech.legs:
            bases = [f[:, 0] for f in frames(leg.base)]
            centres = [f[:, 0] for f in frames(leg.platform)]
            local = [ca.mtimes(pf[:, 1:4].T, c - pf[:, 0]) for pf in plat_frames for c in centres]
            dist = [ca.norm_2(c - b) for c in centres for b in bases]
            rows.append(ca.vertcat(*bases, *local, ca.vertcat(*dist)))
        # per leg: 2 base forms (6), 4 local platform forms (12), 4 distances (4)
        self._candidates = ca.Function("distance_leg_candidates", [m.theta, m.q, m.p], [ca.horzcat(*rows)])
        # a design search visits many designs, each asked for at every pose: the last 64
        self._geometry_cache: Memo = Memo(
            "distance_leg_geometry", 64, "a few arrays per design; the designs a search is at"
        )
        self._build_pose_blocks(plat_frames[0][:, 0])

    # ------------------------------------------------------------------ detection

    def _evaluate(self, theta, q, p):
        """Candidates at a batch of joint sets: (N, 22, n_legs)."""
        n = theta.shape[1]
        f = self._candidates.map(n)
        out = f(theta, q, np.tile(np.asarray(p, float)[:, None], (1, n))).full()
        return out.reshape(22, n, -1).transpose(1, 0, 2)  # column s * n_legs + k of the map: start s, leg k

    def geometry(self, p) -> Tuple[Optional[LegGeometry], str]:
        """(geometry, why) for design ``p``: the distance form, or None and the reason it is not one."""
        values = np.asarray(p, float).ravel()
        return self._geometry_cache.get((values,), lambda: self._detect(np.asarray(p, float)))

    def _detect(self, p):
        m = self.model
        legs = self.problem.mechanism.legs
        if len(legs) != N_LEGS or m.n_actuators != N_LEGS:
            return None, f"{len(legs)} legs, {m.n_actuators} actuators: the homotopy is for 6 legs"
        rng = np.random.default_rng(self.seed)
        n, na = m.n_unknowns, m.n_actuators
        ranges = np.asarray(m.sample_ranges or [(-np.pi, np.pi)] * n, float)

        def thetas(k):
            return rng.uniform(ranges[:, :1], ranges[:, 1:], (n, k))

        def actuators(k):
            return rng.uniform(0.5, 2.0, (na, k)) * rng.choice([-1.0, 1.0], (na, k))

        def constant_base(c):
            return [i for i in range(2) if np.all(_spread(c[:, 3 * i : 3 * i + 3]) < CONSTANT_TOL)]

        free = self._evaluate(thetas(_SAMPLES), actuators(_SAMPLES), p)  # everything random
        base, local, forms = np.zeros((N_LEGS, 3)), np.zeros((N_LEGS, 3)), []
        base_form, moving = [], []
        for k in range(N_LEGS):
            c = free[:, :, k]
            b_ok = constant_base(c)
            moving.append(not b_ok)
            if not b_ok:  # a crank: constant with q_k held?
                qs = actuators(_SAMPLES)
                qs[k] = qs[k, 0]
                b_ok = constant_base(self._evaluate(thetas(_SAMPLES), qs, p)[:, :, k])
            if not b_ok:
                return None, f"the base joint centre of leg {k + 1} moves with joints other than its actuator"
            base[k] = c[0, 3 * b_ok[0] : 3 * b_ok[0] + 3]
            base_form.append(b_ok[0])
            l_ok = [i for i in range(4) if np.all(_spread(c[:, 6 + 3 * i : 9 + 3 * i]) < CONSTANT_TOL)]
            if not l_ok:
                return None, f"the platform joint centre of leg {k + 1} moves in the platform frame"
            local[k] = c[0, 6 + 3 * l_ok[0] : 9 + 3 * l_ok[0]]
            # the leg length: constant in theta and in the other actuators, q_k held
            qs = actuators(_SAMPLES)
            qs[k] = qs[k, 0]
            d = self._evaluate(thetas(_SAMPLES), qs, p)[:, 18:22, k]
            d_ok = [i for i in range(4) if _spread(d[:, i : i + 1])[0] < CONSTANT_TOL]
            if not d_ok:
                return None, f"the length of leg {k + 1} depends on joints other than its actuator"
            forms.append(d_ok[0])
        geo = LegGeometry(
            base=base,
            platform=local,
            length_form=tuple(forms),
            description=(
                "every leg joins a base point"
                + (" (moved by its actuator's crank)" if any(moving) else "")
                + " and a platform point at a distance set by its actuator"
            ),
            base_form=tuple(base_form),
            moving_base=tuple(moving),
        )
        return geo, geo.description

    def bases(self, geo: LegGeometry, q, p) -> np.ndarray:
        """(6, 3) base joint centres b_k(q) at actuator values ``q`` (``geo.base`` where none moves)."""
        if not any(geo.moving_base):
            return geo.base
        c = self._evaluate(np.zeros((self.model.n_unknowns, 1)), np.asarray(q, float)[:, None], p)[0]
        return np.array([c[3 * geo.base_form[k] : 3 * geo.base_form[k] + 3, k] for k in range(N_LEGS)])

    def lengths(self, geo: LegGeometry, q, p) -> np.ndarray:
        """L_k(q) at actuator values ``q`` (joint values do not matter, that was checked)."""
        c = self._evaluate(np.zeros((self.model.n_unknowns, 1)), np.asarray(q, float)[:, None], p)[0]
        return np.array([c[18 + geo.length_form[k], k] for k in range(N_LEGS)])

    # ------------------------------------------------------------------ pose -> joints

    def _build_pose_blocks(self, frame_origin):
        m = self.model
        target_p, target_r = ca.SX.sym("origin", 3), ca.SX.sym("rotation", 3, 3)
        # the platform frame's origin, not the point P: P is only where the error is measured (a
        # tool centre point), and P - P* = (o - o*) + (R - R*) X_P weighs the rotation rows by |X_P|,
        # so with P 300 away from o the residual could not reach the 1e-20 a solved block needs (issue 20)
        # R - R* rather than a Gibbs vector: smooth for every start (a random start can be a half-turn away)
        res = ca.vertcat(frame_origin - target_p, ca.vec(m.platform_rotation - target_r))
        jac = ca.jacobian(res, m.theta)
        self._stage1 = ca.Function("platform_frame_residual", [m.theta, m.q, m.p, target_p, target_r], [res, jac])
        cols1 = sorted(set(jac.sparsity().get_col()))
        closure_sp = ca.jacobian(m.closure, m.theta).sparsity()
        rows, cols = closure_sp.get_triplet()
        fixed = set(cols1)
        # connected blocks of the closure in the joints stage 1 leaves free (union-find over rows)
        parent = list(range(m.n_unknowns))

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        by_row: dict = {}
        for r, c in zip(rows, cols):
            if c not in fixed:
                by_row.setdefault(r, []).append(c)
        for cs in by_row.values():
            for c in cs[1:]:
                parent[find(c)] = find(cs[0])
        groups: dict = {}
        for c in range(m.n_unknowns):
            if c not in fixed:
                groups.setdefault(find(c), []).append(c)
        blocks = []
        for cs in groups.values():
            rs = sorted(r for r, rc in by_row.items() if find(rc[0]) == find(cs[0]))
            blocks.append((np.array(rs), np.array(sorted(cs))))
        self._cols1 = np.array(cols1, int)
        self._blocks2: List[Tuple[np.ndarray, np.ndarray]] = blocks
        self._maps: Memo = Memo("distance_leg_map", 8, "a mapped Function per (kind, batch size)")

    def _mapped(self, which, fun, n):
        return self._maps.get((which, n), lambda: NumericFunction(fun.map(n)))

    def joint_values(self, closure_newton, q, p, origins, rotations, starts=8, rounds=4, seed=0) -> list:
        """Joint values assembling the model at actuators ``q`` with the platform frame at each
        (``origins[i]``, ``rotations[i]``) (the frame ``(o_P, R_P)`` the homotopy's ``t``, ``R``
        describe, not the point P; block residuals below 1e-10), or None where some
        block found no solution in ``rounds`` rounds of ``starts`` random starts.  ``q`` is
        one actuator vector for every pose, or one row per pose.  All poses run as one batch
        (one call per iteration); ``closure_newton`` is the model's (F, F_theta) Function."""
        m = self.model
        rng = np.random.default_rng(seed)
        n = m.n_unknowns
        points = np.asarray(origins, float).reshape(-1, 3)
        rotations = np.asarray(rotations, float).reshape(-1, 3, 3)
        n_poses = len(points)
        if n_poses == 0:
            return []
        ns = n_poses * starts
        owner = np.repeat(np.arange(n_poses), starts)  # column -> pose
        ranges = np.asarray(m.sample_ranges or [(-np.pi, np.pi)] * n, float)
        q_rows = np.broadcast_to(np.asarray(q, float), (n_poses, m.n_actuators))
        qq = np.ascontiguousarray(q_rows[owner].T)
        pp = np.tile(np.asarray(p, float)[:, None], (1, ns))
        pt = points[owner].T
        rr = np.concatenate(list(rotations[owner]), axis=1)  # (3, 3 ns): the mapped 3x3 input
        f1 = self._mapped("stage1", self._stage1, ns)
        f2 = self._mapped("closure", closure_newton, ns)

        def stage1(x):
            r, j = f1(x, qq, pp, pt, rr)
            return _batch(r, j, ns)

        def stage2(x):
            r, j = f2(x, qq, pp)
            return _batch(r, j, ns)

        theta = np.zeros((n_poses, n))
        ok = np.ones(n_poses, bool)
        plan = [(stage1, [(np.arange(12), self._cols1)])] if self._cols1.size else []
        plan.append((stage2, self._blocks2))
        for evaluate, blocks in plan:
            pending = {(i, b) for i in range(n_poses) for b in range(len(blocks))}
            for _ in range(rounds):
                x0 = theta[owner].T.copy()
                fresh = rng.uniform(ranges[:, :1], ranges[:, 1:], (n, ns))
                for i, b in pending:
                    c = slice(i * starts, (i + 1) * starts)
                    x0[blocks[b][1], c] = fresh[blocks[b][1], c]
                todo = sorted(pending)

                def solved(cost, todo=todo):  # every pending (pose, block) has a converged start
                    return all(cost[b, i * starts : (i + 1) * starts].min() < 1e-20 for i, b in todo)

                x, cost = _block_lm(evaluate, x0, blocks, stop=solved)
                for i, b in list(pending):
                    c = i * starts + int(np.argmin(cost[b, i * starts : (i + 1) * starts]))
                    if cost[b, c] < 1e-20:
                        theta[i, blocks[b][1]] = x[blocks[b][1], c]
                        pending.discard((i, b))
                if not pending:
                    break
            for i, _ in pending:
                ok[i] = False
        return [theta[i] if ok[i] else None for i in range(n_poses)]


def _batch(r, j, n):
    """Mapped (residual (m, N), Jacobian (m, N * k)) -> (N, m), (N, m, k)."""
    m = r.shape[0]
    return r.T, j.reshape(m, n, -1).transpose(1, 0, 2)


def _block_lm(evaluate, x0, blocks, iterations=100, tol=1e-26, stop=None):
    """Levenberg-Marquardt on independent blocks (rows, cols) of one residual, batched over
    the columns of ``x0`` (n, N): each block of each start has its own damping and accepts
    its own steps, which is exact because a block's rows depend on no other block's columns.
    ``stop(cost)`` ends the iterations early (enough starts have converged).
    Returns (x, cost (n_blocks, N))."""
    x = np.array(x0, float)
    r, j = evaluate(x)
    nb, ns = len(blocks), x.shape[1]
    lam = np.full((nb, ns), 1e-2)
    cost = np.array([np.sum(r[:, rows] ** 2, axis=1) for rows, _ in blocks]).reshape(nb, ns)
    for _ in range(iterations):
        active = (cost > tol) & (lam < 1e8)
        if not active.any() or (stop is not None and stop(cost)):
            break
        cand = x.copy()
        for b, (rows, cols) in enumerate(blocks):
            a = np.where(active[b])[0]
            if a.size == 0:
                continue
            # by SVD: the normal equations are singular to rounding where the Gibbs rows blow up
            cand[np.ix_(cols, a)] += damped_steps(j[np.ix_(a, rows, cols)], r[np.ix_(a, rows)], lam[b, a]).T
        rc, jc = evaluate(cand)
        for b, (rows, cols) in enumerate(blocks):
            cc = np.sum(rc[:, rows] ** 2, axis=1)
            ok = active[b] & (cc < cost[b])
            k = np.where(ok)[0]
            x[np.ix_(cols, k)] = cand[np.ix_(cols, k)]
            r[np.ix_(k, rows)] = rc[np.ix_(k, rows)]
            j[np.ix_(k, rows)] = jc[np.ix_(k, rows)]
            cost[b, ok] = cc[ok]
            lam[b] = np.where(
                active[b], np.where(ok, np.maximum(lam[b] / 3, 1e-12), np.minimum(lam[b] * 4, 1e8)), lam[b]
            )
    return x, cost
