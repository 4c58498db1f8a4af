"""Study (soma) coordinates of a pose and the 6-6 forward kinematics as a polynomial system
in them: quaternion algebra, the conversions ``pose_from_study`` / ``study_from_pose``, the
leg equations and the assembly-mode helper, the system of six leg quadrics, the Study
quadric and a chart along a parameter line (:class:`_StudySystem`), and the comparison of
solutions by pose (projectively invariant).  NumPy only."""

from __future__ import annotations

import numpy as np

N_SOLUTIONS = 40  # generic number of complex solutions of the 6-6 forward kinematics

# ----------------------------------------------------------------------------------------
# quaternion algebra (q = (q0, q1, q2, q3), q0 the scalar part)


def _qleft(p):
    """Matrix of q -> p q, batched over leading axes of ``p`` (..., 4)."""
    p0, p1, p2, p3 = np.moveaxis(p, -1, 0)
    return np.stack(
        [
            np.stack([p0, -p1, -p2, -p3], -1),
            np.stack([p1, p0, -p3, p2], -1),
            np.stack([p2, p3, p0, -p1], -1),
            np.stack([p3, -p2, p1, p0], -1),
        ],
        -2,
    )


def _qright(q):
    """Matrix of p -> p q, batched over leading axes of ``q`` (..., 4)."""
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([q0, -q1, -q2, -q3], -1),
            np.stack([q1, q0, q3, -q2], -1),
            np.stack([q2, -q3, q0, q1], -1),
            np.stack([q3, q2, -q1, q0], -1),
        ],
        -2,
    )


def _pure(v):
    """Pure quaternion (0, v) of vectors (..., 3)."""
    v = np.asarray(v)
    return np.concatenate([np.zeros(v.shape[:-1] + (1,), v.dtype), v], -1)


def _leg_M(b, c):
    """M_k = [p -> p c_k] - [p -> b_k p], (..., 6, 4, 4)."""
    return _qright(_pure(c)) - _qleft(_pure(b))


def _rot_tilde(e):
    """e v e~ as a matrix (= Delta R), batched (..., 4) -> (..., 3, 3)."""
    e0, e1, e2, e3 = np.moveaxis(e, -1, 0)
    return np.stack(
        [
            np.stack([e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)], -1),
            np.stack([2 * (e1 * e2 + e0 * e3), e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3, 2 * (e2 * e3 - e0 * e1)], -1),
            np.stack([2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3], -1),
        ],
        -2,
    )


def pose_from_study(x):
    """(t, R) from Study coordinates ``x = (e, g)`` (..., 8), complex or real; projective
    (any nonzero multiple of ``x`` gives the same pose).  Returns ``t`` (..., 3), ``R``
    (..., 3, 3); entries are inf/nan where ``Delta = e.e = 0`` (no finite pose)."""
    x = np.asarray(x)
    e, g = x[..., :4], x[..., 4:]
    delta = np.sum(e * e, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = _rot_tilde(e) / delta[..., None, None]
        # vec(g e~) = g0 (-e_v) + e0 g_v - g_v x e_v   (e~ = (e0, -e_v))
        ge = -g[..., :1] * e[..., 1:] + e[..., :1] * g[..., 1:] - np.cross(g[..., 1:], e[..., 1:])
        t = 2 * ge / delta[..., None]
    return t, r


def _quat_from_rotation(r):
    """Unit quaternion of real rotation matrices (..., 3, 3) (Shepperd's method)."""
    r = np.asarray(r, float)
    shp = r.shape[:-2]
    r = r.reshape(-1, 3, 3)
    out = np.empty((len(r), 4))
    for i, m in enumerate(r):
        tr = np.trace(m)
        k = np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]])
        if k == 0:
            s = 2 * np.sqrt(max(1 + tr, 0.0))
            q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
        elif k == 1:
            s = 2 * np.sqrt(max(1 + m[0, 0] - m[1, 1] - m[2, 2], 0.0))
            q = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
        elif k == 2:
            s = 2 * np.sqrt(max(1 - m[0, 0] + m[1, 1] - m[2, 2], 0.0))
            q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
        else:
            s = 2 * np.sqrt(max(1 - m[0, 0] - m[1, 1] + m[2, 2], 0.0))
            q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
        out[i] = q
    return out.reshape(shp + (4,))


def study_from_pose(t, r):
    """Study coordinates ``(e, g)`` (..., 8) of real poses, ``e`` a unit quaternion and
    ``g = t e / 2`` (quaternion product with the pure quaternion ``t``)."""
    e = _quat_from_rotation(r)
    t = np.asarray(t, float)
    g = 0.5 * np.einsum("...ij,...j->...i", _qleft(_pure(t)), e)
    return np.concatenate([e, g], -1)


# ----------------------------------------------------------------------------------------
# leg equations, Jacobian, assembly-mode helper


def leg_residuals(base, platform, lengths, t, r):
    """``|t + R c_k - b_k| - L_k`` (..., 6) for poses ``t`` (..., 3), ``R`` (..., 3, 3)."""
    d = np.asarray(t)[..., None, :] + np.einsum("...ij,kj->...ki", r, np.asarray(platform)) - np.asarray(base)
    return np.sqrt(np.sum(d * d, -1)) - np.asarray(lengths)


def _twist_jacobian(base, platform, t, r):
    """dq/dx, rows ``[u_k, (R c_k) x u_k]`` (..., 6, 6), ``u_k`` the unit leg vectors."""
    rc = np.einsum("...ij,kj->...ki", r, np.asarray(platform, float))
    d = np.asarray(t, float)[..., None, :] + rc - np.asarray(base, float)
    u = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.concatenate([u, np.cross(rc, u)], -1)


