"""The design NLP: epigraph min-max over the platform Jacobian entries, solved by IPOPT.

Variables ``x = [p; z_1; ...; z_K; t]``: the design, each pose's block of joints,
actuators and sensitivities (:mod:`.pose_block`), and the epigraph variable t.  The
constraints are the pose blocks stacked pose by pose.  The design couples every pose:
the constraint Jacobian is block-arrow (a dense column block for p and one for t, a
block diagonal for the z_k) and the Lagrangian's Hessian is arrow-shaped (p-p summed
over the poses, p-z_k and z_k-z_k per pose).  Both are assembled here from the mapped
per-pose derivative Functions and handed to IPOPT (``jac_g``, ``hess_lag``), so no
symbolic derivative of the whole NLP is built: the set-up cost does not grow with the
number of poses beyond the mapping itself.  The per-pose Functions run as generated C
(compiled once per problem structure, cached by content) or, without a compiler or for a
block too large to compile quickly, on CasADi's virtual machine (said once).

The path is chosen by :mod:`casadi_pm.codegen.evaluation` (and recorded as it ran in
:attr:`DesignNLP.evaluation`).  With few poses (``EXPAND_MAX_POSES`` there) the NLP is
instead one expanded SX graph whose derivatives nlpsol builds itself: for the paper's
example (one pose of 219 variables, a block Hessian of 302k instructions) that is faster than
deriving, compiling or even evaluating the block separately (benchmarks/run.py).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from ..codegen.cache import BLOCK_FLAGS, cached_derived, compile_derived
from ..codegen.evaluation import COMPILE_MAX_INSTRUCTIONS, Choice, block_compilable, nlp_choice, nlp_expanded
from ..memo import code_digest
from ..model.rotations import rotation_from_euler
from ..notices import notice
from . import pose_block
from .epigraph import Epigraph
from .heartbeat import Heartbeat
from .objectives import objective_entries, pose_entry_labels, pose_state
from .pareto import set_bound_limits
from .pose_block import shared_block

# IPOPT's linear solver: MUMPS with the QAMD ordering (mumps_pivot_order 6); measured on
# the 1000-pose workspace, its symbolic factorisation took 0.67 s against 6.95 s with the
# default (benchmarks/run.py, "MUMPS ordering").
MUMPS_PIVOT_ORDER = 6
MU_EPIGRAPH_SHARE = 0.1  # the epigraph barrier's offset of t at the start, a share of t0 (DesignNLP.mu_init)
# Threads for the mapped per-pose derivative blocks (CasADi's "thread" map).  One: IPOPT on
# the 1000-pose workspace with two threads against one measured 12.29 vs 12.69 s in one run and
# 13.81 vs 11.32 s in another (benchmarks/run.py, "Pose-block derivatives on one thread against
# two"): IPOPT's own linear algebra dominates there, and the threads do not pay for themselves.
_THREADS = {"max_num_threads": 1}


BLOCK_FUNCTIONS = ("pose_block", "pose_block_jacobian", "pose_block_hessian")


def _mapped(fn, name, n, reduce_out):
    """``fn`` mapped over n poses (outputs ``reduce_out`` summed), serial unless _THREADS says more."""
    if _THREADS["max_num_threads"] > 1:
        return fn.map(name, "thread", n, [], reduce_out, _THREADS)
    return fn.map(name, "serial", n, [], reduce_out)


_said: set = set()


@dataclass
class NLPSolution:
    status: str
    success: bool
    iterations: int
    wall_s: float
    design: np.ndarray
    thetas: list
    qs: list
    t: float
    max_violation: float
    history: dict
    x: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    kkt_stationarity: float
    stop_reason: Optional[str] = None  # why the iteration callback stopped IPOPT (User_Requested_Stop)


class DesignNLP:
    """The design NLP of a problem: the pose block mapped over the poses, its derivatives
    assembled from per-pose blocks, bounds, and the IPOPT solve."""

    def __init__(self, problem, functions, codegen=True):
        self.problem, self.functions = problem, functions
        block = self.block = shared_block(problem, functions)  # built once per content and process
        self.n, self.na, self.nd, self.nz = block.n, block.na, block.nd, block.nz
        K = self.K = problem.n_poses
        self.assembled = not nlp_expanded(K)
        # x = [p; z_1; ...; z_K; t]
        nd, nz, ng = self.nd, self.nz, block.ng
        # few poses: x is SX and the NLP one SX graph, freed of common subexpressions before
        # nlpsol derives it (paper example: Hessian 621k -> 464k instructions, ~0.25 s less set-up)
        self.x = (ca.MX if self.assembled else ca.SX).sym("x", nd + K * nz + 1)
        P, Z, T = self.x[:nd], ca.reshape(self.x[nd : nd + K * nz], nz, K), self.x[nd + K * nz]
        self.t = T
        targets = ca.DM(np.array(self._target_vectors()).T)
        self.lbg, self.ubg = np.tile(block.lbg, K), np.tile(block.ubg, K)
        set_bound_limits(problem, block, self.lbg, self.ubg)  # a Pareto point's eps (the block is shared)
        self.jac_g = self.hess_lag = None
        self._g_function: Optional[ca.Function] = None  # g(x) alone, built on first use (max_violation)
        if self.assembled:
            ev, self.evaluation = self._evaluators(codegen)
            self.g = ca.vec(ev["pose_block"].map(K)(P, Z, T, targets))  # P and T broadcast to every pose
            self.jac_g = self._jacobian(ev["pose_block_jacobian"], P, Z, T, targets)
            self.hess_lag = self._hessian(ev["pose_block_hessian"], P, Z, T, targets)
        else:
            self.g = ca.cse(ca.vec(block.constraints.map(K)(P, Z, T, targets)))
            self.evaluation = nlp_choice(expanded=True)
        self.backend = self.evaluation.description  # what the messages print
        E = block.entries.map(K)(P, Z, targets)
        self.epigraph = Epigraph(ca.vec(E), tuple(pose_entry_labels(problem.objective, self.na, K)))
        rows = block.interference_rows
        G = ca.reshape(self.g, ng, K)
        self.interference_fn = ca.Function("interference", [self.x], [ca.vec(G[rows, :])], ["x"], ["g_interference"])
        self.entries_fn = ca.Function("epigraph_entries", [self.x], [self.epigraph.entries], ["x"], ["entries"])
        self._bounds()

    def _evaluators(self, codegen):
        """The pose block's Functions as generated C where worth it, else the VM's; and a
        description of which.  The library is keyed by the block's constraints and the code
        of :mod:`.pose_block` that derives the rest, so a warm run differentiates nothing
        (the hexapod block's Jacobian and Hessian: ~0.1 s of symbolic work)."""
        block = self.block
        sources, code = [block.constraints], [code_digest(pose_block)]
        compiled = cached_derived(BLOCK_FUNCTIONS, sources, code, flags=BLOCK_FLAGS) if codegen else None
        fns, size = None, 0
        if codegen and compiled is None:  # derived here, outside the cache's lock, and measured
            fns = [block.constraints, block.jacobian, block.hessian]
            size = sum(f.n_instructions() for f in fns)
            if block_compilable(size):
                compiled = compile_derived(BLOCK_FUNCTIONS, sources, code, lambda: fns, flags=BLOCK_FLAGS)
            elif "large" not in _said:
                _said.add("large")
                notice(
                    f"the NLP's pose block has {size} instructions (more than {COMPILE_MAX_INSTRUCTIONS}); "
                    f"its derivatives run on CasADi's virtual machine instead of being compiled"
                )
        choice: Choice = nlp_choice(False, codegen=bool(codegen), compiled=bool(compiled), instructions=size)
        if compiled:
            return compiled, choice
        fns = fns or [block.constraints, block.jacobian, block.hessian]
        return {f.name(): f for f in fns}, choice

    def _target_vectors(self):
        if not self.problem.platform_poses:
            return [np.zeros(12)] * self.K
        out = [np.concatenate([pt, np.asarray(r, float).ravel(order="F")]) for pt, r in self.target_poses()]
        if self.block.dynamic:  # a timed sample's wrench (precision/dynamics.py; design/pose_block.py)
            out = [np.concatenate([v, np.asarray(pose.wrench, float)]) for v, pose in zip(out, self.problem.poses)]
        if self.block.legs:  # and its motion for the leg masses (precision/leg_masses.py)
            out = [np.concatenate([v, np.asarray(pose.motion, float)]) for v, pose in zip(out, self.problem.poses)]
        return out

    def _jacobian(self, jac, P, Z, T, targets) -> ca.Function:
        """``jac_g(x, p) -> (g, dg/dx)``: block-arrow, from the per-pose Jacobians."""
        K, ng = self.K, self.block.ng
        g, jp_t, jz, jt = _mapped(jac, "pose_jacobians", K, [])(P, Z, T, targets)
        # z_k columns: the mapped blocks side by side hold the block diagonal's nonzeros in order
        diag = ca.diagcat(*[jac.sparsity_out(2)] * K)
        jac_x = ca.horzcat(jp_t.T, ca.sparsity_cast(jz, diag), ca.reshape(jt, K * ng, 1))
        return ca.Function("nlp_jac_g", [self.x, ca.MX.sym("p", 0)], [ca.vec(g), jac_x], ["x", "p"], ["g", "jac_g_x"])

    def _hessian(self, hess, P, Z, T, targets) -> ca.Function:
        """``hess_lag(x, p, lam_f, lam_g)``: upper triangle, arrow-shaped, from the per-pose
        Hessians (f = t is linear: lam_f does not enter)."""
        K, ng, nd, nz = self.K, self.block.ng, self.nd, self.nz
        lam_g = ca.MX.sym("lam_g", K * ng)
        mapped = _mapped(hess, "pose_hessians", K, [0])  # Hpp summed over the poses
        hpp, hpz, hzz = mapped(P, Z, T, targets, ca.reshape(lam_g, ng, K))
        hzz = ca.sparsity_cast(hzz, ca.diagcat(*[hess.sparsity_out(2)] * K))
        n = nd + K * nz + 1
        top = ca.horzcat(hpp, hpz, ca.MX(nd, 1))
        middle = ca.horzcat(ca.MX(K * nz, nd), hzz, ca.MX(K * nz, 1))
        h = ca.vertcat(top, middle, ca.MX(1, n))
        return ca.Function(
            "nlp_hess_l",
            [self.x, ca.MX.sym("p", 0), ca.MX.sym("lam_f"), lam_g],
            [h],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        )

    def target_poses(self):
        return [
            (np.asarray(pose.point, float), rotation_from_euler(pose.euler, self.functions.model.euler))
            for pose in self.problem.poses
        ]

    def _bounds(self):
        lbx, ubx = [], []
        lbx += [d.lower for d in self.problem.design]
        ubx += [d.upper for d in self.problem.design]
        limits = {j.name: (j.lower, j.upper) for j in self.problem.constraints.joint_limits}
        for name, sign in self.problem.working_mode:  # an elbow keeps its sign: sin e >= 0 on [0, pi], <= 0 on [-pi, 0]
            lo, hi = limits.get(name, (-np.inf, np.inf))
            limits[name] = (max(lo, 0.0 if sign > 0 else -np.pi), min(hi, np.pi if sign > 0 else 0.0))
        names = self.functions.model.unknown_names
        stroke = self.problem.constraints.stroke or [(-np.inf, np.inf)] * self.na
        for pose in self.problem.poses:
            for nme in names:
                lo, hi = limits.get(nme, (-np.inf, np.inf))
                lbx.append(lo)
                ubx.append(hi)
            lo_q, hi_q = pose.actuator_bounds(stroke)  # fixed for actuator poses, the stroke for platform poses
            lbx += list(lo_q)
            ubx += list(hi_q)
            lbx += [-np.inf] * (self.nz - self.n - self.na)  # D (and robust design's adjoint and slacks)
            ubx += [np.inf] * (self.nz - self.n - self.na)
        lbx.append(0.0)
        ubx.append(np.inf)
        self.lbx, self.ubx = np.array(lbx), np.array(ubx)

    def pack(self, design, configurations, sensitivities):
        """Initial point from analysed configurations (theta, q) and their (J, dtheta/dq):
        D by the IFT, t the true max."""
        parts = [np.asarray(design, float)]
        ents = []
        poses = self.problem.poses if len(self.problem.poses) == len(configurations) else [None] * len(configurations)
        names = list(self.functions.model.unknown_names)
        elbows = [names.index(j) for j, _ in self.problem.working_mode]
        for conf, (jac, dth), pose in zip(configurations, sensitivities, poses):
            theta = np.array(conf.theta, float)
            theta[elbows] = np.angle(np.exp(1j * theta[elbows]))  # in (-pi, pi]: where _bounds keeps their signs
            parts += [theta, np.asarray(conf.q, float), dth.ravel(order="F")]
            if self.block.robust:  # the adjoint and the slacks at the exact bound (design/robust.py)
                extra, bound = self.block.robust.start(design, conf)
                parts.append(extra)
                ents.append(bound)
                continue
            frame = self.functions.platform_pose(conf.theta, conf.q, design)
            point, rot, eul, base, plat = (np.asarray(v) for v in frame)
            state = pose_state(self.problem, np.asarray(conf.q, float), rot, eul.ravel(), pose, plat, point, base)
            ents.append(objective_entries(jac, self.problem.objective, self.problem.load, state))
        parts.append(np.array([np.max(np.abs(np.concatenate(ents)))], float))
        return np.concatenate(parts)

    def unpack(self, x):
        x = np.asarray(x, float).ravel()
        design = x[: self.nd]
        thetas, qs, off = [], [], self.nd
        for _ in range(self.problem.n_poses):
            thetas.append(x[off : off + self.n])
            qs.append(x[off + self.n : off + self.n + self.na])
            off += self.nz
        return design, thetas, qs, float(x[-1])

    def mu_init(self, t0: float) -> float:
        """IPOPT's first barrier parameter, so that the epigraph's own barrier does not lift t.

        On the central path the 2 N epigraph rows t -+ e_j >= 0 hold t where
        1 = mu sum_j 1/(t -+ e_j), about t = max|e| + 2 N mu: with IPOPT's default mu = 0.1
        and a 729-pose orientation workspace (N = 13,122 entries) t rose from 1.25 to 2557
        and stayed there for 20 iterations before mu fell (the reported "wandering"); 27
        poses: 80 iterations, 28 with this rule, the same optimum.  So mu starts at
        MU_EPIGRAPH_SHARE t0 / (2 N), the offset a tenth of the start's t, never above
        IPOPT's default."""
        rows = 2 * self.block.n_entries * self.K
        return float(min(0.1, max(MU_EPIGRAPH_SHARE * max(t0, 0.0) / max(rows, 1), 1e-9)))

    def solve(self, x0, quiet=False, max_iter=None, solver_name="design_nlp", stop_when=None):
        """IPOPT from ``x0``; ``stop_when(design, t, violation)`` (NLP units) may stop it."""
        s = self.problem.solver
        opts = {
            "ipopt.tol": s.tol,
            "ipopt.max_iter": s.max_iter if max_iter is None else max_iter,
            "ipopt.print_level": 0 if quiet else s.print_level,
            "print_time": not quiet,
            "ipopt.sb": "yes",
            "ipopt.constr_viol_tol": 1e-12,
            "ipopt.acceptable_iter": 0,
            "ipopt.mumps_pivot_order": MUMPS_PIVOT_ORDER,
            "ipopt.mu_init": self.mu_init(float(np.asarray(x0, float).ravel()[-1])),
        }
        if self.assembled:  # every derivative IPOPT asks for is given: nothing is derived from the graph
            # dense on purpose: CasADi 3.8.2 misplaces the nonzero of a sparse user grad_f (measured:
            # other iterates, no convergence), so the gradient e_t is stored with its zeros
            e_t = ca.densify(ca.DM.eye(self.x.numel())[:, -1])
            grad_f = ca.Function(
                "nlp_grad_f", [self.x, ca.MX.sym("p", 0)], [self.t, e_t], ["x", "p"], ["f", "grad_f_x"]
            )
            opts.update(
                {
                    "jac_g": self.jac_g,
                    "hess_lag": self.hess_lag,
                    "grad_f": grad_f,
                    "calc_lam_p": False,
                    "calc_lam_x": False,
                    "no_nlp_grad": True,
                }
            )
        if getattr(s, "max_wall_time", None):
            opts["ipopt.max_wall_time"] = s.max_wall_time
        nd = self.nd
        heartbeat = Heartbeat(
            self.x.numel(),
            self.g.numel(),
            self.lbg,
            self.ubg,
            self.problem.name,
            stop_when=None if stop_when is None else (lambda x, t, viol: stop_when(x[:nd], t, viol)),
        )
        opts["iteration_callback"] = heartbeat  # a progress line a minute, also under --quiet
        if not quiet:
            notice(
                f"{self.problem.name}: solving the design NLP with IPOPT: {self.x.numel()} variables, "
                f"{self.g.numel()} constraints, {self.K} pose(s)"
            )
        solver = ca.nlpsol(solver_name, "ipopt", {"x": self.x, "f": self.t, "g": self.g}, opts)
        tic = time.perf_counter()
        with heartbeat:
            res = solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        wall = time.perf_counter() - tic
        st = solver.stats()
        x = np.asarray(res["x"]).ravel()
        viol = self.max_violation(x)
        lam_g, lam_x = np.asarray(res["lam_g"]).ravel(), np.asarray(res["lam_x"]).ravel()
        design, thetas, qs, t = self.unpack(x)
        it = st.get("iterations", {})
        history = {k: list(map(float, it.get(k, []))) for k in ("obj", "inf_pr", "inf_du")}
        return NLPSolution(
            status=st["return_status"],
            success=bool(st["success"]),
            iterations=int(st["iter_count"]),
            wall_s=wall,
            design=design,
            thetas=thetas,
            qs=qs,
            t=t,
            max_violation=viol,
            history=history,
            x=x,
            lam_g=lam_g,
            lam_x=lam_x,
            kkt_stationarity=self.stationarity(solver, x, lam_g, lam_x),
            stop_reason=heartbeat.stop_reason,
        )

    def max_violation(self, x) -> float:
        """Largest violation of the constraints and bounds at ``x``, with g evaluated here.
        Not IPOPT's returned g: after Invalid_Number_Detected it does not belong to the
        returned x (issue 20: 0 reported above closure and pose rows violated by 0.09).
        NaN when g is not finite at ``x`` (the violation is then unknown, not zero)."""
        if self._g_function is None:
            self._g_function = ca.Function("nlp_g_at_x", [self.x], [self.g])
        g = np.asarray(self._g_function(x)).ravel()
        if not np.all(np.isfinite(g)):
            return math.nan
        return max(
            float(np.max(np.maximum(self.lbg - g, 0), initial=0)),
            float(np.max(np.maximum(g - self.ubg, 0), initial=0)),
            float(np.max(np.maximum(self.lbx - x, 0), initial=0)),
            float(np.max(np.maximum(x - self.ubx, 0), initial=0)),
        )

    @staticmethod
    def stationarity(solver, x, lam_g, lam_x) -> float:
        """max |grad f + J_g^T lam_g + lam_x| (CasADi's multiplier sign convention), f = t,
        with the constraint Jacobian IPOPT used (the assembled one, or nlpsol's)."""
        jac = solver.get_function("nlp_jac_g")(x, np.zeros(0))[1]
        grad = np.asarray(ca.mtimes(jac.T, ca.DM(lam_g))).ravel() + lam_x
        grad[-1] += 1.0
        return float(np.max(np.abs(grad)))
