"""Naming what the measurements cannot identify: the null space of the identification
Jacobian as recognised motions of the frames (hexapod: the platform frame shifted or
rotated with its joints and P, the whole base against the base frame, one offset on every
leg; DH loops: offsets a passive joint absorbs, theta or s traded between matrices about
one z axis), and what is left as a pivoted-QR basis, each vector moving one parameter."""

from __future__ import annotations

from typing import Dict, List, Optional, Tuple

import casadi as ca
import numpy as np
import scipy.linalg

from ...model.geometric_errors import DH_FIELDS
from ...spec.expr import resolve_all
from .model import IdentificationModel, nominal_geometry
from .result import Combination

RECOGNISED = 0.999  # |projection| of a named motion on the null space above which it is named


def _named_motions(im: IdentificationModel) -> List[Tuple[str, np.ndarray]]:
    """Candidate unidentifiable motions of the front end, as deviation vectors at the
    drawing; each is named only where it lies in the measured null space."""
    return _hexapod_motions(im) if im.kind == "hexapod" else _dh_motions(im)


def _dh_field_values(problem) -> Tuple[Dict[str, ca.SX], Dict[Tuple[str, str], ca.SX]]:
    """(joint and actuator symbols, every DH field as SX in them), the design at its initial values."""
    mech = problem.mechanism
    syms = {n: ca.SX.sym(n) for n in mech.joints + mech.actuators}
    env: Dict[str, object] = dict(syms)
    env.update(zip(problem.design_names, problem.design_initial))
    resolve_all(problem.parameters, env)
    fields = {(m, f): ca.SX(getattr(mat, f).build(env)) for m, mat in mech.matrices.items() for f in DH_FIELDS}
    return syms, fields


def _constant(x) -> Optional[float]:
    """The value of an SX that depends on no symbol, else None."""
    x = ca.SX(x)
    return float(ca.evalf(x)) if not ca.symvar(x) else None


def _dh_motions(im: IdentificationModel) -> List[Tuple[str, np.ndarray]]:
    """DH deviations the closure cannot tell from a joint motion:

    * a passive joint j enters its fields linearly (theta = theta_11 + u_2, ...): offsets
      of those fields in the ratio of j's coefficients are the joint taking another value;
    * matrix i with a_i = alpha_i = 0 is Rz(theta_i) Tz(s_i), and every loop goes on with
      the same matrix k, which starts with Rz(theta_k) Tz(s_k): both rotate and slide about
      one z axis, so theta_i + d, theta_k - d (and the same for s) is the same chain (the
      loop product is cyclic, so the last matrix is followed by the first)."""
    problem, names = im.problem, {n: i for i, n in enumerate(im.names)}
    mech = problem.mechanism
    syms, fields = _dh_field_values(problem)
    out = []
    for j in mech.joints:
        v = np.zeros(len(names))
        for (m, f), val in fields.items():
            if not ca.depends_on(val, syms[j]):
                continue
            coef = _constant(ca.jacobian(val, syms[j]))
            if coef is None:  # j enters nonlinearly: no constant motion
                v[:] = 0
                break
            v[names[f"{m}.{f}"]] = coef
        if np.any(v):
            which = sorted({n.rsplit(".", 1)[1] for n, i in names.items() if v[i]})
            out.append((f"{' and '.join(which)} offsets absorbed by the value of passive joint {j}", v))
    succ: Dict[str, set] = {}
    for loop in mech.loops:
        for a, b in zip(loop, loop[1:] + loop[:1]):
            succ.setdefault(a, set()).add(b)
    for m, nxt in succ.items():
        k = next(iter(nxt))
        if len(nxt) != 1 or k == m or any(_constant(fields[(m, f)]) != 0.0 for f in ("a", "alpha")):
            continue
        for f in ("theta", "s"):
            v = np.zeros(len(names))
            v[names[f"{m}.{f}"]], v[names[f"{k}.{f}"]] = 1.0, -1.0
            out.append((f"{f} offsets traded between {m} and {k} about the same z axis (a = alpha = 0 in {m})", v))
    return out


