"""The ``loads`` section of a result: precision under load at every regular pose of each
analysed design (``stiffness:``, ``payload:``; :mod:`casadi_pm.precision.stiffness`).

Read from the typed pose records (their Jacobian, orientation, Euler angles, actuators and
joint centres), so no kinematics is evaluated again: one mapped CasADi call per design for
the closed forms, NumPy for the eigenvalues and the natural frequencies.  The constraints
``max_deflection``, ``max_leg_force`` and ``min_frequency`` are re-checked here, on those
numbers (the frequencies by NumPy's eigensolver, not the NLP's minors), into the diagnostics
(:func:`load_violations`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from ..precision.stiffness import load_model
from ..spec.schema import DEFLECTION_ROWS
from . import types as T

LIMIT_RTOL = 1e-9  # a deflection or leg force beyond its limit by more than this (relative) is a violation


@dataclass
class LegLoad(T.Record):
    leg: int  # 1-based
    actuator: str
    actuator_range: List[float]  # [min, max] of the actuator value over the poses
    stroke: Optional[List[float]]  # constraints.stroke of this actuator, if given
    length_range: List[float]  # [min, max] of the leg length (joint centre to joint centre)
    worst_force: float  # the static leg force of largest magnitude (N, signed: > 0 pushes)
    worst_force_pose: int
    stiffness_range: List[float]  # [min, max] of k_i (N per length unit)


@dataclass
class AxisLoad(T.Record):
    axis: str  # X Y Z (P's translation) rx ry rz (small rotation, base frame)
    stiffness_min: float  # min over the poses of the diagonal K_ii (N/length unit or N length unit/rad)
    stiffness_min_pose: int
    deflection_worst: float  # the deflection of largest magnitude (length unit or rad, signed)
    deflection_worst_pose: int


@dataclass
class Loads(T.Record):
    """One design's load case over its regular poses (per-pose arrays in pose order)."""

    stiffness_given: Optional[str]  # "k", "E, area", or None (leg forces only)
    # stiffness.joints.k per leg (N per length unit), in series with the leg: the legs' k_i are the effective ones
    joint_stiffness: Optional[List[float]]
    payload: Optional[dict]  # mass (kg), center_of_mass (platform frame), gravity (m/s^2)
    units: Dict[str, str]  # force, length, stiffness, rotational stiffness, frequency
    poses: List[int]  # the regular poses (1-based) the arrays are over
    legs: List[LegLoad]
    axes: List[AxisLoad]
    translational_eigenvalues_min: Optional[float]  # min over poses of the smallest eigenvalue of K[:3, :3]
    translational_eigenvalues_pose: Optional[int]
    stiffness_eigenvalues_min: Optional[float]  # of the full K (mixed units: a rank check, not a stiffness)
    first_frequency_hz: Optional[float]  # min over the poses of the first natural frequency
    first_frequency_pose: Optional[int]
    frequencies_hz: Optional[List[float]]  # the six at that pose, ascending
    deflection: np.ndarray  # (K, 6) per regular pose: dX, dY, dZ, rx, ry, rz
    leg_forces: np.ndarray  # (K, m) N
    wrench: np.ndarray  # (K, 6) the payload's wrench at P, base frame (N, N length unit)
    translational_eigenvalues: Optional[np.ndarray]  # (K, 3)
    first_frequencies_hz: Optional[np.ndarray]  # (K,)
    max_deflection: Optional[float] = T._omit_none()  # the constraints, as given (length unit, N)
    max_leg_force: Optional[float] = T._omit_none()
    min_frequency: Optional[float] = T._omit_none()  # Hz, as given


def _regular(result, tag):
    out = []
    for k, pose in enumerate(result.poses):
        rec = getattr(pose, tag, None)
        if isinstance(rec, T.PoseDesign):
            out.append((k + 1, rec.selected))
    return out


def _worst(values, poses):
    """(signed value of largest magnitude, its pose) of a per-pose column."""
    i = int(np.argmax(np.abs(values)))
    return float(values[i]), poses[i]


def loads_design(problem, result, tag) -> Optional[Loads]:
    """The :class:`Loads` of the ``tag`` design of ``result`` (None without a regular pose)."""
    return loads_of_modes(problem, _regular(result, tag))


