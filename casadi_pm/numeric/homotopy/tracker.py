"""The vectorised path tracker: every path of a homotopy at once in NumPy (RK4 predictor on
the Davidenko equation, Newton corrector, an adaptive step per path), the parameter
homotopy with the gamma trick, the Cauchy endgame at ``tau = 1`` and the classification
of the endpoints (finite, infinity, singular, failed).  NumPy only."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from .study import _pose_keys, _StudySystem, _unique_rows

# ----------------------------------------------------------------------------------------
# the vectorised tracker


@dataclass
class TrackerOptions:
    """Step control of the predictor-corrector (defaults suit the Study system)."""

    h_init: float = 0.02  # first step (path parameter s, in [0, 1] for a homotopy)
    h_max: float = 0.2  # largest step
    h_growth: float = 2.0  # largest step growth factor
    h_min: float = 1e-13  # smallest step: below it the path has failed
    eta: float = 1e-4  # target relative size of the first Newton correction
    max_first_correction: float = 3e-3  # reject the step above this (guards path jumping)
    newton_tol: float = 1e-7  # relative size of the last Newton correction
    newton_iterations: int = 3
    max_iterations: int = 4000  # batched predictor-corrector iterations per segment
    endgame_radius: float = 0.01  # 1 - s where the endgame zone starts
    end_iterations: int = 30  # budget for tracking straight on from there to s = 1
    endgame_samples: int = 8  # points per loop of the Cauchy endgame
    endgame_max_cycle: int = 4  # largest cycle number looked for
    endgame_levels: int = 5  # radii tried (two successive estimates must agree)
    endgame_ratio: float = 0.2  # radius reduction between levels
    endgame_tol: float = 1e-7  # relative agreement of two successive estimates
    endgame_iterations: int = 60  # budget per loop segment and radial move of the endgame
    retry_max_paths: int = 10  # re-track only runs with at most this many problem paths


STRICT = TrackerOptions(eta=1e-7, max_first_correction=1e-5, h_max=0.05)


def _solve(a, b):
    """Batched complex solve ``a x = b``; rows with singular or non-finite ``a`` get nan."""
    try:
        return np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full_like(b, np.nan)
        for i in range(len(a)):
            with contextlib.suppress(np.linalg.LinAlgError, ValueError):
                out[i] = np.linalg.solve(a[i], b[i])
        return out


def _rnorm(v, x):
    return np.linalg.norm(v, axis=-1) / (1 + np.linalg.norm(x, axis=-1))


def _newton(system, x, tau, iterations, tol, tangent=False):
    """Newton on ``F(., tau) = 0``: ``(x, converged, first correction, last correction)``
    plus, with ``tangent``, ``dx/dtau`` from the last Jacobian (one solve, two sides)."""
    x = x.copy()
    first = None
    last = np.full(len(x), np.inf)
    conv = np.zeros(len(x), bool)
    tan = None
    for it in range(iterations):
        f, j, ft = system.evaluate(x, tau)
        if tangent:
            sol = _solve2(j, -f, -ft)
            dx, tan = sol[..., 0], sol[..., 1]
        else:
            dx = _solve(j, -f)
        x += dx
        last = _rnorm(dx, x)
        if first is None:
            first = last.copy()
        conv = last < tol
        if conv.all():
            break
    conv &= np.all(np.isfinite(x), -1)
    if tangent:
        return x, conv, first, last, tan
    return x, conv, first, last


def _solve2(a, b1, b2):
    """Batched solve with two right-hand sides, (P, 8, 2)."""
    rhs = np.stack([b1, b2], -1)
    try:
        return np.linalg.solve(a, rhs)
    except np.linalg.LinAlgError:
        out = np.full_like(rhs, np.nan)
        for i in range(len(a)):
            with contextlib.suppress(np.linalg.LinAlgError, ValueError):
                out[i] = np.linalg.solve(a[i], rhs[i])
        return out


def _track(system, path, x, s0, s1, opts, h0=None):
    with np.errstate(all="ignore"):
        return _track_impl(system, path, x, s0, s1, opts, h0)


def _track_impl(system, path, x, s0, s1, opts, h0):
    """Track every row of ``x`` from ``s0`` to ``s1`` (arrays, one value per path) along
    ``tau = path(s)`` (``path`` returns ``(tau, dtau/ds)`` for an array of ``s``).

    RK4 predictor (its first stage reuses the tangent from the corrector's last
    Jacobian), Newton corrector; per-path step ``h`` from the size of the first Newton
    correction (the predictor's local error, ~h^5), starting from ``h0`` (absolute, one
    per path) if given.  Returns ``(x, s_reached, ok, steps, h)``."""
    x = np.array(x, complex)
    p = len(x)
    s = np.broadcast_to(np.asarray(s0, float), (p,)).copy()
    s1 = np.broadcast_to(np.asarray(s1, float), (p,)).copy()
    length = np.abs(s1 - s)
    h = np.minimum(min(opts.h_init, opts.h_max), length)
    if h0 is not None:
        h = np.where(np.isfinite(h0) & (h0 > 0), np.minimum(h0, opts.h_max), h)
    done = length == 0
    failed = np.zeros(p, bool)
    steps = np.zeros(p, int)
    direction = np.sign(s1 - s)

    def velocity(xx, ss):
        tau, dtau = path(ss)
        _, j, ft = system.evaluate(xx, tau, need_f=False)
        return _solve(j, -ft * dtau[:, None])

    tan = np.zeros_like(x)  # dx/dtau at the current points
    act = ~done
    if act.any():
        tau0, _ = path(s[act])
        _, j0, ft0 = system.evaluate(x[act], tau0)
        tan[act] = _solve(j0, -ft0)
    for _ in range(opts.max_iterations):
        act = ~(done | failed)
        if not act.any():
            break
        idx = np.nonzero(act)[0]
        xi, si = x[idx], s[idx]
        rem = np.abs(s1[idx] - si)
        hi = np.minimum(h[idx], rem)
        hs = hi * direction[idx]
        _, dtau0 = path(si)
        k1 = tan[idx] * dtau0[:, None]
        k2 = velocity(xi + 0.5 * hs[:, None] * k1, si + 0.5 * hs)
        k3 = velocity(xi + 0.5 * hs[:, None] * k2, si + 0.5 * hs)
        k4 = velocity(xi + hs[:, None] * k3, si + hs)
        xp = xi + hs[:, None] / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        snew = np.where(hi >= rem, s1[idx], si + hs)
        tau, _ = path(snew)
        xc, conv, first, _, tn = _newton(system, xp, tau, opts.newton_iterations, opts.newton_tol, True)
        good = conv & (first < opts.max_first_correction) & np.all(np.isfinite(tn), -1)
        gi = idx[good]
        x[gi] = xc[good]
        s[gi] = snew[good]
        tan[gi] = tn[good]
        steps[idx] += 1
        done[gi[s[gi] == s1[gi]]] = True
        with np.errstate(divide="ignore", invalid="ignore"):
            grow = np.clip(0.8 * (opts.eta / np.maximum(first, 1e-300)) ** 0.2, 0.5, opts.h_growth)
        grow = np.where(np.isfinite(grow), grow, 0.5)
        fac = np.where(good, grow, np.minimum(grow, 0.5))
        h[idx] = np.minimum(hi * fac, opts.h_max)
        # a step limited by the end of the segment must not shrink the next step
        h[idx] = np.where(good & (hi >= rem), np.maximum(h[idx], hi), h[idx])
        failed[idx[h[idx] < opts.h_min]] = True
    failed |= ~done
    return x, s, ~failed, steps, h


# ----------------------------------------------------------------------------------------
# parameter homotopy with endgame


def _gamma_path(gamma):
    def path(s):
        d = s + gamma * (1 - s)
        return s / d, gamma / d**2

    return path


def _random_gamma(rng):
    ang = rng.uniform(0.3, 1.4) * rng.choice([-1.0, 1.0])
    return complex(np.exp(1j * ang))


def _cauchy_endgame(system, x, rho, opts):
    """Cauchy endgame around ``tau = 1`` from points ``x`` at ``tau = 1 + rho``.

    Returns ``(estimate, converged, cycle, samples)``: the endpoint (the mean over the
    loops that close the path, per radius), whether two successive radii agree, the
    cycle number, and the points sampled on the last loops of each path (nan-padded,
    (P, max_cycle * samples, 8))."""
    p = len(x)
    n = opts.endgame_samples
    opts = TrackerOptions(
        **{
            **opts.__dict__,
            "max_iterations": opts.endgame_iterations,
            "h_max": 2 * np.pi / n,
            "h_init": 0.5 * np.pi / n,
        }
    )
    hstep = np.full(p, opts.h_init)  # step sizes carried from segment to segment
    est = np.full((p, 8), np.nan, complex)
    conv = np.zeros(p, bool)
    cycle = np.zeros(p, int)
    alive = np.ones(p, bool)
    cur = x.copy()
    samples = np.full((p, opts.endgame_max_cycle * n, 8), np.nan, complex)
    r = complex(rho)
    for level in range(opts.endgame_levels):
        todo = np.nonzero(alive & ~conv)[0]
        if len(todo) == 0:
            break
        x0 = cur[todo].copy()
        xs = x0.copy()
        sums = np.zeros_like(x0)
        samples[todo] = np.nan
        count = np.zeros(len(todo), int)
        closed = np.zeros(len(todo), bool)
        ok = np.ones(len(todo), bool)
        cyc = np.zeros(len(todo), int)

        def circle(theta, r=r):
            z = r * np.exp(1j * theta)
            return 1 + z, 1j * z

        for loop in range(opts.endgame_max_cycle):
            for j in range(n):
                live = ok & ~closed
                if not live.any():
                    break
                li = np.nonzero(live)[0]
                sums[li] += xs[li]
                count[li] += 1
                samples[todo[li], loop * n + j] = xs[li]
                th0 = 2 * np.pi * (loop * n + j) / n
                xn, _, okk, _, hn = _track(system, circle, xs[li], th0, th0 + 2 * np.pi / n, opts, h0=hstep[todo[li]])
                hstep[todo[li]] = hn
                xs[li] = xn
                ok[li] &= okk
            live = ok & ~closed
            back = live & (_rnorm(xs - x0, x0) < 1e-6)
            closed |= back
            cyc[back] = loop + 1
        fin = closed & ok
        e_new = np.where(fin[:, None], sums / np.maximum(count, 1)[:, None], np.nan)
        prev = est[todo]
        agree = fin & (_rnorm(e_new - prev, e_new) < opts.endgame_tol)
        est[todo] = np.where(fin[:, None], e_new, prev)
        cycle[todo] = np.where(fin, cyc, cycle[todo])
        conv[todo] |= agree
        # the rest shrink the radius, from the point where this level's loops began (a
        # loop that did not close, e.g. around a branch point inside the circle, has
        # wandered onto another sheet)
        more = ~agree & np.all(np.isfinite(x0), -1)
        alive[todo[~more]] = False
        nxt = todo[more]
        if level + 1 < opts.endgame_levels and len(nxt):
            lam = opts.endgame_ratio

            def radial(s, r=r, lam=lam):
                return 1 + r * (1 - s * (1 - lam)) + 0j * s, -(1 - lam) * r + 0j * s

            xn, _, okk, _, _ = _track(system, radial, x0[more], 0.0, 1.0, opts)
            cur[nxt] = xn
            alive[nxt] = okk
            r = r * lam
    # without two agreeing radii, keep the last estimate but do not call it converged
    return est, conv, cycle, samples


def _classify(system_target, x, opts, tol_cond=1e10, iterations=6):
    """Refine endpoints by Newton at ``tau = 1`` and measure them.

    A point counts as a nonsingular solution when ``cond J < tol_cond`` and Newton's
    last correction is at the noise level that this condition allows
    (``max(1e-11, 1e3 eps cond)``, relative).  Returns ``(x, nonsingular, cond,
    delta_ratio, e_ratio)``, ``delta_ratio = |e.e| / |e|^2`` and ``e_ratio = |e| / |x|``
    (both 0 at poses at infinity)."""
    ones = np.ones(len(x), complex)
    xr, _, _, last = _newton(system_target, x, ones, iterations, 1e-14)
    fine = np.all(np.isfinite(xr), -1)
    xr = np.where(fine[:, None], xr, x)
    _, j, _ = system_target.evaluate(xr, ones)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        good = np.all(np.isfinite(j), axis=(-1, -2))
        cond = np.full(len(x), np.inf)
        if good.any():
            sv = np.linalg.svd(j[good], compute_uv=False)
            cond[good] = sv[:, 0] / np.maximum(sv[:, -1], 1e-300)
        e = xr[:, :4]
        ne = np.linalg.norm(e, axis=-1)
        dratio = np.abs(np.sum(e * e, -1)) / np.maximum(ne**2, 1e-300)
        eratio = ne / np.maximum(np.linalg.norm(xr, axis=-1), 1e-300)
    floor = np.maximum(1e-11, 1e3 * np.finfo(float).eps * cond)
    ok = fine & (cond < tol_cond) & (last < floor)
    return xr, ok, cond, dratio, eratio


FINITE, INFINITY, SINGULAR, FAILED = "finite", "infinity", "singular", "failed"


def track_parameter_homotopy(start_solutions, p_start, p_target, chart, gamma, opts=None):
    """Track ``start_solutions`` (P, 8) of the Study system at ``p_start`` to
    ``p_target`` (parameter tuples ``(b (6,3), c (6,3), L^2 (6,))``, complex allowed) on
    the gamma-trick arc.  Returns ``(x, status, info)``: refined endpoints (P, 8), the
    status of each path (``finite``/``infinity``/``singular``/``failed``) and a dict with
    ``cond``, ``delta_ratio``, ``e_ratio``, ``cycle``, ``steps``."""
    opts = opts or TrackerOptions()
    sys_path = _StudySystem(p_start, p_target, chart)
    sys_target = _StudySystem(p_target, p_target, chart)
    path = _gamma_path(gamma)
    x0 = np.asarray(start_solutions, complex)
    p = len(x0)
    s_eg = 1 - opts.endgame_radius
    x_eg, _, ok1, st1, h1 = _track(sys_path, path, x0, 0.0, s_eg, opts)
    end_opts = TrackerOptions(**{**opts.__dict__, "max_iterations": opts.end_iterations})
    x_end, _, ok2, st2, _ = _track(sys_path, path, x_eg, s_eg, 1.0, end_opts, h0=h1)
    ok2 &= ok1
    xr, fin, cond, dratio, eratio = _classify(sys_target, x_end, opts)
    status = np.full(p, FAILED, dtype=object)
    nonsing = ok2 & fin
    cycle = np.where(nonsing, 1, 0)
    status[nonsing & (dratio > 1e-6) & (eratio > 1e-6)] = FINITE
    status[nonsing & ~((dratio > 1e-6) & (eratio > 1e-6))] = INFINITY  # nonsingular, Delta = 0
    # two paths cannot end at one nonsingular solution: a shared endpoint means a jump
    # near the end (typically a path bound for infinity caught by a finite solution);
    # such paths get the endgame too
    fin_idx = np.nonzero(status == FINITE)[0]
    if len(fin_idx) > 1:
        _, rep = _unique_rows(_pose_keys(xr[fin_idx]))
        mult = np.bincount(rep, minlength=len(fin_idx))
        shared = fin_idx[mult[rep] > 1]
        status[shared] = FAILED
        nonsing[shared] = False
    rest = np.nonzero(ok1 & ~nonsing)[0]
    steps = st1 + st2
    extra = np.zeros((0, 8), complex)
    if len(rest):
        tau_eg, _ = path(np.array([s_eg]))
        rho = complex(tau_eg[0] - 1)
        est, conv, cyc, samples = _cauchy_endgame(sys_path, x_eg[rest], rho, opts)
        xr_r, fin_r, cond_r, dr_r, er_r = _classify(sys_target, np.where(np.isfinite(est), est, x_eg[rest]), opts)
        # Newton may pull a singular estimate further; keep the refined point only when
        # it is a nonsingular solution
        use = np.where(fin_r[:, None], xr_r, est)
        xr[rest] = use
        cond[rest], dratio[rest], eratio[rest] = cond_r, dr_r, er_r
        cycle[rest] = cyc
        finite_pose = (dr_r > 1e-6) & (er_r > 1e-6)
        at_inf = ~finite_pose & np.isfinite(est).all(-1)
        st = np.full(len(rest), FAILED, dtype=object)
        st[fin_r & finite_pose & (cyc == 1)] = FINITE
        st[(conv | fin_r) & at_inf] = INFINITY
        st[conv & finite_pose & ~(fin_r & (cyc == 1))] = SINGULAR
        # an endgame that did not settle but points at e = 0 / Delta = 0 is still infinity
        st[(st == FAILED) & np.isfinite(est).all(-1) & ((dr_r < 1e-4) | (er_r < 1e-4))] = INFINITY
        status[rest] = st
        # a singular-looking endpoint may be a cluster of close nonsingular solutions
        # (a near-double root): Newton at tau = 1 from the loop samples can reach them
        unsure = np.nonzero((st == SINGULAR) | (st == FAILED))[0]
        pts = samples[unsure].reshape(-1, 8)
        pts = pts[np.all(np.isfinite(pts), -1)]
        if len(pts):
            # Newton converges only linearly near a near-double root: more iterations
            xs_, ok_, _, dr_, er_ = _classify(sys_target, pts, opts, iterations=40)
            extra = xs_[ok_ & (dr_ > 1e-6) & (er_ > 1e-6)]
    info = {
        "cond": cond,
        "delta_ratio": dratio,
        "e_ratio": eratio,
        "cycle": cycle,
        "steps": steps,
        "extra_finite": extra,
    }
    return xr, status, info
