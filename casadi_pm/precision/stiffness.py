"""Precision under load: the platform's stiffness, its deflection under the payload and the
file's load, the static leg forces and the first natural frequencies (``stiffness:``,
``payload:``; :mod:`casadi_pm.spec.loads`).

Everything follows from the platform Jacobian J = d(X, Y, Z, phi, psi, theta)/dq the model
already has.  Its Euler-angle rows are turned into the small rotation vector w of the
platform (base frame, R' = exp([w]x) R) by ``E(euler)``, w = E d(euler):

    J_t = [J_xyz; E J_euler]                         twist Jacobian (6 x m): (dP, w) = J_t dq
    K_q = diag(k_i), k_i given or E A_i / L_i        axial leg stiffness, L_i = sign_i (q_i + offset_i)
    1 / k_i <- 1 / k_i + 1 / k_joint,i               with ``stiffness.joints``: the joints in series
    C = J_t K_q^-1 J_t^T,  K = C^-1 = J_t^-T K_q J_t^-1  compliance and Cartesian stiffness at P
    w_p = (m g, R (c - P) x m g)                     the payload's wrench at P (base frame)
    f = -J_t^T w_p - J^T (load.force, load.moment)   static leg forces (model/statics.py's sign:
                                                     the actuators' driving forces; the file's load
                                                     moment is the paper's, conjugate to the Euler angles)
    dq = -K_q^-1 f,  dx = J_t dq = C w               leg deflections and the platform's (dP, w)

so a leg force f_i > 0 pushes (the leg is in compression carrying it) and a payload under
gravity sags its platform (dZ < 0).  The natural frequencies solve K v = omega^2 M v with the
rigid platform's mass matrix at P (massless legs; c = R (CoM - P) in the base frame)

    M = [[m I, -m [c]x], [m [c]x, R I_c R^T - m [c]x^2]],

computed as the eigenvalues mu of L^T M L with C = L L^T (mu = 1 / omega^2; a point mass,
M of rank 3, gives three finite frequencies and three infinite ones).  Units: N, the
file's length unit, rad; omega^2 = lambda / (metres per length unit) in s^-2.

Joint compliance (``stiffness.joints.k``) is the simplest sound model: the two joints of a leg
as one axial spring in series with the leg, so the leg force passes through both and their
axial deflections add (1 / k_eff = 1 / k_leg + 1 / k_joint, Hooke's springs in series).  A
massless UPS or SPS leg is a two-force member: its joints pass the axial leg force only, so of
their compliance only the part along the leg axis is loaded, and it is in series with the leg
(the transverse and rotational compliance of a joint carries no load here; in a mechanism whose
joints carry moments it would need the virtual joint method's 6 x 6 stiffness per joint:
Pashkevich, Chablat and Wenger, "Stiffness analysis of overconstrained parallel manipulators",
Mechanism and Machine Theory 44(5), 2009).

One CasADi Function (``pose_loads``) holds the closed forms: called with SX it gives the
NLP's objective entries and constraint rows (:mod:`casadi_pm.design.objectives`,
:mod:`casadi_pm.design.pose_block`), mapped over the poses it gives the numbers of the
report in one call (:meth:`LoadModel.batch`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..memo import Memo
from ..model.rotations import rotation
from ..numeric.evaluate import NumericFunction
from ..spec.units import LENGTH_UNITS
from .sensitivity import rotation_rate_rows

MAX_MODELS = 8  # LoadModels kept per process (each holds its Functions)
_MODELS: Memo[LoadModel] = Memo(
    "load_model", MAX_MODELS, "a few MB of Functions each; a search or a Pareto sweep asks for one or two load cases"
)
_EULER_RATES: Memo[ca.Function] = Memo("euler_rate_map", 12, "one small Function per Euler convention (12 exist)")


def euler_rate_map(convention: str) -> ca.Function:
    """``euler_rate_map(euler) -> E`` (3 x 3): w = E d(euler), w the platform's small rotation
    vector (base frame) and euler the problem's angles in the paper's order.  Built once."""

    def build() -> ca.Function:
        e = ca.SX.sym("euler", 3)
        rot = rotation([e[0], e[1], e[2]], convention)
        rates = rotation_rate_rows(rot, ca.jacobian(ca.vec(rot), e))
        return ca.Function(f"euler_rate_map_{convention}", [e], [rates], ["euler"], ["E"])

    return _EULER_RATES.get((convention,), build)


class LoadedPose(NamedTuple):
    """What the compliance objective needs at one pose beside J (numbers or CasADi symbols)."""

    loads: LoadModel
    q: object
    rotation: object
    euler: object
    wrench: object = None  # a timed trajectory's sample: W of precision/dynamics.py (the pose's target)
    plat: object = None  # the m x 3 platform joint centres (base frame): the legs' share with leg masses
    point: object = None  # P (3)
    base: object = None  # the m x 3 base joint centres (base frame): legs as bodies (precision/leg_bodies.py)


@dataclass
class PoseLoads:
    """The numbers of :meth:`LoadModel.batch` for K poses (arrays with the pose first)."""

    deflection: np.ndarray  # (K, 6): dX, dY, dZ (length unit), rx, ry, rz (rad)
    leg_forces: np.ndarray  # (K, m) N
    compliance: np.ndarray  # (K, 6, 6)
    stiffness: np.ndarray  # (K, 6, 6) C^-1
    leg_stiffness: np.ndarray  # (K, m) N per length unit
    wrench: np.ndarray  # (K, 6) the payload's wrench at P (N, N length unit)
    # (K, 6) Hz, ascending (inf where M is singular); None without payload or with fewer than six legs
    frequencies: np.ndarray | None
    # (K, m) N: J_t^T W - J^T load of a timed trajectory's samples (batch's ``wrenches``), else None
    dynamic_leg_forces: np.ndarray | None = None


def load_model(problem) -> LoadModel:
    """The :class:`LoadModel` of ``problem``, built once per content in a process (and found
    again for the same Problem object without hashing it: the analysis asks at every pose)."""
    mech = problem.mechanism
    legs = getattr(mech, "legs", ())
    signs = tuple(getattr(leg, "sign", 1.0) for leg in legs)
    offsets = tuple(getattr(leg, "offset", 0.0) for leg in legs)
    parts = (
        problem.stiffness,
        problem.payload,
        problem.load,
        problem.platform,
        problem.units.length,
        signs,
        offsets,
        len(problem.actuators),
    )
    return _MODELS.get(parts, lambda: LoadModel(problem, signs, offsets), owner=problem)


class LoadModel:
    """The load case of one problem: leg stiffness, payload, the file's load; its Functions."""

    def __init__(self, problem, signs=(), offsets=()):
        self.n = n = len(problem.actuators)
        self.euler = problem.platform.euler
        self.stiffness, self.payload = problem.stiffness, problem.payload
        self.load = np.concatenate([np.asarray(problem.load.force, float), np.asarray(problem.load.moment, float)])
        self.signs = np.asarray(signs or (1.0,) * n, float)
        self.offsets = np.asarray(offsets or (0.0,) * n, float)
        self.metres = LENGTH_UNITS[problem.units.length]  # metres per length unit
        point = np.asarray(problem.platform.point, float)
        pay = self.payload
        self.arm = np.asarray(pay.center_of_mass, float) - point if pay else np.zeros(3)  # P -> CoM, platform frame
        self.weight = np.asarray(pay.weight, float) if pay else np.zeros(3)
        # payload.leg_mass: each leg a point mass at mid-leg (precision/leg_masses.py), in the
        # statics and the mass matrix as in the dynamics
        self.leg_mass = tuple(pay.leg_mass) if pay is not None and pay.leg_mass is not None else None
        # payload.leg_mass as {cylinder, piston}: rigid legs about their base joints (precision/leg_bodies.py)
        self.leg_bodies = pay.leg_bodies if pay is not None else None
        self.gravity = np.asarray(pay.gravity, float) if pay else np.zeros(3)

    def leg_stiffness(self, q):
        """k_i (N per length unit): given, or E A_i / L_i with L_i = sign_i (q_i + offset_i); in
        series with the joints' axial stiffness where given (module docstring)."""
        s = self.stiffness
        if s is None:  # leg forces alone (no stiffness given): the deflections are then per unit stiffness
            return ca.DM.ones(self.n)
        if not s.per_length:
            k = ca.DM(s.k)
        else:
            length = (q + ca.DM(self.offsets)) * ca.DM(self.signs)
            k = ca.DM(s.ea) / length
        if s.joint_k is None:
            return k
        joint = ca.DM(s.joint_k)
        return k * joint / (k + joint)

    @cached_property
    def pose_loads(self) -> ca.Function:
        """``pose_loads(J, q, R, euler) -> (dx, f, C, J_t, k, w)`` of one pose (module docstring)."""
        n = self.n
        jac, q = ca.SX.sym("J", 6, n), ca.SX.sym("q", n)
        rot, eul = ca.SX.sym("R", 3, 3), ca.SX.sym("euler", 3)
        rates = euler_rate_map(self.euler)(eul)
        jt = ca.vertcat(jac[:3, :], ca.mtimes(rates, jac[3:, :]))
        k = self.leg_stiffness(q)
        weight = ca.DM(self.weight)
        w = ca.vertcat(weight, ca.cross(ca.mtimes(rot, ca.DM(self.arm)), weight))
        f = -ca.mtimes(jt.T, w) - ca.mtimes(jac.T, ca.DM(self.load))
        dx = ca.mtimes(jt, -f / k)
        scaled = jt / ca.repmat(ca.sqrt(k).T, 6, 1)  # J_t K_q^-1/2
        comp = ca.mtimes(scaled, scaled.T)
        return ca.Function(
            "pose_loads",
            [jac, q, rot, eul],
            [dx, f, comp, jt, k, w],
            ["J", "q", "R", "euler"],
            ["dx", "f", "C", "J_t", "k", "w"],
        )

    @cached_property
    def legs_static(self) -> ca.Function | None:
        """``leg_statics(B, P, A) -> (w_legs, M_legs)`` of precision/leg_masses.py (point masses) or
        precision/leg_bodies.py (cylinder and piston bodies), None without leg masses."""
        if self.leg_bodies is not None:
            from .leg_bodies import leg_body_function

            return leg_body_function(self.leg_bodies, self.gravity)
        if self.leg_mass is None:
            return None
        from .leg_masses import leg_static_function

        return leg_static_function(self.leg_mass, self.gravity)

    @cached_property
    def frequency(self) -> ca.Function:
        """``pose_frequency`` of :mod:`casadi_pm.precision.frequency` (constraints.min_frequency)."""
        from .frequency import frequency_function

        return frequency_function(self)

    @cached_property
    def _numeric(self) -> NumericFunction:
        return NumericFunction(self.pose_loads)  # bound NumPy buffers: ~10x faster than a DM call

    def _call(self, jac, q, rot, eul, plat=None, point=None, base=None):
        """(dx, f, C, J_t, k, w) of one pose; with leg masses the legs' weight w_legs added to w
        (f -= J_t^T w_legs, dx += C w_legs: precision/leg_masses.py, leg_bodies.py), which needs
        ``plat`` and ``point`` (and ``base`` for legs as bodies)."""
        symbolic = any(isinstance(v, (ca.SX, ca.MX)) for v in (jac, q, rot, eul, plat, point, base))
        if symbolic:
            out = list(self.pose_loads(jac, q, rot, eul))
        else:
            out = [v.ravel() if v.shape[1] == 1 else v for v in self._numeric(jac, q, rot, eul)]
        if self.legs_static is None:
            return out
        if plat is None or point is None or (base is None and self.leg_bodies is not None):
            raise ValueError("leg masses (payload.leg_mass) need the joint centres and P of the pose")
        dx, f, comp, jt, k, w = out
        base = self._base(base)
        if symbolic:
            w_legs = self.legs_static(plat, ca.vec(point), base)[0]
            return [dx + ca.mtimes(comp, w_legs), f - ca.mtimes(jt.T, w_legs), comp, jt, k, w + w_legs]
        w_legs = np.asarray(
            self.legs_static(np.asarray(plat, float), np.asarray(point, float).ravel(), np.asarray(base, float))[0]
        ).ravel()
        return [dx + comp @ w_legs, f - jt.T @ w_legs, comp, jt, k, w + w_legs]

    def _base(self, base):
        """The base joint centres the legs' Function is given: the midpoint masses do not use them
        (zeros stand in when a caller has none)."""
        return np.zeros((self.n, 3)) if base is None else base

    def deflection(self, jac, q, rot, eul, plat=None, point=None, base=None):
        """dx (6) of one pose: numbers in, a NumPy array out; CasADi symbols in, an expression out."""
        return self._call(jac, q, rot, eul, plat, point, base)[0]

    def leg_forces(self, jac, q, rot, eul, plat=None, point=None, base=None):
        """f (m) of one pose, as :meth:`deflection`."""
        return self._call(jac, q, rot, eul, plat, point, base)[1]

    def _mapped(self, k: int) -> ca.Function:
        # a lazy attribute per pose count (a few counts per run: the poses, the exchange's grid)
        maps = self.__dict__.setdefault("_maps", Memo("load_model_map", 8, "one mapped Function per batch size"))
        return maps.get((k,), lambda: self.pose_loads.map(k))

    def batch(self, jacs, qs, rots, euls, wrenches=None, plats=None, points=None, bases=None) -> PoseLoads:
        """Every number of the module docstring at K poses in one mapped call: ``jacs`` (K, 6, m),
        ``qs`` (K, m), ``rots`` (K, 3, 3), ``euls`` (K, 3); with ``wrenches`` (K, 6: the samples'
        W of precision/dynamics.py) the dynamic leg forces too; with leg masses ``plats`` (K, m, 3)
        and ``points`` (K, 3) are needed (the legs' weight and mass: precision/leg_masses.py), and
        for legs as bodies ``bases`` (K, m, 3) too (precision/leg_bodies.py)."""
        jacs, qs = np.asarray(jacs, float), np.asarray(qs, float)
        rots, euls = np.asarray(rots, float), np.asarray(euls, float)
        kk, n = qs.shape
        out = self._mapped(kk)(
            np.hstack(list(jacs)) if kk else np.zeros((6, 0)),
            qs.T,
            np.hstack(list(rots)) if kk else np.zeros((3, 0)),
            euls.T,
        )
        dx, f, comp, jt, k, w = (np.asarray(v) for v in out)
        comp = comp.reshape(6, kk, 6).transpose(1, 0, 2)
        comp = 0.5 * (comp + comp.transpose(0, 2, 1))
        jts = jt.reshape(6, kk, n).transpose(1, 0, 2)
        leg_mass = None
        if self.legs_static is not None and kk:
            if plats is None or points is None or (bases is None and self.leg_bodies is not None):
                raise ValueError("leg masses (payload.leg_mass) need the joint centres and P of every pose")
            w_legs, leg_mass = self._leg_statics(plats, points, bases)
            dx = dx + np.einsum("kij,kj->ik", comp, w_legs)
            f = f - np.einsum("kij,ki->jk", jts, w_legs)
            w = w + w_legs.T
        full_rank = self.n >= 6 and bool(np.all(np.linalg.matrix_rank(comp) == 6))
        # fewer than six legs (a DH mechanism of fewer actuators): C is singular, K = C^+ holds only
        # the directions the legs hold, and the platform has free motions: no frequencies
        stiff = np.linalg.inv(comp) if full_rank else np.linalg.pinv(comp, hermitian=True)
        freqs = self._frequencies(comp, rots, leg_mass) if self.payload is not None and full_rank else None
        dyn = None
        if wrenches is not None:
            dyn = dynamic_leg_forces(jts, jacs, np.asarray(wrenches, float), self.load)
        return PoseLoads(dx.T, f.T, comp, 0.5 * (stiff + stiff.transpose(0, 2, 1)), k.T, w.T, freqs, dyn)

    def _leg_statics(self, plats, points, bases=None) -> tuple:
        """((K, 6) w_legs, (K, 6, 6) M_legs) of K poses (precision/leg_masses.py, leg_bodies.py)."""
        assert self.legs_static is not None
        kk = len(points)
        cache = self.__dict__.setdefault("_leg_maps", {})
        if kk not in cache:
            cache[kk] = self.legs_static.map(kk)
        if bases is None:
            bases = [self._base(None)] * kk
        w, m = cache[kk](
            np.hstack([np.asarray(b, float) for b in plats]),
            np.asarray(points, float).reshape(kk, 3).T,
            np.hstack([np.asarray(a, float) for a in bases]),
        )
        return np.asarray(w).T, np.asarray(m).reshape(6, kk, 6).transpose(1, 0, 2)

    def mass_matrix(self, rots) -> np.ndarray:
        """(K, 6, 6) the rigid platform's mass matrix at P in the base frame (module docstring)."""
        pay = self.payload
        m = pay.mass
        rots = np.asarray(rots, float)
        c = rots @ self.arm  # (K, 3)
        cx = np.zeros((len(c), 3, 3))
        cx[:, 0, 1], cx[:, 0, 2], cx[:, 1, 2] = -c[:, 2], c[:, 1], -c[:, 0]
        cx -= cx.transpose(0, 2, 1)
        inertia = rots @ np.asarray(pay.inertia, float) @ rots.transpose(0, 2, 1)
        top = np.concatenate([np.broadcast_to(m * np.eye(3), cx.shape), -m * cx], axis=2)
        bottom = np.concatenate([m * cx, inertia - m * cx @ cx], axis=2)
        return np.concatenate([top, bottom], axis=1)

    def _frequencies(self, comp, rots, leg_mass=None) -> np.ndarray:
        """(K, 6) Hz ascending: omega^2 = 1 / mu (mu the eigenvalues of L^T M L, C = L L^T),
        in s^-2 after dividing by the metres per length unit; ``leg_mass`` (K, 6, 6) the legs'
        share of M (precision/leg_masses.py)."""
        low = np.linalg.cholesky(comp)
        mass = self.mass_matrix(rots) if leg_mass is None else self.mass_matrix(rots) + leg_mass
        mu = np.linalg.eigvalsh(low.transpose(0, 2, 1) @ mass @ low)
        tiny = 1e-12 * np.max(np.abs(mu), axis=1, keepdims=True)
        with np.errstate(divide="ignore"):
            omega2 = np.where(mu > tiny, 1.0 / np.where(mu > tiny, mu, 1.0), np.inf) / self.metres
        return np.sort(np.sqrt(omega2) / (2 * math.pi), axis=1)


