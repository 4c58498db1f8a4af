"""The named symbolic CasADi Functions of a model, each built once.

Everything numeric (analysis, the design NLP, generated C, the export) calls these, so
the closure, the pose outputs and the implicit-function-theorem Jacobian exist in one
place.  Inputs are always ``(theta, q, p)``: passive joints, actuators, design.
Compilation is not done here: :mod:`casadi_pm.codegen` compiles the ones that are hot.

Linear solves with dF/dtheta (the Newton step of ``fk_newton``, dtheta/dq in
``platform_jacobian``) go through ``closure_step`` and ``closure_sensitivity``, SX
Functions that follow the loop structure of dF/dtheta where it has one
(:mod:`.block_solve`; ``closure_structure`` says which kind was chosen and why).
"""

from __future__ import annotations

import sys
from functools import cached_property

import casadi as ca

from ..memo import code_digest
from ..spec.schema import OUTPUT_ROWS
from . import block_solve
from .kinematic_model import KinematicModel, loop_residual
from .rotations import euler_angles

FK_NEWTON_STEPS = 4
# fk_newton is flattened into one SX graph (see _flattened) up to this many instructions:
# measured in batches of 1000 poses as generated C (-O1), the hexapod's (3.8k) went from 1.77
# to 1.29 us per pose, while the paper's DH FK flattened ran 14.55 -> 17.16 us with the chain
# differentiated (55k instructions) and 11.99 -> 11.90 us with the screw Jacobian (25.5k):
# past the instruction cache, the straight line gains nothing over the calls.  (Counted after
# expansion, before cse: 3.8k and 28.3k.)  The platform Jacobian, one solve instead of four,
# is flattened whatever its size: measured faster so for both (paper 6.22 -> 5.34 us).
FLATTEN_MAX_INSTRUCTIONS = 10_000
NAMES_IN = ["theta", "q", "p"]
# the Functions evaluated at every Newton step, pose and iteration: worth generated C
HOT = (
    "closure_newton",
    "loop_products",
    "platform_pose",
    "platform_jacobian",
    "fk_newton",
    "closure_step",
    "closure_sensitivity",
)


class ModelFunctions:
    """Named Functions of one :class:`KinematicModel` (built on first use, then kept)."""

    def __init__(self, model: KinematicModel):
        self.model = model
        m = model
        given = m.closure_jacobian
        self._f_theta = given[0] if given else ca.jacobian(m.closure, m.theta)
        self._f_q = given[1] if given else ca.jacobian(m.closure, m.q)
        self._euler = euler_angles(m.platform_rotation, m.euler)

    def __getitem__(self, name: str) -> ca.Function:
        return getattr(self, name)

    def hot(self) -> list:
        return [self[k] for k in HOT]

    def hot_recipe(self) -> tuple:
        """(Functions, source texts) the :data:`HOT` Functions are derived from: the model's
        SX Functions and the code (:func:`casadi_pm.memo.code_digest`) of this module and of
        :mod:`.block_solve`, which build the rest from them (the compile cache's key for them, see
        :func:`~casadi_pm.codegen.cache.compile_derived`)."""
        base = [self.closure, self.closure_newton, self.loop_products, self.platform_pose, self.jacobian_parts]
        return base, [code_digest(sys.modules[__name__]), code_digest(block_solve)]

    @cached_property
    def closure(self) -> ca.Function:
        m = self.model
        return ca.Function("closure", [m.theta, m.q, m.p], [m.closure], NAMES_IN, ["F"])

    @cached_property
    def closure_newton(self) -> ca.Function:
        m = self.model
        return ca.Function(
            "closure_newton", [m.theta, m.q, m.p], [m.closure, self._f_theta], NAMES_IN, ["F", "F_theta"]
        )

    @cached_property
    def loop_products(self) -> ca.Function:
        m = self.model
        return ca.Function("loop_products", [m.theta, m.q, m.p], [ca.vertcat(*m.loop_products)], NAMES_IN, ["products"])

    @cached_property
    def platform_pose(self) -> ca.Function:
        m = self.model
        return ca.Function(
            "platform_pose",
            [m.theta, m.q, m.p],
            [m.platform_point, m.platform_rotation, self._euler, m.base_centres, m.platform_centres],
            NAMES_IN,
            ["point", "rotation", "euler", "base_centres", "platform_centres"],
        )

    @cached_property
    def jacobian_parts(self) -> ca.Function:
        """F_theta, F_q and the output Jacobians G_theta, G_q of (X, Y, Z, phi, psi, theta)."""
        m = self.model
        out6 = ca.vertcat(m.platform_point, self._euler)
        return ca.Function(
            "jacobian_parts",
            [m.theta, m.q, m.p],
            [self._f_theta, self._f_q, ca.jacobian(out6, m.theta), ca.jacobian(out6, m.q)],
            NAMES_IN,
            ["F_theta", "F_q", "G_theta", "G_q"],
        )

    def _mx_inputs(self):
        m = self.model
        return ca.MX.sym("theta", m.theta.shape), ca.MX.sym("q", m.q.shape), ca.MX.sym("p", m.p.shape)

    @cached_property
    def closure_structure(self) -> block_solve.Structure:
        """How dF/dtheta is solved: its loop structure read from its sparsity."""
        return block_solve.detect(self._f_theta.sparsity())

    @cached_property
    def closure_step(self) -> ca.Function:
        """``closure_step(F_theta nonzeros, F) -> F_theta^-1 F``, the Newton correction."""
        sp = self._f_theta.sparsity()
        return block_solve.solve_function("closure_step", self.closure_structure, sp, ca.Sparsity.dense(sp.size1(), 1))

    @cached_property
    def closure_sensitivity(self) -> ca.Function:
        """``closure_sensitivity(F_theta nonzeros, F_q nonzeros) -> dtheta/dq = -F_theta^-1 F_q`` (eq. 3)."""
        parts = self.jacobian_parts
        return block_solve.solve_function(
            "closure_sensitivity", self.closure_structure, parts.sparsity_out(0), parts.sparsity_out(1), negate=True
        )

    @cached_property
    def platform_jacobian(self) -> ca.Function:
        """J = d(X, Y, Z, phi, psi, theta)/dq by the implicit-function theorem:
        dtheta/dq = -F_theta^-1 F_q (eq. 3), J = G_q + G_theta dtheta/dq (eqs. 4, 6)."""
        th, q, p = self._mx_inputs()
        a, b, g_th, g_q = self.jacobian_parts(th, q, p)
        dth = self.closure_sensitivity(block_solve.nonzeros(a), block_solve.nonzeros(b))
        jac = g_q + ca.mtimes(g_th, dth)
        return _flattened(ca.Function("platform_jacobian", [th, q, p], [jac, dth], NAMES_IN, ["J", "dtheta_dq"]))

    def newton_steps(self, theta0, q, p, steps: int):
        """``steps`` plain Newton steps on the closure from ``theta0`` (MX expressions)."""
        x = theta0
        for _ in range(steps):
            fx, jx = self.closure_newton(x, q, p)
            x = x - self.closure_step(block_solve.nonzeros(jx), fx)
        return x, ca.mmax(ca.fabs(self.closure(x, q, p)))

    @cached_property
    def fk_newton(self) -> ca.Function:
        """Fixed-iteration Newton from a nearby configuration: code-generatable, unlike rootfinder."""
        th, q, p = self._mx_inputs()
        x, residual = self.newton_steps(th, q, p, FK_NEWTON_STEPS)
        fk = ca.Function("fk_newton", [th, q, p], [x, residual], ["theta0", "q", "p"], ["theta", "residual"])
        return _flattened(fk, FLATTEN_MAX_INSTRUCTIONS)

    @cached_property
    def inverse_kinematics_newton(self) -> ca.Function:
        """Closure + pose equations (eqs. 1, 2, 5) in all joints z = (theta, q), and their Jacobian."""
        m = self.model
        z = ca.vertcat(m.theta, m.q)
        target_p, target_r = ca.SX.sym("point", 3), ca.SX.sym("rotation", 3, 3)
        pose = task_residual(
            m.platform_point, m.platform_rotation, self._euler, target_p, target_r, m.task_dof, m.euler
        )
        g = ca.vertcat(m.closure, pose)
        return ca.Function(
            "inverse_kinematics_newton",
            [z, m.p, target_p, target_r],
            [g, ca.jacobian(g, z)],
            ["theta_q", "p", "point", "rotation"],
            ["G", "G_z"],
        )


