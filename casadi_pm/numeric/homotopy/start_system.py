"""The start system of the parameter homotopy: a random complex 6-6 platform with its 40
solutions (:class:`StartSystem`), shipped as ``casadi_pm/data/stewart_start_system.npz``
and loaded once (:func:`load_start_system`).  Also its offline generation, which only
``scripts/make_start_system.py`` runs (and the loader if the shipped file is missing):
monodromy loops from one random solution, cross-checked by the 128-path total-degree
(Bezout) homotopy.  NumPy only."""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...memo import Memo
from .study import N_SOLUTIONS, _crandn, _leg_M, _merge, _StudySystem
from .tracker import FINITE, TrackerOptions, _classify, _newton, _random_gamma, _track, track_parameter_homotopy

DEFAULT_SEED = 20260512  # seed of the shipped start system (scripts/make_start_system.py)
DEFAULT_START_SYSTEM = Path(__file__).resolve().parents[2] / "data" / "stewart_start_system.npz"


class _TotalDegreeSystem:
    """``H(x, t) = gamma (1 - t) G(x) + t F(x)`` with ``G = (x_i^2 - 1 (i < 7), x_7 - 1)``
    and ``F`` the Study system at fixed parameters (the Bezout homotopy, 128 paths)."""

    def __init__(self, params, chart, gamma):
        self.f = _StudySystem(params, params, chart)
        self.gamma = gamma

    def evaluate(self, x, t, need_f=True):
        f, jf, _ = self.f.evaluate(x, np.zeros(len(x), complex))
        g = np.empty_like(f)
        g[:, :7] = x[:, :7] ** 2 - 1
        g[:, 7] = x[:, 7] - 1
        jg = np.zeros_like(jf)
        idx = np.arange(7)
        jg[:, idx, idx] = 2 * x[:, :7]
        jg[:, 7, 7] = 1
        tt = t[:, None]
        h = self.gamma * (1 - tt) * g + tt * f
        jh = self.gamma * (1 - tt[..., None]) * jg + tt[..., None] * jf
        return h, jh, f - self.gamma * g


# ----------------------------------------------------------------------------------------
# start system


@dataclass
class StartSystem:
    """A complex 6-6 platform ``(base, platform, sqlengths)`` with all its solutions
    ``solutions`` (40, 8) in the chart ``chart . x = 1``."""

    base: np.ndarray
    platform: np.ndarray
    sqlengths: np.ndarray
    chart: np.ndarray
    solutions: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def params(self):
        return (self.base, self.platform, self.sqlengths)

    def residuals(self):
        """Max |F| per solution (quadrics scaled by |x|^2)."""
        sysm = _StudySystem(self.params, self.params, self.chart)
        x = np.asarray(self.solutions, complex)
        f, _, _ = sysm.evaluate(x, np.zeros(len(x), complex))
        nx = np.linalg.norm(x, axis=-1)
        return np.maximum(np.abs(f[:, :7]).max(-1) / nx**2, np.abs(f[:, 7]))

    def save(self, path):
        np.savez_compressed(
            path,
            base=self.base,
            platform=self.platform,
            sqlengths=self.sqlengths,
            chart=self.chart,
            solutions=self.solutions,
            info=np.array(json.dumps(self.info, default=str)),
        )

    @classmethod
    def load(cls, path):
        with np.load(path, allow_pickle=False) as z:
            info = json.loads(str(z["info"])) if "info" in z.files else {}
            start = cls(
                np.array(z["base"]),
                np.array(z["platform"]),
                np.array(z["sqlengths"]),
                np.array(z["chart"]),
                np.array(z["solutions"]),
                info,
            )
        if start.solutions.shape != (N_SOLUTIONS, 8) or start.base.shape != (6, 3):
            raise ValueError(f"{path}: not a start system ({start.solutions.shape} solutions)")
        start.info["source"] = str(path)
        return start


_START_CACHE: Memo = Memo("start_system", 2, "the shipped start system (290 kB) and at most one of a study's own")


def load_start_system(path=None):
    """The shipped start system (cached), or the one at ``path``."""
    path = Path(path) if path is not None else DEFAULT_START_SYSTEM
    try:  # the file as it is now (size and modification time: a rewritten file is read again)
        st = path.stat()
        content: object = (st.st_size, st.st_mtime_ns)
    except OSError:
        content = None

    def build():
        if content is None:
            warnings.warn(
                f"start system {path} missing: generating one (run scripts/make_start_system.py)", stacklevel=3
            )
            return generate_start_system(seed=DEFAULT_SEED)
        return StartSystem.load(path)

    return _START_CACHE.get((str(path), content), build)


