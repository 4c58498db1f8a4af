"""Issue 23's target: the stiffness, deflection and leg-force analysis added to a 1000-pose
analysis costs at most 1.5x the analysis without it.

problems/hexapod_payload.yaml on a 10 x 10 x 10 grid (its range, its first orientation), as
``--analyze-only --no-plots`` in fresh processes, warm compile cache: rows WITH its
``stiffness:`` and ``payload:`` (the "Precision under load" tables, result.json ``loads``)
and all three of its load constraints, the load case with none of them, then with each one
alone (max_deflection, max_leg_force, min_frequency: their re-checks in the diagnostics and
report.md, and for min_frequency the check before the solve is not run, an analysis has no
solve), and WITHOUT the load case (the file's precision objective, same poses), alternated over
``--rounds`` rounds; each ratio is the median of the rounds' ratios to the row without.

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
        stroke = "  stroke: [[950, 1650], [950, 1650], [950, 1650], [950, 1650], [950, 1650], [950, 1650]]\n"
        limits = {"max_deflection": "0.05", "max_leg_force": "878", "min_frequency": "25"}  # the file's
        rows = {"with": with_loads}
        for name, only in [("load case alone", None)] + [(k, k) for k in limits]:
            path = folder / f"{name.replace(' ', '_')}.yaml"
            kept = "" if only is None else f"  {only}: {limits[only]}\n"
            path.write_text(
                f"extends: {PAYLOAD}\nname: payload_1000_{only or 'none'}\n{GRID}constraints:\n{stroke}{kept}"
            )
            rows[name] = path
        rows["without"] = without
        extra = ("--no-plots", "--analyze-only")
        for path in rows.values():  # compile what the cache lacks, unmeasured
            run_cli(ROOT, path, folder / "warm", cache, extra)
        start, load0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), os.getloadavg()[0]
        walls: dict = {key: [] for key in rows}
        for _ in range(rounds):
            for key, path in rows.items():
                run = run_cli(ROOT, path, folder / key.replace(" ", "_"), cache, extra)
                if run.code != 0:
                    raise SystemExit(f"{path.name}: exit {run.code}\n{run.err}")
                walls[key].append(run.wall)
        load1 = os.getloadavg()[0]
    print(
        f"Run of {start}: {rounds} round(s), the rows back to back in each; load average (1 min) "
        f"{load0:.2f} at the start, {load1:.2f} at the end.\n"
    )
    print("| row | what it includes | wall, median of rounds | walls of the rounds | / without (median) |")
    print("|---|---|---|---|---|")
    what = {
        "with": "1000-pose analysis, stiffness (E A / L), payload and all three load constraints re-checked",
        "load case alone": "the same, no load constraint: K, deflection, leg forces, frequencies",
        "max_deflection": "the load case and max_deflection (0.05 mm) re-checked at every pose",
        "max_leg_force": "the load case and max_leg_force (878 N) re-checked at every pose",
        "min_frequency": "the load case and min_frequency (25 Hz) re-checked at every pose",
        "without": "the same 1000 poses without stiffness and payload (precision objective)",
    }
    for key, w in walls.items():
        ratios = [a / b for a, b in zip(w, walls["without"])]
        print(
            f"| {key} | {what[key]} | {fmt(statistics.median(w))} | {', '.join(fmt(v) for v in w)} | "
            f"{statistics.median(ratios):.2f}x |"
        )
    print("\nTarget: each row with the load case <= 1.5x the row without.")


if __name__ == "__main__":
    main()