def _flattened(fn: ca.Function, max_instructions=None) -> ca.Function:
    """``fn`` (MX calling SX Functions) as one SX Function, freed of common subexpressions:
    what depends on p alone (the hexapod's joint centres, their sines and cosines) is
    computed once instead of at every Newton step, and the calls' copies of inputs and
    outputs go.  Same name, inputs and outputs.  Larger than ``max_instructions``: ``fn``.
    Measured as generated C in batches of 1000 poses: the platform Jacobian 0.80 -> 0.64 us
    (hexapod) and 6.22 -> 5.34 us (paper DH) per pose."""
    try:
        flat = fn.expand()
    except RuntimeError:  # a node with no SX form (the dense QR solve of block_solve): keep the calls
        return fn
    if max_instructions is not None and flat.n_instructions() > max_instructions:  # counted before cse
        return fn
    sx = flat.sx_in()
    return ca.Function(fn.name(), sx, ca.cse(flat.call(sx)), fn.name_in(), fn.name_out())


def pose_residual(point, rotation, target_point, target_rotation):
    """Six equations holding the platform at a pose: P = P*, and R*^T R = I (Gibbs vector)."""
    return loop_residual(ca.horzcat(point - target_point, ca.mtimes(target_rotation.T, rotation)))


def task_residual(point, rotation, euler, target_point, target_rotation, dof=None, convention="zyx"):
    """The equations holding the platform at a pose: with ``dof`` (the task coordinates of a
    lower-mobility mechanism, ``platform.dof``), one per coordinate, X - X*, ..., phi - phi*
    (the Euler angles of the target rotation in ``convention``; the other coordinates are
    unknowns of the inverse kinematics, set by the mechanism); without it, or with all six,
    the six of :func:`pose_residual`."""
    if dof is None or len(dof) == len(OUTPUT_ROWS):
        return pose_residual(point, rotation, target_point, target_rotation)
    target_euler = euler_angles(target_rotation, convention)
    rows = []
    for r in dof:
        i = OUTPUT_ROWS.index(r)
        rows.append(point[i] - target_point[i] if i < 3 else euler[i - 3] - target_euler[i - 3])
    return ca.vertcat(*rows)
