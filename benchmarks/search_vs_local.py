"""The global search against one local solve, end to end (issue 21: the 16-start search on
2 workers within 5x one local solve's wall, with the same best objective).

Each round runs, back to back in fresh processes (``pm-optimize`` as a user runs it, default
outputs, warm cache): one local solve of tests/problems/h811_mm.yaml, the 16-start search on
2 workers (best starts first, near starts skipped: casadi_pm/search/mlsl.py), and the same
search with ``--no-mlsl`` (every start: the best objective the search must match).  The
ratio of a round is its search wall over its local wall; the table gives the median of the
rounds and every round's figures, the tasks run and skipped, the IPOPT iterations summed
over the tasks, and the best objectives.  With ``previous``, the same round also runs the
local solve and the search of that git ref (its files from ``git archive``, run with
PYTHONPATH by the same interpreter, its own compile cache), so before and after share
the machine's load.

    .venv/bin/python benchmarks/search_vs_local.py [--rounds 3] [--previous REF]   (prints the table)
    .venv/bin/python benchmarks/run.py --search-only               (also into results/benchmarks.md)
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from end_to_end import H811_MM, compile_bytecode, fmt, run_cli  # noqa: E402

SEARCH = ("--starts", "16", "--workers", "2")
KINDS = (
    ("one local solve: pm-optimize h811_mm.yaml", ()),
    ("search: --starts 16 --workers 2 (best starts first, near starts skipped)", SEARCH),
    ("search: --starts 16 --workers 2 --no-mlsl (every start)", SEARCH + ("--no-mlsl",)),
)
TITLE = "Global search against one local solve (tests/problems/h811_mm.yaml, 189 poses; target: search <= 5x)"
HEADER = ["what", "wall, median of rounds", "walls of the rounds", "ratio to the local solve (median of rounds)",
          "tasks run / skipped", "IPOPT iterations (all tasks)", "best objective", "optima"]  # fmt: skip


def _figures(run) -> dict:
    data = run.data or {}
    s = data.get("search")
    objective = (data.get("objective") or {}).get("final")
    if s is None:
        solver = data.get("solver") or {}
        return {"tasks": "-", "iterations": solver.get("iterations"), "best": objective, "optima": "-"}
    return {
        "tasks": f"{s['tasks_run']} / {s.get('tasks_skipped', 0)}",
        "iterations": sum(t.get("iterations") or 0 for t in s["tasks"]),
        "best": s["optima"][0]["objective"] if s["optima"] else None,
        "optima": len(s["optima"]),
    }


def archived(ref: str, folder: Path) -> Path:
    """The files of git ``ref`` in ``folder`` (``git archive``: no worktree is registered)."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", ref], capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(folder, filter="data")
    return folder


def search_rows(rounds: int = 3, previous: str = ""):
    """(title, header, rows, note) of the table; ``note`` says the load and the best-objective check."""
    load0, started = os.getloadavg()[0], time.strftime("%Y-%m-%d %H:%M %Z")
    kinds = [(label, extra, "this tree") for label, extra in KINDS]
    if previous:
        kinds += [(label, extra, previous) for label, extra in KINDS[:2]]
    walls = {(k[0], k[2]): [] for k in kinds}
    last = {}
    with tempfile.TemporaryDirectory(prefix="casadi_pm_search_bench_") as tmp_name:
        tmp = Path(tmp_name)
        roots = {"this tree": (ROOT, tmp / "cache")}
        if previous:
            roots[previous] = (archived(previous, tmp / "previous"), tmp / "cache_previous")
        for root, cache in roots.values():
            compile_bytecode(root)
            run_cli(root, H811_MM, tmp / "warm", cache)  # compiles what the cache lacks
        for r in range(rounds):
            for k, (label, extra, code) in enumerate(kinds):
                root, cache = roots[code]
                run = run_cli(root, H811_MM, tmp / f"out_{r}_{k}", cache, extra)
                if run.code != 0 or run.data is None:
                    raise SystemExit(f"{label} ({code}): exit {run.code}\n{run.err}")
                walls[(label, code)].append(run.wall)
                last[(label, code)] = _figures(run)
    rows = []
    for label, _, code in kinds:
        w = walls[(label, code)]
        local = walls[(KINDS[0][0], code)]
        ratios = [a / b for a, b in zip(w, local)]
        f = last[(label, code)]
        rows.append(
            [
                label if code == "this tree" else f"{code} (previous): {label.split(' (')[0]}",
                fmt(statistics.median(w)),
                ", ".join(fmt(x) for x in w),
                "1" if w is local else f"{statistics.median(ratios):.2f}x ({', '.join(f'{x:.2f}' for x in ratios)})",
                f["tasks"],
                str(f["iterations"]),
                "-" if f["best"] is None else f"{f['best']:.7f}",
                str(f["optima"]),
            ]
        )
    best, full = last[(KINDS[1][0], "this tree")]["best"], last[(KINDS[2][0], "this tree")]["best"]
    rel = abs(best - full) / abs(full)
    note = (
        f"Run of {started}: {rounds} rounds, each local / search / search --no-mlsl back to back; "
        f"load average (1 min) {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end (2 cores shared "
        "with other work). Best objective with "
        f"skipping against every start: {rel:.1e} relative ({'within' if rel <= 1e-6 else 'NOT within'} the "
        "search's distinctness rule, 1e-6)."
    )
    return TITLE, HEADER, rows, note


def markdown(title, header, rows, note) -> str:
    out = [f"### {title}", "", note, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--previous", default="", metavar="REF", help="git ref measured in the same rounds")
    args = ap.parse_args(argv)
    print(markdown(*search_rows(args.rounds, args.previous)))


if __name__ == "__main__":
    main()
