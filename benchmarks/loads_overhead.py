"""Issue 23's target: the stiffness, deflection and leg-force analysis added to a 1000-pose
analysis costs at most 1.5x the analysis without it.

problems/hexapod_payload.yaml on a 10 x 10 x 10 grid (its range, its first orientation), as
``--analyze-only --no-plots`` in fresh processes, warm compile cache: rows WITH its
``stiffness:`` and ``payload:`` (the "Precision under load" tables, result.json ``loads``)
and WITHOUT them (the file's precision objective, same poses), alternated over ``--rounds``
rounds; the ratio is the median of the rounds' ratios.

    .venv/bin/python benchmarks/loads_overhead.py [--rounds 3]     (prints the table)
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

PAYLOAD = ROOT / "problems" / "hexapod_payload.yaml"
GRID = "workspace:\n  grid: {x: [-100, 100, 10], y: [-100, 100, 10], z: [1000, 1200, 10]}\n  euler: [0, 0, 0]\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    rounds = ap.parse_args().rounds
    compile_bytecode(ROOT)
    cache = Path(tempfile.mkdtemp(prefix="casadi_pm_loads_cache_"))
    with tempfile.TemporaryDirectory(prefix="casadi_pm_loads_bench_") as tmp:
        folder = Path(tmp)
        with_loads = folder / "with_loads.yaml"
        with_loads.write_text(f"extends: {PAYLOAD}\nname: payload_1000\n{GRID}")
        without = folder / "without_loads.yaml"
        # the same file without its load case: the precision objective, no load constraints
        without.write_text(
            f"extends: {PAYLOAD}\nname: payload_1000_no_loads\n{GRID}stiffness: null\npayload: null\n"
            "objective: {kind: precision}\nconstraints:\n  stroke: "
            "[[950, 1650], [950, 1650], [950, 1650], [950, 1650], [950, 1650], [950, 1650]]\n"
        )
        extra = ("--no-plots", "--analyze-only")
        for path in (with_loads, without):  # compile what the cache lacks, unmeasured
            run_cli(ROOT, path, folder / "warm", cache, extra)
        start, load0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), os.getloadavg()[0]
        walls: dict = {"with": [], "without": []}
        for _ in range(rounds):
            for key, path in (("with", with_loads), ("without", without)):
                run = run_cli(ROOT, path, folder / key, cache, extra)
                if run.code != 0:
                    raise SystemExit(f"{path.name}: exit {run.code}\n{run.err}")
                walls[key].append(run.wall)
        load1 = os.getloadavg()[0]
    ratios = [a / b for a, b in zip(walls["with"], walls["without"])]
    print(
        f"Run of {start}: {rounds} rounds, each with then without back to back; load average (1 min) "
        f"{load0:.2f} at the start, {load1:.2f} at the end.\n"
    )
    print("| row | what it includes | wall, median of rounds | walls of the rounds |")
    print("|---|---|---|---|")
    for key, what in (
        ("with", "1000-pose analysis with stiffness (E A / L), payload: K, deflection, leg forces, frequencies"),
        ("without", "the same 1000 poses without stiffness and payload (precision objective)"),
    ):
        w = walls[key]
        print(f"| {key} the load case | {what} | {fmt(statistics.median(w))} | {', '.join(fmt(v) for v in w)} |")
    print(
        f"\nRatio with / without: {statistics.median(ratios):.2f}x (rounds {', '.join(f'{r:.2f}' for r in ratios)}; "
        "target <= 1.5x)."
    )


if __name__ == "__main__":
    main()
