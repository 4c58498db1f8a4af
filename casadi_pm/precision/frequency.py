"""``constraints.min_frequency`` (Hz): the first natural frequency of the platform and its
payload on the legs at least f_min at every pose, as smooth rows of the design NLP.

The frequencies solve K v = omega^2 M v (K the Cartesian stiffness at P, M the rigid payload's
mass matrix there; massless legs: :mod:`casadi_pm.precision.stiffness`).  CasADi has no
symbolic eigenvalue, and an eigenvalue is not differentiable where two cross; the constraint
is written instead as a positive definite matrix, without inverting anything:

    omega_1 >= omega_min  <=>  K - lambda M > 0   (lambda = omega_min^2, in the model's units)
                          <=>  K_q - lambda M_q > 0,   M_q = J_t^T M J_t

the second by congruence with the twist Jacobian J_t (square and regular at a regular pose of
a six-actuator mechanism: K = J_t^-T K_q J_t^-1); M_q is the payload's mass matrix in actuator
coordinates (its kinetic energy is q'^T M_q q' / 2), K_q = diag(k_i) the leg stiffness.  Made
dimensionless with S = K_q^-1/2:

    A = I - lambda S M_q S,   eigenvalues nu_i = 1 - (f_min / f_i)^2   (exactly: S M_q S has the
                                                                     eigenvalues 1 / omega_i^2)

so A is well scaled (its eigenvalues lie in (-inf, 1], 1 for a direction the payload does not
load, e.g. a point mass's rotations).  A > 0 is imposed through its leading principal minors
(Sylvester's criterion: A is positive definite if and only if every det A[:i, :i] > 0), each
computed as the running product of the pivots of its LDL^T factorisation (Gaussian
elimination without pivoting, :func:`ldl_pivots`: d_i = det A[:i, :i] / det A[:i-1, :i-1]),
so the six rows are

    m_i = d_1 d_2 ... d_i = det A[:i, :i] >= EPS,   i = 1 .. 6.

Minors, not pivots: the pivots are the cheaper graph, but a pivot is a rational function with
a pole where an earlier pivot vanishes, and outside the feasible set (a start below f_min) an
earlier pivot does come near 0: on problems/hexapod_payload.yaml's 24-pose variant at 27.2 Hz
(start 26.88 Hz) the last pivot of one pose was -1.17 at the start where its det A is -0.002,
and IPOPT ended at its iteration limit in the restoration phase (200 iterations, at 27.2, 27.5
and 29 Hz); with the minors it converges in 18-26 iterations.  The minor m_i is a polynomial in
A (no pole: the product cancels the earlier pivots' denominators), bounded where A is.  As the
pivots' running product its graph stays small (152 instructions for the pivots, six products
more); the minors expanded as polynomials cost 2386 instructions and a block Hessian of 550k on
problems/hexapod_payload.yaml, beyond what is compiled (design/nlp.py).  At the exact
cancellation point (an earlier pivot exactly 0) the product is 0 / 0 in floating point; an
iterate does not land there.  At a binding constraint the last minor det A is the one at EPS
(the leading blocks of A have eigenvalues interlaced above its smallest one), so the first
frequency there is f_min (1 - EPS / prod_(i>1) nu_i)^(-1/2): above f_min by ~EPS / 2 relative.

A start below f_min: design/frequency_start.py (the check said before the solve, and the
continuation when the solve at f_min fails).

In the dimensionless problem the NLP solves (design/scaling.py: k' = k L / 10**(kf + kd),
mass' = mass / 10**kf, the same time) every omega^2 is L / 10**kd times its own: f_min is
scaled by sqrt(L / 10**kd) there, so A, and the rows, are the same numbers.

Units: k_i in N per length unit, the payload's inertia in kg (length unit)^2, so K / M is in
N / (kg length unit) = s^-2 / (metres per length unit): lambda = (2 pi f_min)^2 metres.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

EPS = 1e-8  # the smallest leading principal minor of A admitted (dimensionless)


def frequency_lambda(f_min: float, metres: float) -> float:
    """lambda = omega_min^2 in the model's units (module docstring): (2 pi f_min)^2 metres."""
    return (2 * math.pi * f_min) ** 2 * metres


