"""The planar families' forward kinematics as a 3-RPR (:mod:`.planar_fk`): the base points,
platform points and squared leg lengths of ``model: planar_3rpr`` and ``model: planar_3rrr``
at one design and actuator vector, read from the DH matrices their templates write.

- ``planar_3rpr`` (spec/planar_3rpr.py): A_k and b_k as written, the leg lengths the
  actuators rho_k (squared: the prismatic joint's sign does not matter).
- ``planar_3rrr`` (spec/planar_3rrr.py): with its crank angles q_k fixed, the elbows
  C_k = A_k + proximal (cos q_k, sin q_k) are known points of the base, so its forward
  kinematics is a 3-RPR's with the elbows as base points and every leg of length ``distal``.

Leg 1 runs base to platform, legs 2 and 3 platform to base (walked back by
:func:`casadi_pm.spec.dh_template.reverse_chain` for the 3-RRR: each DH field negated and the
``a`` shifted one matrix), so the coordinates are read from these matrices' ``a`` fields:

===============  ==========================  ==========================
family           leg 1                       leg k = 2, 3
===============  ==========================  ==========================
planar_3rpr      A = (M_1_ax, M_1_ay)        A = (-M_k_A, -M_k_ay)
                 b = (-M_1_P, -M_1_B)        b = (M_k_bx, M_k_by)
planar_3rrr      A = (R1_ax, R1_ay)          A = (-Wk_ay, -Wk_A)
                 b = (-R1_P, -R1_B)          b = (Wk_x, Wk_P)
                 proximal R1_A, distal R1_E
===============  ==========================  ==========================

The tests (tests/oracles/test_planar_modes.py) check these against the families' NumPy
oracles, so a change of a template's matrices fails there, not silently here.
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from ..spec.expr import resolve_all

FAMILIES = ("planar_3rpr", "planar_3rrr")


def _reader(problem, p):
    """``a(name)``: the ``a`` field of DH matrix ``name`` at design ``p`` (a number)."""
    env: dict = dict(zip(problem.design_names, (float(v) for v in np.asarray(p, float).ravel())))
    resolve_all(problem.parameters, env)
    matrices = problem.mechanism.matrices

    def a(name):
        return float(matrices[name].a.value(env))

    return a


def geometry(problem, q, p) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(base points (3, 2), platform points (3, 2), squared lengths (3,)) of the 3-RPR whose
    forward kinematics is the problem's at actuators ``q`` and design ``p``; None for other
    models."""
    family = getattr(problem, "family", "")
    if family not in FAMILIES:
        return None
    a = _reader(problem, p)
    q = np.asarray(q, float).ravel()
    if family == "planar_3rpr":
        base = [(a("M_1_ax"), a("M_1_ay"))] + [(-a(f"M_{k}_A"), -a(f"M_{k}_ay")) for k in (2, 3)]
        points = [(-a("M_1_P"), -a("M_1_B"))] + [(a(f"M_{k}_bx"), a(f"M_{k}_by")) for k in (2, 3)]
        return np.array(base), np.array(points), q**2
    anchors = np.array([(a("R1_ax"), a("R1_ay"))] + [(-a(f"W{k}_ay"), -a(f"W{k}_A")) for k in (2, 3)])
    plat = np.array([(-a("R1_P"), -a("R1_B"))] + [(a(f"W{k}_x"), a(f"W{k}_P")) for k in (2, 3)])
    elbows = anchors + a("R1_A") * np.column_stack([np.cos(q), np.sin(q)])
    return elbows, plat, np.full(3, a("R1_E") ** 2)