def loads_of_modes(problem, modes) -> Optional[Loads]:
    """The :class:`Loads` of one design's selected modes ``[(pose number, Mode)]`` (None if empty)."""
    if not modes:
        return None
    poses = [k for k, _ in modes]
    jacs = [m.jacobian for _, m in modes]
    qs = np.array([list(m.actuators.values()) for _, m in modes], float)
    rots = [m.orientation for _, m in modes]
    euls = [[m.euler.phi, m.euler.psi, m.euler.theta] for _, m in modes]
    plats = [m.joint_centres.platform for _, m in modes]
    points = [m.platform_point for _, m in modes]
    bases = [m.joint_centres.base for _, m in modes]
    out = load_model(problem).batch(jacs, qs, rots, euls, plats=plats, points=points, bases=bases)
    lengths = np.array([np.linalg.norm(m.joint_centres.platform - m.joint_centres.base, axis=1) for _, m in modes])
    stroke = problem.constraints.stroke
    legs = []
    for i, name in enumerate(problem.actuators):
        f, fp = _worst(out.leg_forces[:, i], poses)
        legs.append(
            LegLoad(
                leg=i + 1,
                actuator=name,
                actuator_range=[float(qs[:, i].min()), float(qs[:, i].max())],
                stroke=list(stroke[i]) if stroke else None,
                length_range=[float(lengths[:, i].min()), float(lengths[:, i].max())],
                worst_force=f,
                worst_force_pose=fp,
                stiffness_range=[float(out.leg_stiffness[:, i].min()), float(out.leg_stiffness[:, i].max())],
            )
        )
    given = problem.stiffness is not None
    diag = np.diagonal(out.stiffness, axis1=1, axis2=2)
    axes = []
    for j, ax in enumerate(DEFLECTION_ROWS):
        d, dp = _worst(out.deflection[:, j], poses)
        i = int(np.argmin(diag[:, j]))
        axes.append(
            AxisLoad(
                ax,
                float(diag[i, j]) if given else math.nan,
                poses[i],
                d if given else math.nan,
                dp,
            )
        )
    trans = np.linalg.eigvalsh(out.stiffness[:, :3, :3]) if given else None
    full = np.linalg.eigvalsh(out.stiffness) if given else None
    t_i = int(np.argmin(trans[:, 0])) if trans is not None else None
    freqs = out.frequencies if given else None
    f_i = int(np.argmin(freqs[:, 0])) if freqs is not None else None
    pay = problem.payload
    u = problem.units.length
    return Loads(
        stiffness_given=problem.stiffness.given if given else None,
        joint_stiffness=list(problem.stiffness.joint_k) if given and problem.stiffness.joint_k else None,
        payload=None
        if pay is None
        else {
            "mass": pay.mass,
            "center_of_mass": list(pay.center_of_mass),
            "gravity": list(pay.gravity),
            **({} if pay.leg_mass is None else {"leg_mass": list(pay.leg_mass)}),
            **({} if pay.leg_bodies is None else {"leg_bodies": _bodies_record(pay.leg_bodies, u)}),
        },
        units={
            "force": "N",
            "length": u,
            "rotation": "rad",
            "stiffness": f"N/{u}",
            "rotational_stiffness": f"N {u}/rad",
            "frequency": "Hz",
        },
        poses=poses,
        legs=legs,
        axes=axes,
        translational_eigenvalues_min=None if trans is None else float(trans[t_i, 0]),
        translational_eigenvalues_pose=None if t_i is None else poses[t_i],
        stiffness_eigenvalues_min=None if full is None else float(full[:, 0].min()),
        first_frequency_hz=None if freqs is None or f_i is None else float(freqs[f_i, 0]),
        first_frequency_pose=None if f_i is None else poses[f_i],
        frequencies_hz=None if freqs is None or f_i is None else [float(v) for v in freqs[f_i]],
        deflection=out.deflection if given else np.full_like(out.deflection, math.nan),
        leg_forces=out.leg_forces,
        wrench=out.wrench,
        translational_eigenvalues=trans,
        first_frequencies_hz=None if freqs is None else freqs[:, 0],
        max_deflection=problem.constraints.max_deflection,
        max_leg_force=problem.constraints.max_leg_force,
        min_frequency=problem.constraints.min_frequency,
    )


def loads_section(problem, result) -> Optional[Dict[str, Loads]]:
    """Per analysed design ("initial", "final"): its :class:`Loads`; None for a problem without
    ``stiffness:`` and ``payload:``."""
    if problem.stiffness is None and problem.payload is None:
        return None
    out = {}
    for tag in ("initial", "final"):
        rec = loads_design(problem, result, tag)
        if rec is not None:
            out[tag] = rec
    return out or None


def load_violations(loads: Optional[Loads]) -> list:
    """``max_deflection``, ``max_leg_force`` and ``min_frequency`` re-checked on one design's numbers."""
    out: list = []
    if loads is None:
        return out
    f_min, firsts = loads.min_frequency, loads.first_frequencies_hz
    if f_min is not None and firsts is not None:
        for k in np.nonzero(firsts < f_min * (1 - LIMIT_RTOL))[0]:
            v, pose = float(firsts[k]), loads.poses[k]
            out.append(
                T.Violation(
                    "min_frequency",
                    pose,
                    "f1",
                    v,
                    f_min,
                    f"pose {pose}: first natural frequency {v:.6g} Hz, below {f_min:.6g} Hz "
                    "(constraints.min_frequency)",
                )
            )
    for limit, values, names, what, unit in (
        (loads.max_deflection, loads.deflection[:, :3], ("dX", "dY", "dZ"), "deflection", loads.units["length"]),
        (
            loads.max_leg_force,
            loads.leg_forces,
            [leg.actuator for leg in loads.legs],
            "static leg force",
            "N",
        ),
    ):
        if limit is None:
            continue
        kind = "max_deflection" if what == "deflection" else "max_leg_force"
        for k, j in zip(*np.nonzero(np.abs(values) > limit * (1 + LIMIT_RTOL))):
            v, pose = float(values[k, j]), loads.poses[k]
            out.append(
                T.Violation(
                    kind,
                    pose,
                    names[j],
                    v,
                    limit,
                    f"pose {pose}: {what} {names[j]} = {v:.6g} {unit}, beyond +-{limit:.6g} (constraints.{kind})",
                )
            )
    return out


def _bodies_record(b, unit: str) -> dict:
    """``payload.leg_bodies`` of result.json (precision/leg_bodies.py): per leg, in the file's
    length unit and kg (length unit)^2."""
    return {
        "model": "cylinder and piston rigid bodies turning about the base joint (precision/leg_bodies.py)",
        "given": b.given,
        "units": {"mass": "kg", "com": unit, "inertia": f"kg {unit}^2"},
        "cylinder": {
            "mass": list(b.cylinder_mass),
            "com_from_base_joint": list(b.cylinder_com),
            "inertia": list(b.cylinder_inertia),
        },
        "piston": {
            "mass": list(b.piston_mass),
            "com_from_platform_joint": list(b.piston_com),
            "inertia": list(b.piston_inertia),
        },
    }