def mass_matrix(loads, rot):
    """The payload's 6 x 6 mass matrix at P in the base frame (SX), as
    :meth:`casadi_pm.precision.stiffness.LoadModel.mass_matrix`: c = R (CoM - P),
    M = [[m I, -m [c]x], [m [c]x, R I_c R^T - m [c]x^2]]."""
    pay = loads.payload
    c = ca.mtimes(rot, ca.DM(loads.arm))
    cx = ca.skew(c)
    inertia = ca.mtimes([rot, ca.DM(np.asarray(pay.inertia, float)), rot.T])
    m = float(pay.mass)
    top = ca.horzcat(m * ca.DM.eye(3), -m * cx)
    bottom = ca.horzcat(m * cx, inertia - m * ca.mtimes(cx, cx))
    return ca.vertcat(top, bottom)


def frequency_function(loads) -> ca.Function:
    """``pose_frequency(J, q, R, euler, lambda, B, P, A) -> minors`` (6): the leading principal minors of
    A = I - lambda S J_t^T M J_t S (module docstring) at one pose.  Built once per LoadModel
    (:attr:`casadi_pm.precision.stiffness.LoadModel.frequency`)."""
    n = loads.n
    jac, q = ca.SX.sym("J", 6, n), ca.SX.sym("q", n)
    rot, eul, lam = ca.SX.sym("R", 3, 3), ca.SX.sym("euler", 3), ca.SX.sym("lambda")
    plat, point = ca.SX.sym("B", n, 3), ca.SX.sym("P", 3)  # the legs' share with leg masses
    base = ca.SX.sym("A", n, 3)  # and the base joints for legs as bodies (precision/leg_bodies.py)
    out = loads.pose_loads(jac, q, rot, eul)
    jt, k = out[3], out[4]
    scaled = jt / ca.repmat(ca.sqrt(k).T, 6, 1)  # J_t S
    mass = mass_matrix(loads, rot)
    if loads.legs_static is not None:  # precision/leg_masses.py (m_i / 4 at B_i) or leg_bodies.py
        mass = mass + loads.legs_static(plat, point, base)[1]
    a = ca.DM.eye(n) - lam * ca.mtimes([scaled.T, mass, scaled])
    a = 0.5 * (a + a.T)
    return ca.Function(
        "pose_frequency",
        [jac, q, rot, eul, lam, plat, point, base],
        [leading_minors(ldl_pivots(a))],
        ["J", "q", "R", "euler", "lambda", "B", "P", "A"],
        ["minors"],
    )


def leading_minors(pivots):
    """det A[:i, :i] = d_1 ... d_i (SX or NumPy): the running products of the pivots."""
    if isinstance(pivots, (ca.SX, ca.MX)):
        out, run = [], 1
        for i in range(pivots.numel()):
            run = run * pivots[i]
            out.append(run)
        return ca.vertcat(*out)
    return np.cumprod(np.asarray(pivots, float))


def ldl_pivots(a):
    """The pivots d_1 .. d_n of A = L D L^T (Gaussian elimination without pivoting, SX or
    NumPy): d_i = det A[:i, :i] / det A[:i-1, :i-1]."""
    n = a.shape[0]
    work = ca.SX(a) if isinstance(a, (ca.SX, ca.MX)) else np.array(a, float)
    pivots = []
    for j in range(n):
        pivots.append(work[j, j])
        for i in range(j + 1, n):
            ratio = work[i, j] / work[j, j]
            for k in range(j + 1, i + 1):  # the lower triangle is enough (A is symmetric)
                work[i, k] = work[i, k] - ratio * work[k, j]
    return ca.vertcat(*pivots) if isinstance(work, ca.SX) else np.array(pivots)


def frequency_rows(problem, pose, jac):
    """The NLP's rows of ``constraints.min_frequency`` at one pose: (rows (SX), lower, upper)."""
    f_min = problem.constraints.min_frequency
    loads = pose.loads
    lam = frequency_lambda(f_min, loads.metres)
    plat = pose.plat if pose.plat is not None else ca.DM.zeros(loads.n, 3)
    point = ca.vec(pose.point) if pose.point is not None else ca.DM.zeros(3)
    base = pose.base if pose.base is not None else ca.DM.zeros(loads.n, 3)
    minors = loads.frequency(jac, pose.q, pose.rotation, pose.euler, lam, plat, point, base)
    return [minors], [EPS] * loads.n, [np.inf] * loads.n


def frequency_margins(f_min: float, first: np.ndarray) -> np.ndarray:
    """Relative slack per pose of min_frequency (negative: violated): 1 - f_min / f_1."""
    return 1.0 - f_min / np.asarray(first, float)