def platform_determinant_sign(base, platform, t, r):
    """Assembly-mode data of one real pose: ``(sign, cond)`` with ``sign`` the sign of
    ``det(dq/dx)`` (+1, -1, or 0 when singular to working precision) and ``cond`` its
    2-norm condition number; ``dq/dx`` has rows ``[u_k^T, ((R c_k) x u_k)^T]``
    (``u_k`` the unit vector of leg k from base to platform, ``x`` the twist (velocity
    of the platform origin, angular velocity) in the fixed frame).  The sign does not
    depend on the choice of platform reference point; ``cond`` depends on the length
    unit (angular columns scale with it)."""
    j = _twist_jacobian(base, platform, t, r)
    s = np.linalg.svd(j, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    det = np.linalg.det(j)
    sign = 0 if (not np.isfinite(cond) or cond > 1e14) else int(np.sign(det))
    return sign, cond


# ----------------------------------------------------------------------------------------
# the Study system along a parameter line


def _crandn(rng, *shape):
    return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)


class _StudySystem:
    """Leg quadrics, Study quadric and chart for ``p(tau) = pa + tau (pb - pa)``.

    ``evaluate(X, tau)`` for a batch ``X`` (P, 8) and ``tau`` (P,) returns ``F`` (P, 8),
    ``J = dF/dx`` (P, 8, 8) and ``dF/dtau`` (P, 8).  Each quadric is ``x^T Q(tau) x``
    with ``Q(tau) = Q0 + tau Q1 + tau^2 Q2`` (symmetric), so ``J = 2 Q x``."""

    def __init__(self, pa, pb, chart):
        ba, ca, la = (np.asarray(v, complex) for v in pa)
        bb, cb, lb = (np.asarray(v, complex) for v in pb)
        m0 = _leg_M(ba, ca)  # (6, 4, 4)
        m1 = _leg_M(bb - ba, cb - ca)
        eye = np.eye(4)
        q = np.zeros((3, 7, 8, 8), complex)
        mt0, mt1 = np.swapaxes(m0, -1, -2), np.swapaxes(m1, -1, -2)
        q[0, :6, :4, :4] = mt0 @ m0 - la[:, None, None] * eye
        q[0, :6, :4, 4:] = 2 * mt0
        q[0, :6, 4:, :4] = 2 * m0
        q[0, :6, 4:, 4:] = 4 * eye
        q[1, :6, :4, :4] = mt0 @ m1 + mt1 @ m0 - (lb - la)[:, None, None] * eye
        q[1, :6, :4, 4:] = 2 * mt1
        q[1, :6, 4:, :4] = 2 * m1
        q[2, :6, :4, :4] = mt1 @ m1
        q[0, 6, :4, 4:] = 0.5 * eye  # Study quadric e.g
        q[0, 6, 4:, :4] = 0.5 * eye
        self.q = q
        self.w = q.reshape(3 * 7 * 8, 8).T.copy()  # X @ w -> all Q_m x at once
        self.chart = np.asarray(chart, complex)
        self.linear_tau = not np.any(q[2])

    def evaluate(self, x, tau, need_f=True):
        p = len(x)
        y = (x @ self.w).reshape(p, 3, 7, 8)
        tt = tau[:, None, None]
        y1 = y[:, 1]
        y2t = tt * y[:, 2]
        jac = np.empty((p, 8, 8), complex)
        qx = jac[:, :7]
        np.add(y[:, 0], tt * (y1 + y2t), out=qx)
        xc = x[:, None, :]
        f = None
        if need_f:
            f = np.empty((p, 8), complex)
            f[:, :7] = (qx * xc).sum(-1)
            f[:, 7] = x @ self.chart - 1
        ft = np.zeros((p, 8), complex)
        ft[:, :7] = ((y1 + 2 * y2t) * xc).sum(-1)
        qx *= 2
        jac[:, 7] = self.chart
        return f, jac, ft

    def residual(self, x, tau):
        """Residuals scaled by |x|^2 (the quadrics) and |x| (the chart)."""
        f, _, _ = self.evaluate(x, tau)
        nx = np.linalg.norm(x, axis=-1)
        return np.abs(f[:, :7]).max(-1) / nx**2


def _pose_keys(x):
    """Projectively invariant comparison keys: (t, R) flattened (..., 12)."""
    t, r = pose_from_study(x)
    return np.concatenate([t, r.reshape(r.shape[:-2] + (9,))], -1)


def _unique_rows(keys, tol=1e-6):
    """Indices of the first occurrence of each distinct row of ``keys`` (relative
    distance ``tol``) and, for every row, the index of the distinct row it matches."""
    k = np.asarray(keys)
    if len(k) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    d = np.linalg.norm(k[:, None, :] - k[None, :, :], axis=-1)
    scale = 1 + np.maximum(np.linalg.norm(k, axis=-1)[:, None], np.linalg.norm(k, axis=-1)[None, :])
    same = d <= tol * scale
    rep = np.argmax(same, axis=1)  # first row each row matches (itself at the latest)
    return np.unique(rep), rep


def _merge(known, new, tol=1e-6):
    """Rows of ``known`` followed by the rows of ``new`` not already present (compared by
    pose), as a list; rows without a finite pose are dropped."""
    rows = [np.asarray(r) for r in known] + [np.asarray(r) for r in new]
    if not rows:
        return []
    x = np.array(rows)
    k = _pose_keys(x)
    fine = np.all(np.isfinite(k), -1)
    x, k = x[fine], k[fine]
    first, _ = _unique_rows(k, tol)
    return list(x[np.sort(first)])
