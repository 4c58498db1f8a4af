"""A named working mode kept over the poses: each listed joint's sin keeps its sign.

A 3-RRR's working mode (``planar_3rrr.elbows``, spec/planar_3rrr.py) is each leg's elbow
sign, the sign of crank x distal link = sin e_k of its elbow joint e_k.  Assembly modes of
the same platform centre can differ there only, so a starting point cannot name them; the
designer names them instead.  :func:`candidates` keeps the modes of the first pose that have
the signs; :func:`check` refuses a configuration (a later pose's, reached by continuation, or
the optimiser's) whose signs changed: a mode change is an assembly error naming the pose and
the signs, never a silent switch.  A sign is taken as changed also where |sin e_k| is below
:data:`SIGN_TOL` (the leg is stretched or folded: a serial singularity, where the sign is not
defined).
"""

from __future__ import annotations

import numpy as np

from ..errors import AssemblyError

SIGN_TOL = 1e-9


def _indices(problem, model) -> list:
    names = list(model.unknown_names)
    return [(names.index(j), int(s)) for j, s in problem.working_mode]


def signs(problem, model, theta) -> list:
    """The sign of sin(joint) of each working-mode joint at ``theta`` (0 within SIGN_TOL)."""
    theta = np.asarray(theta, float)
    sines = [float(np.sin(theta[i])) for i, _ in _indices(problem, model)]
    return [int(np.sign(v)) if abs(v) > SIGN_TOL else 0 for v in sines]


def text(values) -> str:
    """``(+, -, 0)``."""
    return "(" + ", ".join({1: "+", -1: "-"}.get(v, "0") for v in values) + ")"


def requested(problem) -> list:
    return [int(s) for _, s in problem.working_mode]


def candidates(problem, model, modes) -> list:
    """Indices of ``modes`` in the named working mode (all of them if none is named)."""
    if not problem.working_mode:
        return list(range(len(modes)))
    want = requested(problem)
    return [i for i, m in enumerate(modes) if signs(problem, model, m.theta) == want]


def refuse_none(problem, model, modes, q) -> None:
    """AssemblyError when no mode of the first pose is in the named working mode."""
    found = sorted({text(signs(problem, model, m.theta)) for m in modes})
    raise AssemblyError(
        f"pose 1: no assembly mode at q = {np.asarray(q, float).tolist()} has the elbow signs "
        f"{text(requested(problem))} (planar_3rrr.elbows); the {len(modes)} mode(s) found have "
        f"{', '.join(found)}: change the elbows, or the crank angles of pose 1"
    )


def check_rus(problem, kin, conf, p, pose: int, how: str) -> None:
    """AssemblyError when a 6-RUS configuration at a platform pose left the home
    configuration's branch (model/rus_ik.py: elbow sign +1 on every leg)."""
    if problem.family != "rus_hexapod":
        return
    from ..model.rus_ik import HOME_ELBOW, RUSGeometry, elbow_signs

    plat = kin.pose(conf.theta, conf.q, p)[4]
    got = [int(v) for v in elbow_signs(RUSGeometry(problem, p), conf.q, plat)]
    if got != [HOME_ELBOW] * len(got):
        raise AssemblyError(
            f"pose {pose}: the working mode changed: the 6-RUS elbow signs are {text(got)} ({how}) where the home "
            f"configuration's are {text([HOME_ELBOW] * len(got))} (a crank folded under its rod)"
        )


def check(problem, model, conf, pose: int, how: str) -> None:
    """AssemblyError when ``conf`` (pose ``pose``, 1-based, reached by ``how``) left the named working mode."""
    if not problem.working_mode:
        return
    got = signs(problem, model, conf.theta)
    if got != requested(problem):
        raise AssemblyError(
            f"pose {pose}: the working mode changed: the elbow signs are {text(got)} where "
            f"planar_3rrr.elbows asks {text(requested(problem))} ({how}); the design cannot hold its working "
            f"mode over the poses (a leg passes its stretched or folded configuration between them)"
        )
