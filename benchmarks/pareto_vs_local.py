"""A 20-point Pareto front against one local solve, end to end (issue 23: the precision /
force front of problems/hexapod_workspace.yaml on 2 Dask workers within 10x one local solve).

The shipped workspace has no load: the problem measured is it with
``load: {force: [0.3, 0, -1], moment: [0, 0.1, 0]}`` (written to a temporary file that
``extends`` the shipped one).  Each round runs, back to back in fresh processes
(``pm-optimize`` as a user runs it, default outputs with figures, warm compile cache): one
local solve of that problem (objective precision, the file's initial design) and
``--pareto precision,force --points 20 --workers 2`` (cluster start, the two anchors, 18
epsilon-constraint points warm-started in two chains, the knee's re-solve in the main
process, the usual outputs plus pareto.md and pareto.png).  The ratio of a round is the
front's wall over the local solve's; the table gives the median of the rounds and every
round's figures, the points converged, the IPOPT iterations summed over the points, and
the front's own wall (result.json pareto.wall_s: from the cluster's start to the last point).

    .venv/bin/python benchmarks/pareto_vs_local.py [--rounds 3] [--points 20] [--methods epsilon,nbi]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from end_to_end import compile_bytecode, fmt, run_cli  # noqa: E402
from search_vs_local import markdown  # noqa: E402

WORKSPACE = ROOT / "problems" / "hexapod_workspace.yaml"
LOADED = f"""extends: {WORKSPACE}
name: hexapod_workspace_load
load: {{force: [0.3, 0.0, -1.0], moment: [0.0, 0.1, 0.0]}}
"""
HEADER = ["what (pm-optimize end to end, fresh process, warm cache)", "wall, median of rounds", "walls of the rounds",
          "ratio to the local solve (median of rounds)", "points converged", "IPOPT iterations",
          "front's own wall (pareto.wall_s)"]  # fmt: skip


def _figures(run) -> dict:
    data = run.data or {}
    pf = data.get("pareto")
    if pf is None:
        return {"points": "-", "iterations": (data.get("solver") or {}).get("iterations"), "front": "-"}
    return {
        "points": f"{sum(p['success'] for p in pf['points'])} / {len(pf['points'])}",
        "iterations": sum(p.get("iterations") or 0 for p in pf["points"]),
        "front": fmt(pf["wall_s"]),
    }


def rows(rounds: int = 3, points: int = 20, methods=("epsilon",)):
    load0, started = os.getloadavg()[0], time.strftime("%Y-%m-%d %H:%M %Z")
    front = ("--pareto", "precision,force", "--points", str(points), "--workers", "2")
    kinds = [("one local solve: pm-optimize (objective precision)", ())]
    for m in methods:  # the same front by each --pareto-method
        extra = "" if m == "epsilon" else f" --pareto-method {m}"
        kinds.append(
            (
                f"Pareto front: --pareto precision,force --points {points} --workers 2{extra}",
                front + (("--pareto-method", m) if m != "epsilon" else ()),
            )
        )
    walls = {label: [] for label, _ in kinds}
    last = {}
    with tempfile.TemporaryDirectory(prefix="casadi_pm_pareto_bench_") as tmp_name:
        tmp = Path(tmp_name)
        problem = tmp / "hexapod_workspace_load.yaml"
        problem.write_text(LOADED)
        cache = tmp / "cache"
        compile_bytecode(ROOT)
        for m, (_, extra) in enumerate(kinds[1:]):  # compiles what the cache lacks (every block; NBI's rows differ)
            run_cli(ROOT, problem, tmp / f"warm_{m}", cache, extra)
        for r in range(rounds):
            for k, (label, extra) in enumerate(kinds):
                run = run_cli(ROOT, problem, tmp / f"out_{r}_{k}", cache, extra)
                if run.code != 0 or run.data is None:
                    raise SystemExit(f"{label}: exit {run.code}\n{run.err}")
                walls[label].append(run.wall)
                last[label] = _figures(run)
    out = []
    local = walls[kinds[0][0]]
    for label, _ in kinds:
        w = walls[label]
        ratios = [a / b for a, b in zip(w, local)]
        f = last[label]
        out.append(
            [
                label,
                fmt(statistics.median(w)),
                ", ".join(fmt(x) for x in w),
                "1" if w is local else f"{statistics.median(ratios):.2f}x ({', '.join(f'{x:.2f}' for x in ratios)})",
                f["points"],
                str(f["iterations"]),
                f["front"],
            ]
        )
    note = (
        f"Run of {started}: {rounds} rounds, each local / front back to back; load average (1 min) {load0:.2f} at "
        f"the start, {os.getloadavg()[0]:.2f} at the end (2 cores shared with other work)."
    )
    title = "Pareto front against one local solve (hexapod_workspace + load, 100 poses; target: front <= 10x)"
    return title, HEADER, out, note


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--points", type=int, default=20)
    ap.add_argument("--methods", default="epsilon", help="comma-separated --pareto-method values: epsilon,nbi")
    args = ap.parse_args(argv)
    print(markdown(*rows(args.rounds, args.points, tuple(m.strip() for m in args.methods.split(",")))))


if __name__ == "__main__":
    main()
