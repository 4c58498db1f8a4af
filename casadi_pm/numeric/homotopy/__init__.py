"""Every solution of the forward kinematics of a general 6-6 Gough-Stewart platform, by a
parameter homotopy in Study (soma) coordinates.

Problem
-------
Leg ``k`` joins base point ``b_k`` (fixed frame) and platform point ``c_k`` (platform
frame) with length ``L_k``::

    |t + R c_k - b_k| = L_k,    k = 1..6,

unknown the pose ``(t, R)``.  A generic 6-6 platform has 40 complex solutions
(Raghavan 1993; Husty 1996); Dietmaier (1998) found a case with 40 real ones.

Formulation (why Study coordinates)
-----------------------------------
A pose is the dual quaternion ``e + eps g`` with ``x = (e, g)`` in ``P^7``: ``e`` the
(unnormalised) rotation quaternion, ``g = t e / 2``.  Then, with ``Delta = e.e``
(bilinear sum of squares, also for complex ``e``), ``R = R~(e) / Delta`` and
``t = 2 vec(g e~) / Delta``, and

    t + R c - b = (2 g + e c - b e) e~ / Delta,

so multiplying a leg equation by ``Delta`` (the norm is multiplicative) gives a quadric
in ``x``:

    N(2 g + M_k e) - L_k^2 N(e) = 0,     M_k = [right mult. by c_k] - [left mult. by b_k],

i.e. ``4 g.g + 4 g.M_k e + e.(M_k^T M_k - L_k^2 I) e = 0``.  The system solved is these
six quadrics, the Study quadric ``e.g = 0`` and one random complex chart ``h.x = 1``:
8 equations in 8 unknowns, coefficients polynomial in the parameters
``p = (b, c, L^2)``.  Its Bezout number is 128; for generic parameters **40 solutions
are finite, isolated and nonsingular** (Husty 1996; Wampler 1996, "soma coordinates")
and the other 88 Bezout paths end on the exceptional component ``{e = 0, g.g = 0}``
(no pose).  Checked numerically: ``scripts/make_start_system.py`` runs the 128-path
total-degree homotopy on the start system and gets exactly 40 nonsingular endpoints
with ``Delta != 0`` (88 paths go to ``e = 0``), the same 40 that monodromy finds; the
tests repeat monodromy loops (no new solution) and solve 20 random real platforms (40
each).  The Study form was chosen over ``(t, R)`` with orthogonality constraints
because it is square, every equation is a quadric, the generic root count is known (40)
with no spurious finite roots to filter, and a real solution is a complex multiple of a
real ``x``.  Working in a random projective chart of ``P^7`` keeps every path bounded:
a solution that leaves to infinity in pose space arrives at ``Delta = 0`` (on ``e = 0``,
or at ``e.e = 0`` with ``e != 0``, as the 24 missing solutions of the octahedral 3-3
do), which is read from the endpoint's projective coordinates after an endgame.

Homotopy
--------
The start system (``casadi_pm/data/stewart_start_system.npz``, made once by
``scripts/make_start_system.py``) is a random complex platform ``p0`` with its 40
solutions, found by monodromy and cross-checked by the total-degree homotopy.  For a
target ``p1`` (real input centred and scaled to unit size) the parameters move on the
straight line ``p(tau) = p0 + tau (p1 - p0)`` with the gamma trick
``tau(s) = s / (s + gamma (1 - s))``, ``s`` real in ``[0, 1]`` and ``gamma`` a random
unit complex number (an arc from 0 to 1 in the complex tau-plane that misses the
finitely many bad parameters with probability one).  All 40 paths are tracked at once
in NumPy (batched 8x8 complex solves), each with its own adaptive step: RK4 predictor
on the Davidenko equation ``dx/ds = -F_x^-1 F_tau tau'(s)`` (the first stage reuses the
tangent from the corrector's last Jacobian), Newton corrector (at most 3 iterations;
the size of the first correction is the local error that sets the next step and
rejects steps that could jump paths).  From ``1 - s = 0.01`` a path is tracked
straight on to ``tau = 1`` with a small budget; a path that does not end at a
well-conditioned solution, or ends at a point another path also reached (a jump), is
restarted there by the Cauchy endgame: loops around ``tau = 1`` on circles shrinking by
5x (8 samples a loop, cycle number up to 4) until two successive loop averages agree to
1e-7.  A singular-looking endpoint can be a cluster of close nonsingular solutions (a
real pose near a singularity next to its twin): Newton at ``tau = 1`` from the loop
samples recovers those.  If the run is not certified, its failed or duplicated paths
are re-tracked on the same gamma with a tighter step control, then fresh gammas are
tried (not for degenerate geometry, more than 10 problem paths).  Over 300 random and
100 hexapod-like real platforms every run was certified with 40 solutions and the
known pose among the real ones; 40 platforms' real solutions were matched by an
independent multistart (none missed).

Classification of the 40 paths: ``finite`` (nonsingular: ``cond J < 1e10`` and
Newton's last correction at the noise level of that condition, and a finite pose,
``|Delta| / |e|^2 > 1e-6``), ``infinity`` (the endpoint has ``Delta = 0`` or ``e = 0``:
no finite pose), ``singular`` (finite pose but singular endpoint: cycle number > 1 or
a positive-dimensional solution set, e.g. two identical legs or a self-motion) and
``failed``.

API
---
``solve_distance_fk(base, platform, lengths, *, seed=None, ...) -> HomotopyResult``:
``base`` (6, 3) base points ``b_k`` in the fixed frame, ``platform`` (6, 3) platform
points ``c_k`` in the platform frame, ``lengths`` (6,) leg lengths ``L_k``.  The result
holds the finite complex solutions (``study`` (n, 8), ``t_complex`` (n, 3),
``R_complex`` (n, 3, 3)), the real ones as poses (``t_real`` (m, 3), ``R_real``
(m, 3, 3)) refined by real Newton on the original leg equations (``residual_real`` (m,),
max ``| |t + R c_k - b_k| - L_k |`` in the input's length unit), their assembly-mode
data (``det_sign``, ``condition``: see :func:`platform_determinant_sign`), the counts
``n_complex``, ``n_real``, ``n_infinity``, ``n_singular``, ``n_failed``, the status of
each path and ``certified``: True only when every one of the 40 paths of one run ended
finite nonsingular or at infinity, the finite endpoints are distinct and their number
plus the number at infinity is 40 (or 40 distinct finite nonsingular solutions were
found, which is the most any parameter value has), and the finite set is closed under
complex conjugation: the counts are then right with probability one.
``platform_determinant_sign(base, platform, t, R) -> (sign, cond)`` gives the sign of
``det(dq/dx)`` and its condition number for assembly-mode classification (also in the
result for every real solution).

Measured on the development machine (2 cores, shared with other jobs): the 40 paths of
a random 6-6 in 0.11-0.14 s (median CPU time over 30-300 platforms; about 3% need a
retry, worst case seen 1.2 s); special geometry with endgames 0.1-0.7 s.

Only NumPy and the standard library are used.

Modules, one concept each (the names of the API stay importable from this package):
:mod:`.study` (Study coordinates, the leg equations and the polynomial system),
:mod:`.tracker` (the vectorised tracker, the parameter homotopy, the endgame),
:mod:`.start_system` (the shipped start system and its offline generation, run by
``scripts/make_start_system.py``), :mod:`.solve` (:func:`solve_distance_fk`).
"""

from __future__ import annotations

from .solve import HomotopyResult, solve_distance_fk
from .start_system import (
    DEFAULT_SEED,
    DEFAULT_START_SYSTEM,
    StartSystem,
    generate_start_system,
    load_start_system,
    monodromy_loop,
    total_degree_solve,
)
from .study import N_SOLUTIONS, leg_residuals, platform_determinant_sign, pose_from_study, study_from_pose
from .tracker import TrackerOptions, track_parameter_homotopy

__all__ = [
    "N_SOLUTIONS",
    "DEFAULT_START_SYSTEM",
    "HomotopyResult",
    "StartSystem",
    "TrackerOptions",
    "solve_distance_fk",
    "platform_determinant_sign",
    "leg_residuals",
    "pose_from_study",
    "study_from_pose",
    "load_start_system",
    "generate_start_system",
    "DEFAULT_SEED",
    "monodromy_loop",
    "total_degree_solve",
    "track_parameter_homotopy",
]
