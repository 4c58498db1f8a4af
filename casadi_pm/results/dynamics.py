"""The ``dynamics`` section of a result: the inverse dynamics of the payload along a timed
trajectory (``workspace.trajectory.duration``; :mod:`casadi_pm.precision.dynamics`) for
each analysed design.

Read from the typed pose records (P, the Euler angles, the orientation, the Jacobian and the
actuators of each sample's selected mode), one mapped CasADi call per design.  Every sample
must be a regular pose of the design (the differences in time need each neighbour): with a
singular or unassembled sample the design has no ``dynamics`` record and the section says why.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from ..precision.dynamics import dynamics_model
from . import types as T


@dataclass
class LegDynamics(T.Record):
    leg: int  # 1-based
    actuator: str
    worst_static_force: float  # signed, N: the static leg force of largest magnitude over the samples
    worst_static_sample: int  # 1-based pose number
    worst_static_time: float  # s
    worst_dynamic_force: float  # signed, N
    worst_dynamic_sample: int
    worst_dynamic_time: float
    worst_dynamic_point: List[float]  # P there (length unit)
    worst_dynamic_euler: List[float]  # the Euler angles there (rad)


@dataclass
class Peak(T.Record):
    quantity: str  # velocity, acceleration (of P), angular_velocity, angular_acceleration
    value: float  # the largest Euclidean norm over the samples
    unit: str
    sample: int
    time: float


@dataclass
class Dynamics(T.Record):
    """One design's inverse dynamics over the trajectory's samples (arrays in sample order)."""

    method: str  # how the derivatives were taken
    units: Dict[str, str]
    mass: float  # kg (0: no payload, the forces are the file's load only)
    leg_mass: Optional[List[float]]  # kg per leg, a point mass at mid-length (precision/leg_masses.py); None: massless
    legs: List[LegDynamics]
    peaks: List[Peak]
    times: np.ndarray  # (K,) s
    velocity: np.ndarray  # (K, 3) of P
    acceleration: np.ndarray  # (K, 3)
    angular_velocity: np.ndarray  # (K, 3) rad/s, base frame
    angular_acceleration: np.ndarray  # (K, 3) rad/s^2
    wrench: np.ndarray  # (K, 6) what the legs supply at P: F (N), M_P (N length unit)
    leg_forces: np.ndarray  # (K, m) dynamic, N
    static_leg_forces: np.ndarray  # (K, m) N
    # constraints.max_leg_force as given: it bounds the static and the dynamic forces of every sample
    max_leg_force: Optional[float] = T._omit_none()


METHOD = (
    "second-order finite differences in time of the sampled poses (central inside, one-sided at the "
    "ends); omega = E(euler) euler', alpha = E euler'' + (dE/dt) euler'; Newton-Euler at the CoM moved "
    "to P; leg forces by virtual work through J_t"
)
LEGS = {
    None: ", massless legs",
    "mass": ", each leg a point mass at the midpoint of its joint centres (precision/leg_masses.py)",
}


def _regular_modes(result, tag) -> Optional[list]:
    out = []
    for pose in result.poses:
        rec = getattr(pose, tag, None)
        if not isinstance(rec, T.PoseDesign):
            return None
        out.append(rec.selected)
    return out


def _worst(values) -> int:
    return int(np.argmax(np.abs(values)))


def dynamics_of_modes(problem, modes) -> Dynamics:
    """The :class:`Dynamics` of one design's selected modes, one per trajectory sample."""
    times = np.asarray(problem.trajectory_times, float)
    points = np.array([m.platform_point for m in modes], float)
    euls = np.array([[m.euler.phi, m.euler.psi, m.euler.theta] for m in modes], float)
    out = dynamics_model(problem).batch(
        times,
        points,
        euls,
        [m.jacobian for m in modes],
        [list(m.actuators.values()) for m in modes],
        [m.orientation for m in modes],
        [m.joint_centres.platform for m in modes],
    )
    legs = []
    for i, name in enumerate(problem.actuators):
        s, d = _worst(out.static_leg_forces[:, i]), _worst(out.leg_forces[:, i])
        legs.append(
            LegDynamics(
                leg=i + 1,
                actuator=name,
                worst_static_force=float(out.static_leg_forces[s, i]),
                worst_static_sample=s + 1,
                worst_static_time=float(times[s]),
                worst_dynamic_force=float(out.leg_forces[d, i]),
                worst_dynamic_sample=d + 1,
                worst_dynamic_time=float(times[d]),
                worst_dynamic_point=[float(v) for v in points[d]],
                worst_dynamic_euler=[float(v) for v in euls[d]],
            )
        )
    u = problem.units.length
    peaks = []
    for name, values, unit in (
        ("velocity", out.velocity, f"{u}/s"),
        ("acceleration", out.acceleration, f"{u}/s^2"),
        ("angular_velocity", out.omega, "rad/s"),
        ("angular_acceleration", out.alpha, "rad/s^2"),
    ):
        norms = np.linalg.norm(values, axis=1)
        k = int(np.argmax(norms))
        peaks.append(Peak(name, float(norms[k]), unit, k + 1, float(times[k])))
    return Dynamics(
        method=METHOD + LEGS["mass" if problem.payload is not None and problem.payload.leg_mass else None],
        units={"time": "s", "length": u, "force": "N", "moment": f"N {u}", "angle": "rad"},
        mass=dynamics_model(problem).mass,
        leg_mass=None
        if problem.payload is None or problem.payload.leg_mass is None
        else list(problem.payload.leg_mass),
        legs=legs,
        peaks=peaks,
        times=times,
        velocity=out.velocity,
        acceleration=out.acceleration,
        angular_velocity=out.omega,
        angular_acceleration=out.alpha,
        wrench=out.wrench,
        leg_forces=out.leg_forces,
        static_leg_forces=out.static_leg_forces,
        max_leg_force=problem.constraints.max_leg_force,
    )


def dynamics_section(problem, result) -> Optional[Dict[str, object]]:
    """Per analysed design ("initial", "final"): its :class:`Dynamics`, or a string saying why
    there is none; None for a problem without a timed trajectory."""
    times = problem.trajectory_times
    if times is None:
        return None
    out: Dict[str, object] = {}
    for tag in ("initial", "final"):
        if tag == "final" and not any(isinstance(getattr(p, "final", None), T.PoseDesign) for p in result.poses):
            continue
        modes = _regular_modes(result, tag) if len(result.poses) == len(times) else None
        if modes is None:
            out[tag] = "not computed: a trajectory sample is not a regular pose of this design"
        else:
            out[tag] = dynamics_of_modes(problem, modes)
    return out or None


LIMIT_RTOL = 1e-9  # as results/loads.py: beyond the limit by more than this (relative) is a violation


def dynamic_violations(dynamics) -> list:
    """``max_leg_force`` re-checked on the dynamic leg forces of one design's samples (the static
    ones are results/loads.py's); [] without a record or a limit."""
    if dynamics is None or isinstance(dynamics, str) or dynamics.max_leg_force is None:
        return []
    limit, out = dynamics.max_leg_force, []
    for k, j in zip(*np.nonzero(np.abs(dynamics.leg_forces) > limit * (1 + LIMIT_RTOL))):
        v, leg = float(dynamics.leg_forces[k, j]), dynamics.legs[j].actuator
        out.append(
            T.Violation(
                "max_leg_force",
                int(k) + 1,
                leg,
                v,
                limit,
                f"pose {k + 1} (t = {dynamics.times[k]:.4g} s): dynamic leg force {leg} = {v:.6g} N, beyond "
                f"+-{limit:.6g} (constraints.max_leg_force)",
            )
        )
    return out