def monodromy_loop(solutions, params, chart, rng, opts=None):
    """One monodromy loop ``params -> random complex p1 -> params`` applied to
    ``solutions``; returns the refined endpoints that ended finite (k, 8)."""
    p1 = (_crandn(rng, 6, 3), _crandn(rng, 6, 3), _crandn(rng, 6))
    x1, st1, _ = track_parameter_homotopy(solutions, params, p1, chart, _random_gamma(rng), opts)
    x1 = x1[st1 == FINITE]
    if len(x1) == 0:
        return x1
    x2, st2, _ = track_parameter_homotopy(x1, p1, params, chart, _random_gamma(rng), opts)
    return x2[st2 == FINITE]


def generate_start_system(seed=0, max_loops=60, quiet_loops=3, verbose=False):
    """A random complex platform and its 40 solutions by monodromy.

    A random point ``x*`` on the Study quadric and random complex ``b, c`` fix ``L^2`` so
    that ``x*`` solves the legs; loops through random complex platforms then find the
    other solutions.  Stops after ``quiet_loops`` loops with 40 known solutions and
    nothing new (raises if 40 are not reached within ``max_loops``)."""
    rng = np.random.default_rng(seed)
    b = _crandn(rng, 6, 3)
    c = _crandn(rng, 6, 3)
    chart = _crandn(rng, 8) / np.sqrt(2)
    e = _crandn(rng, 4)
    g = _crandn(rng, 4)
    g = g - (e @ g) / (e @ e) * e
    x = np.concatenate([e, g])
    x = x / (chart @ x)
    m = _leg_M(b, c)
    v = 2 * g[None, :] + np.einsum("kij,j->ki", m, e)
    ell = np.sum(v * v, -1) / (e @ e)
    params = (b, c, ell)
    sols = [x]
    quiet = 0
    loops = 0
    for loops in range(1, max_loops + 1):
        found = monodromy_loop(np.array(sols), params, chart, rng)
        before = len(sols)
        sols = _merge(sols, found)
        if verbose:
            print(f"monodromy loop {loops}: {len(found)} endpoints, {len(sols)} known")
        quiet = quiet + 1 if (len(sols) == before and len(sols) >= N_SOLUTIONS) else 0
        if len(sols) > N_SOLUTIONS:
            raise RuntimeError(f"monodromy found {len(sols)} > {N_SOLUTIONS} solutions")
        if quiet >= quiet_loops:
            break
    if len(sols) != N_SOLUTIONS:
        raise RuntimeError(f"monodromy found {len(sols)} solutions in {loops} loops")
    sysm = _StudySystem(params, params, chart)
    xs, conv, _, _ = _newton(sysm, np.array(sols), np.zeros(len(sols), complex), 6, 1e-15)
    return StartSystem(b, c, ell, chart, xs, {"seed": seed, "loops": loops})


def total_degree_solve(params, chart, seed=0, opts=None):
    """All nonsingular solutions with ``Delta != 0`` of the Study system at ``params`` by
    the Bezout homotopy ``gamma (1 - t) G + t F`` (128 paths, start system
    ``x_i^2 = 1 (i < 7), x_7 = 1``): an independent check of the root count (40 for
    generic parameters; the other 88 paths end on the exceptional component
    ``e = 0``).  Paths are tracked to ``t = 1 - 1e-4`` and finished by Newton at
    ``t = 1`` (enough for nonsingular endpoints; the singular ones are only counted).
    Returns ``(solutions (k, 8), info)``."""
    rng = np.random.default_rng(seed)
    opts = opts or TrackerOptions(max_iterations=3000)
    gamma = complex(np.exp(2j * np.pi * rng.uniform()))
    sysm = _TotalDegreeSystem(params, chart, gamma)
    signs = np.array(np.meshgrid(*[[1.0, -1.0]] * 7, indexing="ij")).reshape(7, -1).T
    x0 = np.concatenate([signs, np.ones((len(signs), 1))], 1).astype(complex)

    def path(s):
        return s + 0j, np.ones_like(s) + 0j

    x, s, ok, steps, _ = _track(sysm, path, x0, 0.0, 1 - 1e-4, opts)
    target = _StudySystem(params, params, chart)
    xr, fin, cond, dratio, eratio = _classify(target, x, opts)
    good = ok & fin & (eratio > 1e-6) & (dratio > 1e-6)
    sols = _merge([], xr[good])
    with np.errstate(invalid="ignore", divide="ignore"):
        e_last = np.linalg.norm(x[:, :4], axis=-1) / np.linalg.norm(x, axis=-1)
    info = {
        "paths": len(x0),
        "tracked": int(ok.sum()),
        "nonsingular_finite": int(good.sum()),
        "distinct": len(sols),
        "towards_e0": int(np.sum(~good & (e_last < 0.05))),
        "gamma": gamma,
    }
    return np.array(sols), info