def _hexapod_motions(im: IdentificationModel) -> List[Tuple[str, np.ndarray]]:
    """Motions of the frames every hexapod has, as deviation vectors at the drawing."""
    names = {n: i for i, n in enumerate(im.names)}
    base, plat, point = nominal_geometry(im, np.zeros(len(im.names)))
    acts = im.problem.mechanism.actuators
    out = []
    for a, axis in enumerate("xyz"):
        unit = np.eye(3)[a]
        v = np.zeros(len(names))
        for k in acts:
            v[names[f"platform_joint_{k}.{axis}"]] = 1.0
        v[names[f"platform_point.{axis}"]] = 1.0
        out.append(
            (
                f"a shift of the platform frame along its {axis} axis: every platform joint and the platform point "
                f"P moved together",
                v,
            )
        )
        v = np.zeros(len(names))
        for j, k in enumerate(acts):
            for b, ax2 in enumerate("xyz"):
                v[names[f"platform_joint_{k}.{ax2}"]] = np.cross(unit, plat[j])[b]
        for b, ax2 in enumerate("xyz"):
            v[names[f"platform_point.{ax2}"]] = np.cross(unit, point)[b]
        out.append(
            (
                f"a rotation of the platform frame about its {axis} axis: every platform joint and P rotated together",
                v,
            )
        )
        v = np.zeros(len(names))
        for k in acts:
            v[names[f"base_joint_{k}.{axis}"]] = 1.0
        out.append((f"a shift of the whole base against the base frame along {axis}", v))
        v = np.zeros(len(names))
        for j, k in enumerate(acts):
            for b, ax2 in enumerate("xyz"):
                v[names[f"base_joint_{k}.{ax2}"]] = np.cross(unit, base[j])[b]
        out.append((f"a rotation of the whole base against the base frame about {axis}", v))
    v = np.zeros(len(names))
    for k in acts:
        v[names[f"leg_offset_{k}"]] = 1.0
    out.append(("the same length offset on every leg", v))
    return out


def name_null_space(im: IdentificationModel, null: np.ndarray, cols, scale) -> Tuple[Combination, ...]:
    """The unidentifiable combinations: ``null`` (n, k) orthonormal in the scaled parameters."""
    if null.shape[1] == 0:
        return ()
    names = [im.names[i] for i in cols]
    chosen: List[Tuple[str, np.ndarray]] = []
    span = np.zeros((null.shape[0], 0))
    for text, v in _named_motions(im):
        if np.any(np.abs(np.delete(v, cols)) > 0):  # moves a constant that is not identified: not a direction here
            continue
        vz = v[cols] / scale
        if not np.any(vz):
            continue
        vz = vz / np.linalg.norm(vz)
        if np.linalg.norm(null.T @ vz) < RECOGNISED:
            continue
        # independent of the motions already named (the null space is a space: name a basis)
        rest = vz - span @ (span.T @ vz)
        if np.linalg.norm(rest) < 1e-6:
            continue
        chosen.append((text, vz))
        span = np.column_stack([span, rest / np.linalg.norm(rest)])
    out = [Combination(t, _components(names, v), True) for t, v in chosen]
    # what the named motions leave of the null space: a basis in which each vector moves one
    # parameter of its own (unit there, zero on the other basis parameters, chosen by pivoted
    # QR as the best conditioned), so it reads "this parameter trades against those"
    proj = null - span @ (span.T @ null)
    u, s, _ = np.linalg.svd(proj, full_matrices=False)
    rest = u[:, : int(np.sum(s[: null.shape[1] - len(chosen)] >= 1e-6))]
    if rest.shape[1]:
        piv = scipy.linalg.qr(rest.T, pivoting=True, mode="economic")[2][: rest.shape[1]]
        basis = rest @ np.linalg.inv(rest[piv, :])
        for j, i in enumerate(piv):
            out.append(
                Combination(
                    f"a combination the measurements cannot see (moving {names[i]})",
                    _components(names, basis[:, j]),
                    False,
                )
            )
    return tuple(out)


def _components(names, v) -> Tuple[Tuple[str, float], ...]:
    v = np.asarray(v, float)
    v = v / np.linalg.norm(v)
    order = np.argsort(-np.abs(v), kind="stable")
    if v[order[0]] < 0:
        v = -v
    return tuple((names[i], float(v[i])) for i in order if abs(v[i]) > 1e-12)
