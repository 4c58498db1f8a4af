"""One pose of the design NLP and its exact derivatives, built once as SX.

Per pose k the variables are ``z_k = [theta_k; q_k; vec(D_k)]`` (passive joints,
actuators, D_k = dtheta/dq); the design p and the epigraph variable t are shared by all
poses.  The block's constraints ``g_k(p, z_k, t, target_k)`` are
    F(theta_k, q_k, p) = 0                         closure (tracks the analysed mode)
    P = P*_k, R*_k^T R = I                         pose equations (platform poses only)
    F_theta D_k + F_q = 0                          implicit-function theorem, linear in D_k
    -t <= e_j(J_k) <= t,  J_k = G_q + G_theta D_k  the epigraph rows
    interference of the chosen pairs (see :mod:`.interference`)
    joint cone limits, one row per joint (see :mod:`.joint_cones`)
    leg-body clearance, one row per body pair (see :mod:`.clearance`)
    a family's revolute joint ranges, one row per joint (see :mod:`.joint_angles`)
    -eps <= e2_j(J_k) <= eps                       a Pareto point's bound (see :mod:`.pareto`)
    (or |e2_j| <= a + c t, normal boundary intersection: :mod:`.nbi`)
The NLP (:mod:`.nlp`) maps these Functions over the poses; because t enters linearly
(only in the epigraph rows), the Lagrangian's Hessian has no t row or column, and its
p-z_k and z_k-z_k blocks come from one pose at a time: the whole NLP's derivatives are
assembled from :attr:`PoseBlock.jacobian` and :attr:`PoseBlock.hessian` (Functions of
one pose, compiled once) without differentiating the mapped graph.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..memo import Memo
from ..model.functions import task_residual
from ..precision.dynamics import dynamics_model
from ..precision.leg_masses import split_motion
from ..precision.stiffness import load_rows
from .clearance import clearance_rows
from .epigraph import Epigraph
from .interference import smooth_constraint
from .joint_angles import angle_rows
from .joint_cones import cone_rows
from .objectives import objective_entries, pose_state
from .pareto import bound_rows, without_bound_value
from .robust import RobustRows

BLOCK_IN = ["p", "z", "t", "target"]


def dynamic_targets(problem) -> tuple:
    """(the poses carry a timed sample's wrench, and its motion for leg masses): what the
    target holds after P* and R* (precision/dynamics.py, precision/leg_masses.py)."""
    first = problem.poses[0] if problem.platform_poses else None
    return getattr(first, "wrench", None) is not None, getattr(first, "motion", None) is not None


MAX_SHARED = 8  # pose blocks kept per process (:func:`shared_block`)
_SHARED: Memo[PoseBlock] = Memo(
    "pose_block",
    MAX_SHARED,
    "each holds its SX graph and derivatives (a few MB); a Pareto sweep or a search visits a few structures",
)


def shared_block(problem, functions) -> PoseBlock:
    """The :class:`PoseBlock` of ``problem`` and ``functions``, built once per process for each
    content: a search worker's tasks and each task's exchange rounds build the same block from
    equal Functions (0.09 s of symbolic work each on the H-811 hexapod, against 2 ms for the
    key).  The key (:func:`casadi_pm.memo.digest`) is what the block is built from: the model
    Functions it calls and the problem's design count, objective, load, pose kind and
    constraints, not its poses nor its design values.  A robust objective's block reads the
    tolerances' own model too: it is built every time."""
    if problem.objective.kind == "robust":
        return PoseBlock(problem, functions)
    parts = (
        functions.closure,
        functions.jacobian_parts,
        functions.platform_pose,
        len(problem.design),
        problem.objective,
        problem.load,
        problem.platform_poses,
        dynamic_targets(problem),
        problem.stiffness,
        problem.payload,
        problem.platform,
        problem.units.length,
        # a Pareto point's epsilon: a bound of its rows (DesignNLP sets it), not part of the block
        without_bound_value(problem.constraints),
    )
    return _SHARED.get(parts, lambda: PoseBlock(problem, functions))


class PoseBlock:
    """The symbolic constraints of one pose and the Functions the NLP maps over poses."""

    def __init__(self, problem, functions):
        m = functions.model
        n, na, nd = m.n_unknowns, m.n_actuators, len(problem.design)
        self.n, self.na, self.nd = n, na, nd
        # robust design: more per-pose variables (the adjoint and the slacks of |dX/de|, see .robust)
        self.robust = RobustRows(problem) if problem.objective.kind == "robust" else None
        self.nz = nz = n + na + n * na + (self.robust.n_extra if self.robust else 0)
        # target: P*, R* of a platform pose; a timed sample's wrench after them (precision/dynamics.py)
        # and with leg masses the sample's motion (precision/leg_masses.py)
        self.dynamic, self.legs = dynamic, legs = dynamic_targets(problem)
        p, z, t = ca.SX.sym("p", nd), ca.SX.sym("z", nz), ca.SX.sym("t")
        target = ca.SX.sym("target", 12 + 6 * dynamic + 12 * legs)
        self._sym = (p, z, t, target)
        fn = functions
        th, q, dk = z[:n], z[n : n + na], ca.reshape(z[n + na : n + na + n * na], n, na)
        f_th, f_q, g_th, g_q = fn.jacobian_parts(th, q, p)
        point, rot, eul, base, plat = fn.platform_pose(th, q, p)
        jac = g_q + ca.mtimes(g_th, dk)
        state = pose_state(problem, q, rot, eul, plat=plat, point=point, base=base)
        if dynamic and state is not None:
            wrench = target[12:18]
            if legs:
                a_si, big = split_motion(target[18:30])
                leg_wrench = dynamics_model(problem).legs
                assert leg_wrench is not None  # legs: the problem has leg masses
                wrench = wrench + leg_wrench(plat, point, a_si, big)
            state = state._replace(wrench=wrench)
        entries = objective_entries(jac, problem.objective, problem.load, state)
        if self.robust:  # its entries are the worst-case bounds; its rows go last (after clearance)
            robust_eq, robust_ineq, entries = self.robust.rows(th, q, p, z[n + na + n * na :])
        parts = [fn.closure(th, q, p)]
        if problem.platform_poses:  # the platform must stay at the workspace pose: 3 + 3 equations
            # (a lower-mobility mechanism: one per task coordinate of platform.dof)
            target_rot = ca.reshape(target[3:12], 3, 3)
            parts.append(task_residual(point, rot, eul, target[:3], target_rot, m.task_dof, m.euler))
        parts.append(ca.vec(ca.mtimes(f_th, dk) + f_q))
        self.n_eq = sum(part.numel() for part in parts)
        epi, epi_lb, epi_ub = Epigraph.rows(entries, t)
        parts.append(epi)
        lb, ub = [0.0] * self.n_eq + epi_lb, [0.0] * self.n_eq + epi_ub
        inter = problem.constraints.interference
        interference = [
            smooth_constraint(base[a, :].T, plat[a, :].T, base[b, :].T, plat[b, :].T, inter.d_min, inter.smoothing)
            for a, b in (inter.pairs if inter else ())
        ]
        if interference:
            parts.append(ca.vertcat(*interference))
            lb += [0.0] * len(interference)
            ub += [np.inf] * len(interference)
        # inequality rows g >= 0 after the interference rows, in this order (the row slices below)
        cons = problem.constraints
        cones = cone_rows(cons.joint_cones, rot, base, plat)
        clear, self.clearance_labels = (
            ([], []) if cons.leg_clearance is None else clearance_rows(cons.leg_clearance, base, plat)
        )
        angles = angle_rows(cons.joint_angles, th, m.unknown_names)
        for rows in (cones, clear, angles):
            if rows:
                parts.append(ca.vertcat(*rows))
                lb += [0.0] * len(rows)
                ub += [np.inf] * len(rows)
        # max_deflection and max_leg_force: two-sided rows after the clearance (precision/stiffness.py)
        loaded, load_lb, load_ub = load_rows(problem, state, jac) if state is not None else ([], [], [])
        parts += loaded
        lb += load_lb
        ub += load_ub
        self.n_entries = entries.numel()
        self.n_interference = len(interference)
        self.n_cones, self.n_clearance, self.n_angles = len(cones), len(clear), len(angles)
        if self.robust:
            parts += [robust_eq, robust_ineq]
            lb += [0.0] * (robust_eq.numel() + robust_ineq.numel())
            ub += [0.0] * robust_eq.numel() + [np.inf] * robust_ineq.numel()
        # a Pareto point's epsilon constraint, -eps <= e2_j <= eps (design/pareto.py): last
        bound, bound_lb, bound_ub = bound_rows(problem, jac, state, t)
        start = sum(part.numel() for part in parts)
        self.bound_rows = slice(start, start + bound.numel())
        # the rows of each bound, in order (NBI's twice its entries): pareto.set_bound_limits
        self.bound_sizes = [
            (2 if b.slope != 0.0 else 1) * objective_entries(jac, b.objective, problem.load, state).numel()
            for b in problem.constraints.objective_bounds
        ]
        if bound.numel():
            parts.append(bound)
            lb += bound_lb
            ub += bound_ub
        self.g = ca.vertcat(*parts)
        self.ng = self.g.numel()
        self.lbg, self.ubg = np.array(lb), np.array(ub)
        self._entries = entries

    @property
    def interference_rows(self) -> slice:
        start = self.n_eq + 2 * self.n_entries
        return slice(start, start + self.n_interference)

    @property
    def cone_rows(self) -> slice:
        start = self.interference_rows.stop
        return slice(start, start + self.n_cones)

    @property
    def clearance_rows(self) -> slice:
        start = self.cone_rows.stop
        return slice(start, start + self.n_clearance)

    @property
    def angle_rows(self) -> slice:
        start = self.clearance_rows.stop
        return slice(start, start + self.n_angles)

    @cached_property
    def constraints(self) -> ca.Function:
        return ca.Function("pose_block", list(self._sym), [self.g], BLOCK_IN, ["g"])

    @cached_property
    def entries(self) -> ca.Function:
        """``(p, z, target) -> e``: the objective entries (a dynamic force reads the sample's
        wrench in the target)."""
        p, z, _, target = self._sym
        return ca.Function("pose_entries", [p, z, target], [self._entries], ["p", "z", "target"], ["e"])

    @cached_property
    def jacobian(self) -> ca.Function:
        """``(p, z, t, target) -> (g, Jp^T, Jz, Jt)``: the constraints and their Jacobian
        split by the variables it couples (p shared, z_k the pose's own, t shared)."""
        p, z, t, _ = self._sym
        return ca.Function(
            "pose_block_jacobian",
            list(self._sym),
            [self.g, ca.jacobian(self.g, p).T, ca.jacobian(self.g, z), ca.jacobian(self.g, t)],
            BLOCK_IN,
            ["g", "Jp_T", "Jz", "Jt"],
        )

    @cached_property
    def hessian(self) -> ca.Function:
        """``(p, z, t, target, lam) -> (Hpp, Hpz, Hzz)``: the upper triangle of the Hessian of
        lam^T g in (p, z_k), split the same way (t enters linearly: no t row or column)."""
        p, z, _, _ = self._sym
        lam = ca.SX.sym("lam", self.ng)
        hess = ca.hessian(ca.dot(lam, self.g), ca.vertcat(p, z))[0]
        nd = self.nd
        return ca.Function(
            "pose_block_hessian",
            [*self._sym, lam],
            [ca.triu(hess[:nd, :nd]), hess[:nd, nd:], ca.triu(hess[nd:, nd:])],
            BLOCK_IN + ["lam"],
            ["Hpp", "Hpz", "Hzz"],
        )

    def check_linear_in_t(self) -> None:
        """The assembly drops the Hessian's t row and column: true while t enters linearly."""
        p, z, t, _ = self._sym
        lam = ca.SX.sym("lam", self.ng)
        grad_t = ca.gradient(ca.dot(lam, self.g), t)
        assert not ca.depends_on(grad_t, ca.vertcat(p, z, t)), "t must enter the pose block linearly"
