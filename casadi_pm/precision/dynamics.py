"""Inverse dynamics along a timed trajectory (``workspace.trajectory.duration``): the
platform's velocity and acceleration at every sample, the Newton-Euler wrench the legs must
supply to move the payload so, and the leg forces that supply it (massless legs, or each leg
a point mass at mid-length with ``payload.leg_mass``: :mod:`casadi_pm.precision.leg_masses`).

Kinematics by finite differences in time of the sampled poses (:func:`time_derivatives`):
second-order central differences inside, second-order one-sided ones at the two ends, for
the platform point P and for the Euler angles, on the evenly spaced sample times:

    x'_k  = (x_{k+1} - x_{k-1}) / 2h,        x''_k = (x_{k+1} - 2 x_k + x_{k-1}) / h^2
    x'_0  = (-3 x_0 + 4 x_1 - x_2) / 2h,     x''_0 = (2 x_0 - 5 x_1 + 4 x_2 - x_3) / h^2

(and their mirror images at the last sample).  The trajectory is piecewise linear between
its waypoints (spec/workspace.py), so at a waypoint where the speed changes the differences
see the change as an acceleration spread over two samples: a smooth manoeuvre is written as
many waypoints.  The angular rates follow from the Euler rates exactly (the map E of
:func:`casadi_pm.precision.stiffness.euler_rate_map`, w = E d(euler)):

    omega = E(euler) euler',   alpha = d omega / dt = E euler'' + (dE/dt) euler'

Then per sample (one CasADi Function, ``pose_dynamics``, mapped over the samples), with
c = R (CoM - P) the arm from P to the centre of mass in the base frame and I = R I_C R^T:

    a_C = a_P + alpha x c + omega x (omega x c)
    F   = m (a_C - g)                                 the force the legs supply (N)
    M_P = I alpha + omega x I omega + c x F           its moment about P (N length unit)
    f   = J_t^T (F, M_P) - J^T load                   the dynamic leg forces (N, > 0 pushes)

with J_t = [J_xyz; E J_euler] the twist Jacobian and the file's load as in the static model
(:mod:`casadi_pm.precision.stiffness`): at rest (zero velocity and acceleration) the wrench
is (-m g, -c x m g) = -w_p and f is the static leg force exactly.  Units: lengths in the
file's unit, so the accelerations are converted to m/s^2 (and I alpha to N length unit) by
the metres per length unit once, inside the Function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

import casadi as ca
import numpy as np

from .leg_masses import leg_wrench_function, motion_terms, pose_motion
from .stiffness import MAX_MODELS, LoadModel, euler_rate_map, load_model

_FUNCTIONS: Dict[int, tuple] = {}  # id(LoadModel) -> (the LoadModel, kept so its id is not reused; its model)


@dataclass
class SampleDynamics:
    """The numbers of :meth:`DynamicsModel.batch` for K samples (arrays with the sample first)."""

    times: np.ndarray  # (K,) s
    velocity: np.ndarray  # (K, 3) of P, length unit / s, base frame
    acceleration: np.ndarray  # (K, 3) of P, length unit / s^2
    omega: np.ndarray  # (K, 3) rad/s, base frame
    alpha: np.ndarray  # (K, 3) rad/s^2
    wrench: np.ndarray  # (K, 6) what the legs supply at P: F (N), M_P (N length unit)
    leg_forces: np.ndarray  # (K, m) dynamic, N
    static_leg_forces: np.ndarray  # (K, m) N, precision/stiffness.py at the same poses


def time_derivatives(times, x):
    """(x', x'') of samples ``x`` (K, d) at evenly spaced ``times`` (K >= 4): second order
    everywhere (module docstring).  Raises ValueError on uneven times or fewer samples."""
    t, x = np.asarray(times, float), np.asarray(x, float)
    k = len(t)
    if k < 4 or x.shape[0] != k:
        raise ValueError(f"time derivatives need >= 4 samples, one per time: {k} times, {x.shape[0]} samples")
    h = (t[-1] - t[0]) / (k - 1)
    if not h > 0 or np.max(np.abs(np.diff(t) - h)) > 1e-9 * max(h, abs(t[-1])):
        raise ValueError("time derivatives need evenly spaced, increasing times")
    d1, d2 = np.empty_like(x), np.empty_like(x)
    d1[1:-1] = (x[2:] - x[:-2]) / (2 * h)
    d2[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / h**2
    d1[0] = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * h)
    d1[-1] = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * h)
    d2[0] = (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / h**2
    d2[-1] = (2 * x[-1] - 5 * x[-2] + 4 * x[-3] - x[-4]) / h**2
    return d1, d2


def dynamics_model(problem) -> DynamicsModel:
    """The :class:`DynamicsModel` of ``problem``'s load model (built once with it)."""
    loads = load_model(problem)
    hit = _FUNCTIONS.get(id(loads))
    if hit is None or hit[0] is not loads:
        if len(_FUNCTIONS) >= MAX_MODELS:
            _FUNCTIONS.pop(next(iter(_FUNCTIONS)))
        hit = _FUNCTIONS[id(loads)] = (loads, DynamicsModel(loads))
    return hit[1]


class DynamicsModel:
    """The rigid payload's inverse dynamics on one problem's load model; its Functions."""

    def __init__(self, loads: LoadModel):
        self.loads = loads
        self._maps: Dict[int, ca.Function] = {}
        pay = loads.payload
        self.mass = float(pay.mass) if pay else 0.0
        self.inertia = np.asarray(pay.inertia, float) if pay else np.zeros((3, 3))  # kg (length unit)^2
        self.gravity = np.asarray(pay.gravity, float) if pay else np.zeros(3)  # m/s^2
        self.leg_mass = tuple(pay.leg_mass) if pay is not None and pay.leg_mass is not None else None
        self.wrench = self._wrench()
        self.function = self._build()
        self.legs = None if self.leg_mass is None else leg_wrench_function(self.leg_mass, self.gravity)

    def _wrench(self) -> ca.Function:
        """``pose_wrench(R, euler, euler_rate, euler_acc, a_P) -> (omega, alpha, W)``: the
        Newton-Euler lines of the module docstring, the design's geometry not needed."""
        lm = self.loads
        rot, eul = ca.SX.sym("R", 3, 3), ca.SX.sym("euler", 3)
        d_eul, dd_eul, acc = ca.SX.sym("euler_rate", 3), ca.SX.sym("euler_acc", 3), ca.SX.sym("a_P", 3)
        rates = euler_rate_map(lm.euler)(eul)
        omega = ca.mtimes(rates, d_eul)
        alpha = ca.mtimes(rates, dd_eul) + ca.mtimes(ca.jacobian(omega, eul), d_eul)
        c = ca.mtimes(rot, ca.DM(lm.arm))
        a_c = acc + ca.cross(alpha, c) + ca.cross(omega, ca.cross(omega, c))
        force = self.mass * (lm.metres * a_c - ca.DM(self.gravity))
        inertia = ca.mtimes([rot, ca.DM(self.inertia), rot.T])
        spin = ca.mtimes(inertia, alpha) + ca.cross(omega, ca.mtimes(inertia, omega))
        moment = lm.metres * spin + ca.cross(c, force)
        return ca.Function(
            "pose_wrench",
            [rot, eul, d_eul, dd_eul, acc],
            [omega, alpha, ca.vertcat(force, moment)],
            ["R", "euler", "euler_rate", "euler_acc", "a_P"],
            ["omega", "alpha", "W"],
        )

    def _build(self) -> ca.Function:
        """``pose_dynamics(J, q, R, euler, W) -> (f, f_static)``: the leg forces that supply the
        wrench W at P (the payload's, plus the legs' with leg masses), and the static ones."""
        lm = self.loads
        n = lm.n
        jac, q = ca.SX.sym("J", 6, n), ca.SX.sym("q", n)
        rot, eul, wrench = ca.SX.sym("R", 3, 3), ca.SX.sym("euler", 3), ca.SX.sym("W", 6)
        static = lm.pose_loads(jac, q, rot, eul)
        f_static, jt = static[1], static[3]
        f = ca.mtimes(jt.T, wrench) - ca.mtimes(jac.T, ca.DM(lm.load))
        return ca.Function(
            "pose_dynamics",
            [jac, q, rot, eul, wrench],
            [f, f_static, jt],
            ["J", "q", "R", "euler", "W"],
            ["f", "f_static", "J_t"],
        )

    def leg_wrenches(self, plats, points, acc, omega, alpha) -> np.ndarray:
        """(K, 6) the legs' share of the wrench at P (precision/leg_masses.py) of K samples:
        ``plats`` (K, m, 3) platform joint centres, ``points`` (K, 3) P, a_P, omega, alpha (K, 3)."""
        kk = len(points)
        if self.legs is None:
            return np.zeros((kk, 6))
        a_si, big = motion_terms(acc, omega, alpha, self.loads.metres)
        out = self.legs.map(kk)(
            np.hstack([np.asarray(b, float) for b in plats]),
            np.asarray(points, float).T,
            a_si.T,
            np.hstack(list(big)),
        )
        return np.asarray(out).T

    def _mapped(self, k: int) -> ca.Function:
        if k not in self._maps:
            self._maps[k] = self.function.map(k)
        return self._maps[k]

    def batch(self, times, points, euls, jacs, qs, rots, plats=None) -> SampleDynamics:
        """Every number of the module docstring at K samples in mapped calls: ``times`` (K,)
        s, ``points`` (K, 3) P, ``euls`` (K, 3) rad, ``jacs`` (K, 6, m), ``qs`` (K, m), ``rots``
        (K, 3, 3); ``plats`` (K, m, 3) the platform joint centres (needed with leg masses)."""
        points, euls = np.asarray(points, float), np.asarray(euls, float)
        jacs, qs, rots = np.asarray(jacs, float), np.asarray(qs, float), np.asarray(rots, float)
        vel, acc = time_derivatives(times, points)
        d_eul, dd_eul = time_derivatives(times, euls)
        kk = len(points)
        omega, alpha, wrench = (
            np.asarray(v).T for v in self.wrench.map(kk)(np.hstack(list(rots)), euls.T, d_eul.T, dd_eul.T, acc.T)
        )
        if self.legs is not None:
            if plats is None:
                raise ValueError("leg masses need the platform joint centres of every sample (plats)")
            wrench = wrench + self.leg_wrenches(plats, points, acc, omega, alpha)
        out = self._mapped(kk)(np.hstack(list(jacs)), qs.T, np.hstack(list(rots)), euls.T, wrench.T)
        f, f_static = (np.asarray(v).T for v in out[:2])
        if self.legs is not None:  # the static forces carry the legs' weight too (precision/leg_masses.py)
            jts = np.asarray(out[2]).reshape(6, kk, -1).transpose(1, 0, 2)
            w_legs = self.loads._leg_statics(plats, points)[0]
            f_static = f_static - np.einsum("kij,ki->kj", jts, w_legs)
        return SampleDynamics(np.asarray(times, float), vel, acc, omega, alpha, wrench, f, f_static)

    def sample_wrenches(self, times, points, euls) -> np.ndarray:
        """(K, 6) W of the commanded samples (P (K, 3), Euler angles (K, 3) rad, their rotation
        by the problem's convention): what the NLP's dynamic leg-force rows are fed, one per
        pose (:func:`with_sample_wrenches`)."""

        return self.sample_motion(times, points, euls)[0]

    def sample_motion(self, times, points, euls) -> tuple:
        """(W (K, 6), motion (K, 12) or None): the payload's wrench of the commanded samples and,
        with leg masses, each sample's ``PlatformPose.motion`` (precision/leg_masses.py)."""
        from ..model.rotations import rotation_from_euler

        points, euls = np.asarray(points, float), np.asarray(euls, float)
        _, acc = time_derivatives(times, points)
        d_eul, dd_eul = time_derivatives(times, euls)
        rots = [rotation_from_euler(e, self.loads.euler) for e in euls]
        mapped = self.wrench.map(len(points))
        omega, alpha, wrench = (np.asarray(v).T for v in mapped(np.hstack(rots), euls.T, d_eul.T, dd_eul.T, acc.T))
        if self.legs is None:
            return wrench, None
        a_si, big = motion_terms(acc, omega, alpha, self.loads.metres)
        return wrench, np.array([pose_motion(a, b) for a, b in zip(a_si, big)])


def uses_dynamic_forces(problem) -> bool:
    """Whether the design NLP bounds (or minimises) the dynamic leg forces: a timed trajectory
    with a payload and ``constraints.max_leg_force`` (which then bounds the static and the
    dynamic forces at every sample) or ``objective: {kind: dynamic_force}``."""
    bounds = getattr(problem.constraints, "objective_bounds", ())  # a Pareto point's epsilons (design/pareto.py)
    bounded = any(b.objective.kind == "dynamic_force" for b in bounds)
    return (
        problem.trajectory_times is not None
        and problem.payload is not None
        and (problem.constraints.max_leg_force is not None or problem.objective.kind == "dynamic_force" or bounded)
    )


def with_sample_wrenches(problem):
    """``problem`` with each trajectory sample's W (module docstring) on its pose
    (``PlatformPose.wrench``) when the NLP needs them (:func:`uses_dynamic_forces`): a pose then
    carries the wrench of its own sample into any subset of the poses (the exchange solve).
    Applied by :func:`casadi_pm.design.optimize.optimize_design` on the whole problem, before
    anything takes a subset of its poses (the spec layer does not import this one)."""
    from dataclasses import replace

    if not uses_dynamic_forces(problem) or problem.poses[0].wrench is not None:  # none needed, or there
        return problem
    poses = problem.poses
    w, motion = dynamics_model(problem).sample_motion(
        problem.trajectory_times, [p.point for p in poses], [p.euler for p in poses]
    )
    return replace(
        problem,
        poses=tuple(
            replace(p, wrench=tuple(map(float, wk)), motion=None if motion is None else tuple(motion[k]))
            for k, (p, wk) in enumerate(zip(poses, w))
        ),
    )