def compliance_entries(pose: LoadedPose, jac, rows, characteristic_length):
    """The compliance objective's entries: the chosen rows of dx (schema.DEFLECTION_ROWS),
    rotations times the characteristic length (so every entry is a length)."""
    from ..spec.schema import DEFLECTION_ROWS

    dx = pose.loads.deflection(jac, pose.q, pose.rotation, pose.euler, pose.plat, pose.point, pose.base)
    idx = [DEFLECTION_ROWS.index(r) for r in rows]
    scale = [1.0 if i < 3 else characteristic_length for i in idx]
    if isinstance(dx, (ca.SX, ca.MX)):
        return ca.vertcat(*(s * dx[i] for s, i in zip(scale, idx)))
    return np.array([s * dx[i] for s, i in zip(scale, idx)])


def load_rows(problem, pose: LoadedPose, jac):
    """The NLP's rows of ``constraints.max_deflection`` (dX, dY, dZ), ``max_leg_force`` (f) and
    ``min_frequency`` (precision/frequency.py), with their bounds: (rows (SX), lower, upper);
    empty when the problem has none of them."""
    c = problem.constraints
    parts: list = []
    lb: list = []
    ub: list = []
    if c.min_frequency is not None:
        from .frequency import frequency_rows

        parts, lb, ub = frequency_rows(problem, pose, jac)
    if c.max_deflection is None and c.max_leg_force is None:
        return parts, lb, ub
    out = pose.loads._call(jac, pose.q, pose.rotation, pose.euler, pose.plat, pose.point, pose.base)
    if c.max_deflection is not None:
        parts.append(out[0][:3])
        lb += [-c.max_deflection] * 3
        ub += [c.max_deflection] * 3
    if c.max_leg_force is not None:
        parts.append(out[1])
        lb += [-c.max_leg_force] * len(problem.actuators)
        ub += [c.max_leg_force] * len(problem.actuators)
    if c.max_leg_force is not None and pose.wrench is not None:  # the dynamic ones (precision/dynamics.py)
        parts.append(dynamic_leg_forces(out[3], jac, pose.wrench, pose.loads.load))
        lb += [-c.max_leg_force] * len(problem.actuators)
        ub += [c.max_leg_force] * len(problem.actuators)
    return parts, lb, ub


