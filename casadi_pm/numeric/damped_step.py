"""The Levenberg-Marquardt step of a batch of small least-squares problems, computed so
that it exists for every Jacobian.

Why
---
The step ``dx = -(J^T J + lam I)^-1 J^T r`` was solved from the normal equations.  The
closure's rotation rows are the Gibbs vector ``tan(angle / 2) axis`` of a loop product,
so a random start near a half-turn has Jacobian entries ~1e8: ``J^T J`` (~1e17) swamps
a damping of 1e-12, its rounding makes it indefinite and LU raises ``LinAlgError:
Singular matrix`` (issue 20: one pose in 40 around the paper's q ended the analysis with
exit 70).  Through the thin SVD ``J = U S V^T`` the same step is
``dx = -V diag(s / (s^2 + lam)) U^T r``: for ``lam > 0`` each factor is at most
``1 / (2 sqrt(lam))``, so it is finite for any finite ``J``, rank-deficient or not, and
the normal matrix (whose condition is the square of ``J``'s) is never formed.  Singular
values at the rounding level of the largest (below ``max(m, n) eps s_max``, lstsq's rule)
are dropped: they are noise, and a damping smaller than their square would turn them
into steps of size ``1 / s``.
A problem whose ``J`` or ``r`` is not finite gets no step (zero): the caller rejects
it like any step that does not decrease the cost, which raises its damping.
"""

from __future__ import annotations

import numpy as np


def damped_steps(jac, res, lam):
    """LM steps of a batch: ``jac`` (k, m, n), ``res`` (k, m), ``lam`` (k,) > 0.
    Returns (k, n): ``-(J^T J + lam I)^-1 J^T r`` per problem, zero where the data are not finite."""
    jac = np.asarray(jac, float)
    res = np.asarray(res, float)
    k, _, n = jac.shape
    out = np.zeros((k, n))
    finite = np.isfinite(jac).all(axis=(1, 2)) & np.isfinite(res).all(axis=1)
    if not finite.any():
        return out
    u, s, vt = np.linalg.svd(jac[finite], full_matrices=False)
    # singular values at the rounding level of the largest are noise, not directions: with a
    # damping below their square they would give steps of 1 / s (lstsq's rcond rule drops them)
    noise = max(jac.shape[1:]) * np.finfo(float).eps * s[:, :1]
    gain = np.where(s > noise, s / (s * s + np.asarray(lam, float)[finite, None]), 0.0)
    coeff = gain * np.einsum("kmp,km->kp", u, res[finite])
    out[finite] = -np.einsum("kpn,kp->kn", vt, coeff)
    return out
