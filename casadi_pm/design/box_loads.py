"""The load constraints over a workspace box (``max_leg_force``, ``max_deflection``,
``min_frequency`` with ``workspace.box``): their slacks at any poses of the box, for the box
search of design/box_exchange.py.

At a pose x of the box the closed-form maps (design/pose_map.py) give the actuator values q,
A = dq/dx and the joint centres; the platform Jacobian is J = A^-1, and the load model of
precision/stiffness.py (the same as the grid's: payload, leg masses, joint and leg stiffness)
turns them into static leg forces, deflections and the first natural frequency.  The slacks
are those of design/exchange.py's ``load_margins``, per component (leg, axis) so that a local
search can follow one:

    max_leg_force   1 - |f_i| / F_max         per leg
    max_deflection  1 - |dx_j| / d_max        per axis X, Y, Z
    min_frequency   1 - f_min / f_1           one

A pose where A is numerically singular (condition number above :data:`SINGULAR_COND`) has
no finite forces: its slacks are -inf (violated), and the exchange adds it like any violating
pose (the DH-chain analysis then says the singularity, design/box_exchange.py).

What this is not: a bound.  The interval certificate (casadi_pm/certify) does not evaluate the
load case, so these limits hold at the exchange's pose set (NLP rows) and are checked at the
box search's samples and local minima of their slacks; result.json and report.md say so
(``workspace_box.checked_at_found_poses_only``).
"""

from __future__ import annotations

import numpy as np

from ..precision.stiffness import load_model

LOAD_KINDS = ("max_leg_force", "max_deflection", "min_frequency")
SINGULAR_COND = 1e12  # cond(A) beyond this: no finite load slack at the pose


def load_kinds(problem) -> list:
    """The load constraints of ``problem`` (the box search's kinds beside the geometric ones)."""
    c = problem.constraints
    return [k for k in LOAD_KINDS if getattr(c, k) is not None]


def load_components(problem, q, a, rot, euls, base, plat, points) -> dict:
    """{kind: (K, components)} relative slacks at K poses (module docstring): ``q`` (K, m),
    ``a`` = dq/dx (K, m, 6), ``rot`` (K, 3, 3), ``euls`` (K, 3), joint centres ``base``, ``plat``
    (K, m, 3), ``points`` (K, 3)."""
    kinds = load_kinds(problem)
    if not kinds:
        return {}
    a = np.asarray(a, float)
    kk = len(a)
    bad = ~(np.linalg.cond(a) < SINGULAR_COND)
    a = np.where(bad[:, None, None], np.eye(a.shape[1])[None], a)
    jacs = np.linalg.inv(a)
    loads = load_model(problem).batch(jacs, q, rot, euls, plats=plat, points=points, bases=base)
    c = problem.constraints
    out = {}
    if c.max_leg_force is not None:
        out["max_leg_force"] = 1.0 - np.abs(loads.leg_forces) / c.max_leg_force
    if c.max_deflection is not None:
        out["max_deflection"] = 1.0 - np.abs(loads.deflection[:, :3]) / c.max_deflection
    if c.min_frequency is not None:
        first = loads.frequencies[:, :1] if loads.frequencies is not None else np.full((kk, 1), np.nan)
        out["min_frequency"] = 1.0 - c.min_frequency / first
    for kind in out:
        out[kind][bad] = -np.inf
    return out