def load_margins(problem, loads: PoseLoads) -> dict:
    """Relative slacks per pose of the two constraints (negative: violated), for the exchange."""
    c, out = problem.constraints, {}
    if c.max_deflection is not None:
        out["max_deflection"] = 1.0 - np.max(np.abs(loads.deflection[:, :3]), axis=1) / c.max_deflection
    if c.max_leg_force is not None:
        forces = np.abs(loads.leg_forces)
        if loads.dynamic_leg_forces is not None:
            forces = np.maximum(forces, np.abs(loads.dynamic_leg_forces))
        out["max_leg_force"] = 1.0 - np.max(forces, axis=1) / c.max_leg_force
    if c.min_frequency is not None and loads.frequencies is not None:
        out["min_frequency"] = 1.0 - c.min_frequency / loads.frequencies[:, 0]
    return out


def uses_loads(problem) -> bool:
    """Whether the NLP sees the load case (the compliance or dynamic-force objective or a
    constraint under load)."""
    c = problem.constraints
    limits = (c.max_deflection, c.max_leg_force, c.min_frequency)
    return problem.objective.kind in ("compliance", "dynamic_force") or any(v is not None for v in limits)


def dynamic_leg_forces(jt, jac, wrench, load):
    """f = J_t^T W - J^T load (precision/dynamics.py): NumPy (K, 6, m), (K, 6, m), (K, 6), (6,) ->
    (K, m), or CasADi of one pose."""
    if isinstance(jt, (ca.SX, ca.MX)):
        return ca.mtimes(jt.T, wrench) - ca.mtimes(jac.T, ca.DM(load))
    return np.einsum("kij,ki->kj", jt, wrench) - np.einsum("kij,i->kj", jac, load)
