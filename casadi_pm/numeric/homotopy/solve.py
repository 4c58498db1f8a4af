"""The solver: :func:`solve_distance_fk` tracks the 40 paths from the start system to one
real 6-6 platform, retries what is not certified (the same gamma with a tighter step, then
fresh gammas), refines the real solutions by real Newton on the leg equations, and returns
a :class:`HomotopyResult` with the counts, the assembly-mode data and whether the run is
certified.  NumPy only."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .start_system import StartSystem, load_start_system
from .study import (
    N_SOLUTIONS,
    _merge,
    _pose_keys,
    _pure,
    _qleft,
    _twist_jacobian,
    _unique_rows,
    leg_residuals,
    platform_determinant_sign,
    pose_from_study,
)
from .tracker import FAILED, FINITE, INFINITY, SINGULAR, STRICT, TrackerOptions, _random_gamma, track_parameter_homotopy

# ----------------------------------------------------------------------------------------
# the solver


@dataclass
class HomotopyResult:
    """All solutions of one forward-kinematics problem (see the module docstring).

    Arrays of finite complex solutions: ``study`` (n, 8) Study coordinates scaled so
    that ``e.e = 1`` (in the input's units: ``g = t e / 2``), ``t_complex`` (n, 3),
    ``R_complex`` (n, 3, 3) (complex orthogonal, det 1).  Real solutions (a subset):
    ``t_real`` (m, 3), ``R_real`` (m, 3, 3) refined by real Newton, ``residual_real``
    (m,) max leg-length error, ``det_sign`` (m,) and ``condition`` (m,) of dq/dx, and
    ``real_index`` (m,) their rows in the complex arrays.  Counts ``n_complex`` (finite
    nonsingular, real ones included), ``n_real``, ``n_infinity``, ``n_singular``,
    ``n_failed`` (these four add up to 40 with ``n_complex``); ``status`` (40,) the class
    of each path in the best complete run (``finite``, ``infinity``, ``singular``,
    ``failed``; re-tracked paths as re-tracked); ``certified`` and ``message`` (why not
    certified, or how many solutions are at infinity); ``singular_t``/``singular_R`` the
    (complex) poses of singular endpoints; ``attempts`` runs made, ``seconds`` wall time,
    ``gamma`` of the best run."""

    study: np.ndarray
    t_complex: np.ndarray
    R_complex: np.ndarray
    t_real: np.ndarray
    R_real: np.ndarray
    residual_real: np.ndarray
    det_sign: np.ndarray
    condition: np.ndarray
    real_index: np.ndarray
    n_complex: int
    n_real: int
    n_infinity: int
    n_singular: int
    n_failed: int
    status: np.ndarray
    certified: bool
    message: str
    singular_t: Optional[np.ndarray] = None
    singular_R: Optional[np.ndarray] = None
    attempts: int = 1
    seconds: float = 0.0
    gamma: complex = 0j

    @property
    def poses(self):
        """The real solutions as a list of ``(t, R)``."""
        return [(t, r) for t, r in zip(self.t_real, self.R_real)]

    def summary(self):
        return (
            f"{self.n_complex} finite complex ({self.n_real} real), {self.n_infinity} at infinity, "
            f"{self.n_singular} singular, {self.n_failed} failed; certified={self.certified}"
            + (f" ({self.message})" if self.message else "")
        )


def _rodrigues(w):
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    k = np.zeros(w.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    k = k - np.swapaxes(k, -1, -2)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(th > 1e-8, np.sin(th) / np.where(th > 0, th, 1), 1 - th**2 / 6)
        b = np.where(th > 1e-8, (1 - np.cos(th)) / np.where(th > 0, th**2, 1), 0.5 - th**2 / 24)
    return np.eye(3) + a * k + b * (k @ k)


def _real_newton(base, platform, lengths, t, r, iterations=12):
    """Batched real Newton on ``|t + R c_k - b_k| = L_k`` from poses (m, 3), (m, 3, 3)."""
    t = np.array(t, float)
    r = np.array(r, float)
    # re-orthonormalise the starting rotations
    u, _, vt = np.linalg.svd(r)
    r = u @ vt
    for _ in range(iterations):
        res = leg_residuals(base, platform, lengths, t, r)
        if np.all(np.abs(res) < 1e-14 * (1 + np.abs(lengths))):
            break
        j = _twist_jacobian(base, platform, t, r)
        try:
            dx = np.linalg.solve(j, -res[..., None])[..., 0]
        except np.linalg.LinAlgError:
            dx = np.stack([np.linalg.lstsq(jj, -rr, rcond=None)[0] for jj, rr in zip(j, res)])
        dx = np.where(np.isfinite(dx), dx, 0.0)
        t = t + dx[:, :3]
        r = _rodrigues(dx[:, 3:]) @ r
    res = leg_residuals(base, platform, lengths, t, r)
    return t, r, np.abs(res).max(-1)


def _check_inputs(base, platform, lengths):
    base = np.asarray(base, float)
    platform = np.asarray(platform, float)
    lengths = np.asarray(lengths, float)
    if base.shape != (6, 3) or platform.shape != (6, 3) or lengths.shape != (6,):
        raise ValueError(
            f"expected base (6, 3), platform (6, 3), lengths (6,); got {base.shape}, {platform.shape}, {lengths.shape}"
        )
    if not (np.all(np.isfinite(base)) and np.all(np.isfinite(platform)) and np.all(np.isfinite(lengths))):
        raise ValueError("base, platform and lengths must be finite")
    if np.any(lengths < 0):
        raise ValueError("leg lengths must be non-negative")
    return base, platform, lengths


def solve_distance_fk(
    base,
    platform,
    lengths,
    *,
    seed=None,
    gamma=None,
    start=None,
    retries=2,
    real_tol=1e-7,
    options=None,
    time_budget=5.0,
):
    """All assembly modes of a 6-6 platform: see :class:`HomotopyResult`.

    ``base`` (6, 3) base points ``b_k``, ``platform`` (6, 3) platform points ``c_k`` (in
    the platform frame), ``lengths`` (6,) leg lengths ``L_k``: solves
    ``|t + R c_k - b_k| = L_k``.  ``seed`` seeds the random gamma (``gamma`` fixes the
    first one); ``start`` a :class:`StartSystem` or a path (default the shipped one);
    ``retries``: a run that is not certified first re-tracks its failed or duplicated
    paths on the same gamma with a tighter step control; if still not certified, up to
    ``retries`` further runs with fresh gammas follow (not when more than
    ``options.retry_max_paths`` paths had problems: degenerate geometry); ``real_tol``
    the largest relative imaginary part of a pose called real (before the real
    refinement); ``options`` a
    :class:`TrackerOptions`; ``time_budget`` seconds after which no further retry is
    started (only degenerate input gets there: the first run takes ~0.15 s).

    Certification: either some complete run has every path finite-nonsingular (distinct
    endpoints) or at infinity, or 40 distinct nonsingular finite solutions were found
    over all runs (no parameter value has more isolated nonsingular solutions than the
    generic 40, so the list is then complete).  For real input the finite set must also
    be closed under conjugation."""
    t_start = time.perf_counter()
    base, platform, lengths = _check_inputs(base, platform, lengths)
    start = start if isinstance(start, StartSystem) else load_start_system(start)
    rng = np.random.default_rng(seed)
    # non-dimensionalise: centroids to the origin, unit RMS size
    bbar, cbar = base.mean(0), platform.mean(0)
    scale = max(
        np.sqrt(np.mean(np.sum((base - bbar) ** 2, -1))),
        np.sqrt(np.mean(np.sum((platform - cbar) ** 2, -1))),
        np.sqrt(np.mean(lengths**2)),
    )
    if not scale > 0:
        raise ValueError("degenerate input: all points coincide and all lengths are zero")
    bs, cs, ls = (base - bbar) / scale, (platform - cbar) / scale, lengths / scale
    target = (bs.astype(complex), cs.astype(complex), (ls**2).astype(complex))

    runs = []  # complete runs: dicts with x, status, counts
    pool: list = []  # every finite nonsingular endpoint seen
    attempts = 0
    out_of_time = False
    opts = options or TrackerOptions()
    strict = TrackerOptions(
        **{
            **opts.__dict__,
            "eta": min(opts.eta, STRICT.eta),
            "max_first_correction": min(opts.max_first_correction, STRICT.max_first_correction),
            "h_max": min(opts.h_max, STRICT.h_max),
        }
    )
    for round_ in range(retries + 1):
        g = complex(gamma) if (gamma is not None and round_ == 0) else _random_gamma(rng)
        x, status, info = track_parameter_homotopy(start.solutions, start.params, target, start.chart, g, opts)
        attempts += 1
        extra = [info["extra_finite"]]
        run = _run_summary(x, status, g)
        # failed or duplicated paths: the same homotopy again with a tighter step
        # control (a singular endpoint does not depend on the step, so is kept)
        redo = run["problem"] & (status != SINGULAR)
        few = run["problem"].sum() <= opts.retry_max_paths  # many: degenerate geometry
        in_time = time.perf_counter() - t_start < time_budget
        if redo.any() and not run["certified"] and few and in_time:
            x2, st2, info2 = track_parameter_homotopy(
                start.solutions[redo], start.params, target, start.chart, g, strict
            )
            attempts += 1
            extra.append(info2["extra_finite"])
            x, status = x.copy(), status.copy()
            x[redo], status[redo] = x2, st2
            run = _run_summary(x, status, g)
        runs.append(run)
        # endpoints of the run plus nonsingular solutions that Newton reached from the
        # endgame samples of singular-looking paths (all verified at the target)
        pool = _merge(pool, np.concatenate([x[status == FINITE], *extra]))
        if run["certified"] or len(pool) == N_SOLUTIONS:
            break
        if run["problem"].sum() > opts.retry_max_paths:
            break  # degenerate geometry: another gamma ends the same way
        if time.perf_counter() - t_start > time_budget:
            out_of_time = True
            break
    xs = np.array(pool).reshape(-1, 8)
    n_complex = len(xs)
    best = max(runs, key=lambda r: (r["certified"], r["distinct"] + r["counts"][INFINITY], -r["counts"][FAILED]))
    if n_complex == N_SOLUTIONS:
        n_inf = n_sing = 0
        certified, message = _conjugation_check(xs)
    elif best["certified"] and n_complex == best["distinct"]:
        n_inf, n_sing = best["counts"][INFINITY], 0
        certified, message = _conjugation_check(xs)
        if certified:
            message = f"{n_inf} solution(s) at infinity"
    else:
        n_inf, n_sing = best["counts"][INFINITY], best["counts"][SINGULAR]
        certified = False
        if best["certified"]:
            message = f"runs disagree ({n_complex} vs {best['distinct']} finite solutions)"
        else:
            message = best["message"]
    if out_of_time and not certified:
        message += f"; stopped retrying after {time_budget:g} s"
    n_inf = max(0, min(n_inf, N_SOLUTIONS - n_complex))
    n_sing = max(0, min(n_sing, N_SOLUTIONS - n_complex - n_inf))
    n_failed = N_SOLUTIONS - n_complex - n_inf - n_sing

    # complex poses in the input's frame and units
    tcs, rcs = pose_from_study(xs)
    tc = scale * tcs + bbar - np.einsum("nij,j->ni", rcs, cbar)
    with np.errstate(invalid="ignore", divide="ignore"):
        e = xs[:, :4] / np.sqrt(np.sum(xs[:, :4] ** 2, -1))[:, None]
    e = e * np.where(e[:, :1].real < 0, -1, 1)
    gq = 0.5 * np.einsum("nij,nj->ni", _qleft(_pure(tc)), e)
    study = np.concatenate([e, gq], -1)

    # real solutions: (nearly) real and their own conjugate, then real Newton
    size = 1 + np.abs(tcs).max(-1, initial=0)
    imag = np.maximum(np.abs(tcs.imag).max(-1, initial=0), np.abs(rcs.imag).max((-1, -2), initial=0)) / size
    realmask = (imag < real_tol) & _self_conjugate(tcs, rcs)
    ridx = np.nonzero(realmask)[0]
    tr, rr, resid = np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros(0)
    if len(ridx):
        tr, rr, resid = _real_newton(base, platform, lengths, tc[ridx].real, rcs[ridx].real)
        moved = np.linalg.norm(tr - tc[ridx].real, axis=-1) / scale + np.abs(rr - rcs[ridx].real).max((-1, -2))
        keep = moved < 1e-5
        if not keep.all():
            certified = False
            message = (message + "; " if message else "") + "real refinement moved a solution"
        ridx, tr, rr, resid = ridx[keep], tr[keep], rr[keep], resid[keep]
    signs, conds = [], []
    for ti, ri in zip(tr, rr):
        s_, c_ = platform_determinant_sign(base, platform, ti, ri)
        signs.append(s_)
        conds.append(c_)

    sing_t = np.zeros((0, 3), complex)
    sing_r = np.zeros((0, 3, 3), complex)
    if n_sing:
        ts, rs = pose_from_study(best["x"][best["status"] == SINGULAR])
        sing_t = scale * ts + bbar - np.einsum("nij,j->ni", rs, cbar)
        sing_r = rs

    return HomotopyResult(
        study=study,
        t_complex=tc,
        R_complex=rcs,
        t_real=tr,
        R_real=rr,
        residual_real=resid,
        det_sign=np.array(signs, int),
        condition=np.array(conds, float),
        real_index=ridx,
        n_complex=n_complex,
        n_real=len(ridx),
        n_infinity=n_inf,
        n_singular=n_sing,
        n_failed=n_failed,
        status=best["status"].astype(str),
        certified=bool(certified),
        message=message,
        singular_t=sing_t,
        singular_R=sing_r,
        attempts=attempts,
        seconds=time.perf_counter() - t_start,
        gamma=best["gamma"],
    )


def _run_summary(x, status, gamma):
    """Counts of one complete run, its distinct finite endpoints and its problem paths
    (failed, singular, or sharing an endpoint with another path)."""
    counts = {k: int(np.sum(status == k)) for k in (FINITE, INFINITY, SINGULAR, FAILED)}
    fin = np.nonzero(status == FINITE)[0]
    problem = (status == FAILED) | (status == SINGULAR)
    distinct = 0
    if len(fin):
        first, rep = _unique_rows(_pose_keys(x[fin]))
        distinct = len(first)
        mult = np.bincount(rep, minlength=len(fin))
        problem[fin[mult[rep] > 1]] = True
    run = {"x": x, "status": status, "counts": counts, "distinct": distinct, "problem": problem, "gamma": gamma}
    run["certified"], run["message"] = _certify_run(run)
    return run


def _certify_run(run):
    c = run["counts"]
    if c[FAILED]:
        return False, f"{c[FAILED]} path(s) failed"
    if c[SINGULAR]:
        return False, f"{c[SINGULAR]} path(s) ended at singular solutions"
    if run["distinct"] != c[FINITE]:
        return False, f"{c[FINITE] - run['distinct']} duplicated endpoint(s) (path jumping)"
    if c[FINITE] + c[INFINITY] != N_SOLUTIONS:
        return False, "counts do not add up"
    return True, ""


def _self_conjugate(t, r):
    """For each solution: is its complex conjugate nearest to itself (a real solution)
    rather than to another solution?"""
    k = np.concatenate([t, r.reshape(-1, 9)], -1)
    if len(k) == 0:
        return np.zeros(0, bool)
    d = np.linalg.norm(np.conj(k)[:, None, :] - k[None, :, :], axis=-1)
    return np.argmin(d, axis=1) == np.arange(len(k))


def _conjugation_check(x):
    """Real input: the finite solutions must be closed under complex conjugation."""
    k = _pose_keys(x)
    if len(k):
        d = np.linalg.norm(np.conj(k)[:, None, :] - k[None, :, :], axis=-1).min(1)
        if np.any(d > 1e-6 * (1 + np.linalg.norm(k, axis=-1))):
            return False, "finite solutions not closed under conjugation"
    return True, ""
