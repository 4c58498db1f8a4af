"""Every forward-kinematics solution of a planar 3-RPR, by its univariate polynomial: the
assembly modes of ``model: planar_3rpr`` and, with the elbows as base points, of ``model:
planar_3rrr`` (:mod:`.planar_modes`).  NumPy only.

The platform pose (x, y, phi) with leg k joining the base point A_k to the platform point
b_k (platform frame) at the squared length L_k:

    |X + w_k|^2 = L_k,   w_k = R(phi) b_k - A_k,   k = 1, 2, 3.

Legs 2 and 3 minus leg 1 are linear in X = (x, y): ``M(c, s) X = r(c, s)`` with the rows
``2 (w_k - w_1)^T`` and ``r_k = L_k - L_1 - |w_k|^2 + |w_1|^2`` (|w_k|^2 = |b_k|^2 + |A_k|^2 -
2 A_k . R b_k is affine in c = cos phi, s = sin phi).  Cramer's rule, X = adj(M) r / det(M),
in leg 1 gives ``G(c, s) = |adj(M) r|^2 + 2 det(M) (adj(M) r) . w_1 + det(M)^2 (|w_1|^2 - L_1) = 0``,
of degree 5 in (c, s); with the half angle t = tan((phi - phi_0) / 2) (c and s rational in t)
``P(t) = (1 + t^2)^5 G`` is a polynomial of degree at most 10 in t.  Its coefficients come from
16 values on a circle of the complex plane by the discrete Fourier transform (exact for a
polynomial of degree below 16, and well conditioned); its roots by the companion matrix.  Roots
at t = +-i (the circular points, where 1 + t^2 = 0: no angle) are not solutions; every other
root gives (c, s), then X, and is kept when it satisfies the three leg equations.  ``phi_0`` is
drawn from the seed, so that no solution sits at t = infinity (phi = phi_0 + pi) but with
probability zero.

A generic 3-RPR has 6 complex solutions (the classical sextic; the ALIAS manual's example
has 2 real ones).  The count is certified (numerically) when exactly 6 distinct solutions
satisfy the leg equations to :data:`RESIDUAL_TOL` and the remaining roots are the circular
points; otherwise the result says what was found.  Geometry scaled by its largest length
first, so the tolerances are relative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List

import numpy as np

N_SOLUTIONS = 6  # a generic 3-RPR
N_SAMPLES = 16  # DFT points: more than the degree (10) + 1
RESIDUAL_TOL = 1e-8  # |leg equation| / scale^2 of a solution
CIRCULAR_TOL = 1e-6  # |1 + t^2| of a root at a circular point
REAL_TOL = 1e-7  # |Im t| / (1 + |t|) of a real root
DISTINCT_TOL = 1e-7  # two solutions closer than this (scaled) are one


@dataclass
class PlanarFK:
    """The solutions of one 3-RPR forward kinematics (lengths in the caller's unit, phi in rad)."""

    poses_complex: np.ndarray  # (n, 3) complex (x, y, phi)
    poses_real: np.ndarray  # (m, 3) real (x, y, phi), phi in (-pi, pi]
    certified: bool
    message: str

    @property
    def n_complex(self) -> int:
        return len(self.poses_complex)

    @property
    def n_real(self) -> int:
        return len(self.poses_real)


def _rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def _residual_poly(base, plat, sq):
    """G(c, s) of the module docstring, vectorised over complex (c, s)."""

    def g(c, s):
        rb = np.stack(
            [c[:, None] * plat[:, 0] - s[:, None] * plat[:, 1], s[:, None] * plat[:, 0] + c[:, None] * plat[:, 1]], -1
        )
        w = rb - base  # (n, 3, 2)
        ww = np.sum(w * w, axis=-1)  # (n, 3), affine in (c, s) up to rounding
        m = 2 * (w[:, 1:, :] - w[:, :1, :])  # (n, 2, 2)
        r = sq[1:] - sq[0] - ww[:, 1:] + ww[:, :1]  # (n, 2)
        det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
        ax = m[:, 1, 1] * r[:, 0] - m[:, 0, 1] * r[:, 1]  # adj(M) r
        ay = -m[:, 1, 0] * r[:, 0] + m[:, 0, 0] * r[:, 1]
        return ax * ax + ay * ay + 2 * det * (ax * w[:, 0, 0] + ay * w[:, 0, 1]) + det * det * (ww[:, 0] - sq[0])

    return g


def _pose_of(c, s, base, plat, sq):
    """X of (c, s) by Cramer's rule (None where det M vanishes)."""
    rb = np.array([c * plat[:, 0] - s * plat[:, 1], s * plat[:, 0] + c * plat[:, 1]]).T
    w = rb - base
    ww = np.sum(w * w, axis=1)
    m = 2 * (w[1:] - w[:1])
    r = sq[1:] - sq[0] - ww[1:] + ww[:1]
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    if abs(det) < 1e-12:
        return None, np.inf
    x = np.array([m[1, 1] * r[0] - m[0, 1] * r[1], -m[1, 0] * r[0] + m[0, 0] * r[1]]) / det
    legs = np.sum((x + w) ** 2, axis=1) - sq
    return x, float(np.max(np.abs(legs)))  # x complex for a complex root


def _equations(v, base, plat, sq):
    """The three leg equations and c^2 + s^2 - 1 at v = (x, y, c, s), with their Jacobian."""
    x, c, s = v[:2], v[2], v[3]
    d = x + np.array([c * plat[:, 0] - s * plat[:, 1], s * plat[:, 0] + c * plat[:, 1]]).T - base  # X + w_k
    f = np.append(np.sum(d * d, axis=1) - sq, c * c + s * s - 1)
    jac = np.zeros((4, 4), complex)
    jac[:3, :2] = 2 * d
    jac[:3, 2] = 2 * np.sum(d * plat, axis=1)
    jac[:3, 3] = 2 * (d[:, 1] * plat[:, 0] - d[:, 0] * plat[:, 1])
    jac[3, 2:] = 2 * c, 2 * s
    return f, jac


def _polish(v, base, plat, sq, iterations=8):
    """Newton on the four equations from v (the companion matrix leaves the roots 1e-8 off);
    (v, largest |equation|)."""
    for _ in range(iterations):
        f, jac = _equations(v, base, plat, sq)
        if np.max(np.abs(f)) < 1e-15:
            break
        try:
            v = v - np.linalg.solve(jac, f)
        except np.linalg.LinAlgError:
            break
    return v, float(np.max(np.abs(_equations(v, base, plat, sq)[0])))


def solve_planar_fk(base, plat, sq, seed: int = 0) -> PlanarFK:
    """Every pose of the 3-RPR with base points ``base`` (3, 2), platform points ``plat`` (3, 2)
    and squared leg lengths ``sq`` (3,) (module docstring)."""
    base, plat, sq = (np.asarray(v, float) for v in (base, plat, sq))
    scale = max(float(np.max(np.abs(base))), float(np.max(np.abs(plat))), float(np.sqrt(np.max(np.abs(sq)))), 1e-300)
    base, plat, sq = base / scale, plat / scale, sq / scale**2
    phi0 = float(np.random.default_rng([seed, 3]).uniform(-np.pi, np.pi))
    plat0 = plat @ _rot(phi0).T  # R(phi) b = R(psi) R(phi0) b: solve for psi = phi - phi0
    g = _residual_poly(base, plat0, sq)
    delta = np.pi / N_SAMPLES  # keeps the samples off t = +-i
    t = np.exp(1j * (2 * np.pi * np.arange(N_SAMPLES) / N_SAMPLES + delta))
    w = 1 + t * t
    values = w**5 * g((1 - t * t) / w, 2 * t / w)
    coeffs = np.fft.fft(values) / N_SAMPLES * np.exp(-1j * delta * np.arange(N_SAMPLES))  # a_j of t^j
    size = float(np.max(np.abs(coeffs)))
    if np.max(np.abs(coeffs[11:])) > 1e-9 * size:
        return PlanarFK(np.zeros((0, 3), complex), np.zeros((0, 3)), False, "the polynomial has degree above 10")
    a = coeffs[:11].real
    top = max(j for j in range(11) if abs(a[j]) > 1e-12 * size)
    roots = np.roots(a[: top + 1][::-1])
    found: List[np.ndarray] = []
    circular = 0
    for z in roots:
        if abs(1 + z * z) < CIRCULAR_TOL * (1 + abs(z) ** 2):
            circular += 1
            continue
        c, s = (1 - z * z) / (1 + z * z), 2 * z / (1 + z * z)
        x, _ = _pose_of(c, s, base, plat0, sq)
        if x is None:
            continue
        v, res = _polish(np.array([x[0], x[1], c, s], complex), base, plat0, sq)
        if res > RESIDUAL_TOL:
            continue
        psi = -1j * np.log(v[2] + 1j * v[3])
        pose = np.array([v[0], v[1], psi + phi0], complex)
        if not any(np.max(np.abs(pose - f)) < DISTINCT_TOL for f in found):
            found.append(pose)
    poses = np.array(found, complex).reshape(-1, 3)
    real = [p for p, z in zip(poses, poses) if np.max(np.abs(p.imag)) < REAL_TOL * (1 + np.max(np.abs(p.real)))]
    real_poses = np.array([[p[0].real, p[1].real, np.angle(np.exp(1j * p[2].real))] for p in real]).reshape(-1, 3)
    real_poses[:, :2] *= scale
    poses[:, :2] *= scale
    lost = top - circular - len(found)
    certified = len(found) == N_SOLUTIONS and lost == 0
    message = (
        f"{len(found)} complex solutions of the 3-RPR polynomial (degree {top}, {circular} roots at the circular "
        f"points), {len(real_poses)} real"
    )
    if not certified:
        message += f"; not certified: expected {N_SOLUTIONS} solutions" + (
            f", {lost} root(s) did not satisfy the leg equations (a degenerate pose: the elimination's det M "
            "vanishes there, as when base and platform triangles are similar)"
            if lost
            else ""
        )
    return PlanarFK(poses, real_poses, certified, message)
