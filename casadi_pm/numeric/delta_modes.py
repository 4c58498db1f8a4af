"""The Delta's crossed parallelograms: assembly modes the DH loops admit but a Delta robot
cannot be in.

The ``delta`` template (spec/delta.py) declares the independent rows of its arm loops for
closed parallelograms: there the platform only translates.  A four-bar loop of two equal
pairs of opposite sides also closes crossed (an antiparallelogram): its lower bar is then
not parallel to its upper bar, the platform turns, and the multi-start finds such modes
with every declared equation solved.  Tracked from one pose to the next, such a mode fails
later with a loop-products message (the undeclared rotation rows do not hold off it): the
first pose's selection keeps to the modes with the platform level
(:func:`level_modes`) and, if there is none, says so at once.

A level mode can still have the platform above the motors (the arms folded up): a Delta
robot hangs below its base.  Without ``assembly.platform_point`` the first pose's mode is
chosen among the hanging ones (:func:`hanging_modes`), where there is one; a new user's
pick-and-place Delta was otherwise optimised with the platform 239 mm above the base."""

from __future__ import annotations

import numpy as np

from ..errors import AssemblyError

LEVEL_TOL = 1e-6  # |R - I| (max entry) of a platform moved by closed parallelograms only


def level_modes(kin, modes, p, q) -> list:
    """Indices of the modes whose platform is level (rotation I): the parallelograms closed
    as parallelograms.  None of them: AssemblyError naming the largest turn found."""
    rotations = [np.asarray(kin.pose(c.theta, c.q, p)[1], float) for c in modes]
    level = [i for i, r in enumerate(rotations) if np.max(np.abs(r - np.eye(3))) < LEVEL_TOL]
    if not level:
        angle = max(float(np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1.0, 1.0)))) for r in rotations)
        raise AssemblyError(
            f"delta: every assembly mode found at q = {np.round(q, 6).tolist()} (pose 1) has its parallelograms "
            f"crossed (the platform turned, up to {angle:.3g} deg; a Delta's platform only translates): "
            "check the dimensions and the crank angles, or raise assembly.starts"
        )
    return level


def hanging_modes(kin, modes, p, candidates) -> list:
    """The ``candidates`` whose platform is below the base (z < 0 in the base frame), or all
    of them if none is."""
    below = [i for i in candidates if float(np.asarray(kin.pose(modes[i].theta, modes[i].q, p)[0], float)[2]) < 0.0]
    return below or list(candidates)
