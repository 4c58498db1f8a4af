#!/usr/bin/env python
"""Regenerate ``casadi_pm/data/stewart_start_system.npz``: the start system of the
parameter homotopy in :mod:`casadi_pm.numeric.homotopy`.

1. A random complex 6-6 platform (seeded) and its 40 solutions, by monodromy (loops
   through random complex platforms until 40 are known and three more loops add none).
2. Independent check of the count: the 128-path total-degree (Bezout) homotopy on the
   same system must give exactly 40 nonsingular solutions off ``Delta = 0``, the same
   40 (the other 88 paths end on the exceptional component ``e = 0``).
3. Every solution's residual must be below 1e-12 and the 40 must be distinct.

Usage::

    .venv/bin/python scripts/make_start_system.py            # writes the shipped file
    .venv/bin/python scripts/make_start_system.py --out X.npz --seed 7 --skip-total-degree

With the default seed the output is the shipped file (same parameters, same 40
solutions up to rounding).  Takes ~5 s for monodromy and ~15 s for the check.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from casadi_pm.numeric import homotopy as hom  # noqa: E402
from casadi_pm.numeric.homotopy.study import _merge  # noqa: E402


def build(seed=hom.DEFAULT_SEED, total_degree=True, verbose=True, max_loops=60):
    """The start system, checked; raises RuntimeError when a check fails."""
    t0 = time.perf_counter()
    start = hom.generate_start_system(seed=seed, max_loops=max_loops, verbose=verbose)
    t_mono = time.perf_counter() - t0
    res = start.residuals()
    if res.max() > 1e-12:
        raise RuntimeError(f"start solutions not accurate: max residual {res.max():.1e}")
    if len(_merge([], start.solutions)) != hom.N_SOLUTIONS:
        raise RuntimeError("start solutions not distinct")
    info = dict(
        start.info,
        monodromy_seconds=round(t_mono, 2),
        max_residual=float(res.max()),
        numpy=np.__version__,
        created=time.strftime("%Y-%m-%d"),
    )
    if total_degree:
        t0 = time.perf_counter()
        sols, td = hom.total_degree_solve(start.params, start.chart, seed=seed)
        union = _merge(list(start.solutions), sols)
        info["total_degree"] = {
            "paths": td["paths"],
            "nonsingular_finite": td["nonsingular_finite"],
            "distinct": td["distinct"],
            "towards_e0": td["towards_e0"],
            "seconds": round(time.perf_counter() - t0, 2),
        }
        if verbose:
            print(f"total degree: {td}")
        if td["distinct"] != hom.N_SOLUTIONS or len(union) != hom.N_SOLUTIONS:
            raise RuntimeError(f"total-degree check failed: {td['distinct']} solutions, union {len(union)}")
    start.info = info
    return start


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=hom.DEFAULT_SEED)
    ap.add_argument("--out", type=Path, default=hom.DEFAULT_START_SYSTEM)
    ap.add_argument("--skip-total-degree", action="store_true", help="skip the 128-path cross-check")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    start = build(args.seed, total_degree=not args.skip_total_degree, verbose=not args.quiet)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    start.save(args.out)
    print(f"wrote {args.out}: {len(start.solutions)} solutions; {json.dumps(start.info, default=str)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
