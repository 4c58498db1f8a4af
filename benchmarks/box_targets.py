"""Issue 22's targets, side by side in one run, on the H-811-class 6-D region
(benchmarks/h811_box.yaml: x, y +-17 mm, z 78.5..91.5 mm, +-10 deg about every axis,
strokes, interference rule, joint cones 50 deg, leg clearance):

1. the box end to end as shipped (exchange, certificate, accuracy map), target <= 60 s and a
   certified bound within 1 % of the true maximum: the bound against the largest value the
   certificate proves reached (a lower bound of the true maximum), so bound / reached <= 1.01
   proves "within 1 %";
2. the same without the accuracy map (``map_seconds: 0``): what the map costs;
3. the box exchange without the certificate (``certify_seconds: 0``): the design alone;
4. the certificate of a given design (``--analyze-only`` at row 1's final design), target <= 10 s
   for the certificate itself (its own wall, the "certificate wall" column; the run's wall
   also holds the set-up, the box search at the design and the accuracy map's 10 s budget);
5. the same without the accuracy map (``map_seconds: 0``): the analysis without the map;
6. the same design problem as a 5^6 grid (5 x 5 x 5 points x 125 orientations of
   {-10, -5, 0, 5, 10} deg, 15,625 poses): the exchange's answer within 0.1 % of it, and the
   ratio of its wall to row 3's (target >= 20x).

Each row is ``pm-optimize FILE --quiet --no-plots`` in a fresh process (warm compile cache:
one unmeasured run of the box and of the grid first), wall from spawn to exit and peak RSS
(benchmarks/end_to_end.py's launcher).  The short rows (the exchange alone, the given design's
certificate) are the median of ``--repeat`` runs (default 5; every wall is listed): one run of
a 2-6 s process swings by 2x on this shared 2-core machine, and the grid's ratio is taken to
that median.  The long rows are one run each.

    .venv/bin/python benchmarks/box_targets.py      (prints the markdown table)
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from end_to_end import compile_bytecode, fmt, run_cli  # noqa: E402

BOX = ROOT / "benchmarks" / "h811_box.yaml"
ANGLES = (-10, -5, 0, 5, 10)
# extends: replaces a section whole, so a variant's workspace states the box again
BOX_LINE = "  box: {x: [-17, 17], y: [-17, 17], z: [78.5, 91.5], phi: [-10, 10], psi: [-10, 10], theta: [-10, 10]}\n"


def _variant(folder: Path, name: str, body: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(f"extends: {BOX}\nname: {name}\n{body}")
    return path


def _grid_body() -> str:
    orientations = "".join(f"    - [{a}, {b}, {c}]\n" for a in ANGLES for b in ANGLES for c in ANGLES)
    return (
        "workspace:\n  grid: {x: [-17, 17, 5], y: [-17, 17, 5], z: [78.5, 91.5, 5]}\n  orientations:\n" + orientations
    )


def _certificate(data):
    return ((data or {}).get("workspace_box") or {}).get("certificate") or {}


def _row(label: str, what: str, run, extra: str = "") -> str:
    data = run.data or {}
    cert = _certificate(data)
    obj = (data.get("objective") or {}).get("final")
    status = ", ".join(f"{k} {v}" for k, v in (cert.get("status") or {}).items()) or "-"
    bound, reached = cert.get("bound"), cert.get("reached")
    tight = f"{bound / reached:.4f}" if bound and reached else "-"
    seconds = cert.get("seconds")
    cert_wall = f"{seconds:.1f} s" if seconds else "-"
    objective = "-" if obj is None else f"{obj:.6f}"
    return (
        f"| {label} | {what} | {fmt(run.wall)} (exit {run.code}) | {run.rss_mb:.0f} MB | "
        f"{objective} | {status} | {tight} | {cert_wall} | {extra} |"
    )


def _median_run(n: int, launch):
    """(the run of median wall among ``n`` runs of ``launch()``, every wall in run order)."""
    runs = [launch() for _ in range(n)]
    walls = [r.wall for r in runs]
    return sorted(runs, key=lambda r: r.wall)[len(runs) // 2], walls


def _walls(walls) -> str:
    return f"median of {len(walls)}: " + ", ".join(fmt(w) for w in walls) if len(walls) > 1 else ""


NO_PLOTS = ("--no-plots",)  # every row as the docstring says: the method's cost, not the figures'


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of each short row (median reported)")
    repeat = max(1, parser.parse_args().repeat)
    compile_bytecode(ROOT)
    cache = Path(tempfile.mkdtemp(prefix="casadi_pm_box_cache_"))
    with tempfile.TemporaryDirectory(prefix="casadi_pm_box_bench_") as tmp:
        folder = Path(tmp)
        no_map = _variant(folder, "h811_box_no_map", "workspace:\n" + BOX_LINE + "  box_search: {map_seconds: 0}\n")
        no_cert = _variant(
            folder, "h811_box_no_certificate", "workspace:\n" + BOX_LINE + "  box_search: {certify_seconds: 0}\n"
        )
        grid = _variant(folder, "h811_grid_15625", _grid_body())
        start = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        load0 = os.getloadavg()[0]
        for warm in (BOX, grid):  # compile what the cache lacks, unmeasured
            run_cli(ROOT, warm, folder / "warm", cache, extra=NO_PLOTS)
        full = run_cli(ROOT, BOX, folder / "full", cache, extra=NO_PLOTS)
        final = (full.data or {}).get("design", {}).get("final") or {}
        given_design = "design:\n" + "".join(f"  {k}: {{initial: {v!r}}}\n" for k, v in final.items())
        given = _variant(folder, "h811_box_given_design", given_design)
        given_no_map = _variant(
            folder,
            "h811_box_given_design_no_map",
            given_design + "workspace:\n" + BOX_LINE + "  box_search: {map_seconds: 0}\n",
        )
        no_map_run = run_cli(ROOT, no_map, folder / "nomap", cache, extra=NO_PLOTS)
        exchange, exchange_walls = _median_run(
            repeat, lambda: run_cli(ROOT, no_cert, folder / "nocert", cache, extra=NO_PLOTS)
        )
        given_run = run_cli(ROOT, given, folder / "given", cache, extra=("--no-plots", "--analyze-only"))
        given_no_map_run, given_walls = _median_run(
            repeat,
            lambda: run_cli(ROOT, given_no_map, folder / "given_no_map", cache, extra=("--no-plots", "--analyze-only")),
        )
        with_figures = run_cli(ROOT, BOX, folder / "figures", cache)
        grid_run = run_cli(ROOT, grid, folder / "grid", cache, extra=NO_PLOTS, timeout=1200)
        rows = [
            (
                "box end to end, as shipped",
                "exchange, certificate, accuracy map (target <= 60 s, bound <= 1.01 x reached)",
                full,
                "",
            ),
            (
                "box end to end, as shipped, with its figures",
                "as row 1 without --no-plots: the PNGs, region map and 3D view too",
                with_figures,
                "",
            ),
            ("box without the accuracy map", "map_seconds: 0", no_map_run, ""),
            ("box exchange alone", "certify_seconds: 0 (no certificate, no map)", exchange, _walls(exchange_walls)),
            (
                "certificate of a given design",
                "--analyze-only at row 1's final design (target <= 10 s)",
                given_run,
                "",
            ),
            (
                "certificate of a given design, no map",
                "--analyze-only at row 1's final design, map_seconds: 0 (target <= 10 s)",
                given_no_map_run,
                _walls(given_walls),
            ),
            ("the same problem as a 5^6 grid", "15,625 poses, no certificate", grid_run, ""),
        ]
        load1 = os.getloadavg()[0]
    box_alone = exchange
    ratio = grid_run.wall / box_alone.wall if box_alone.wall > 0 else float("nan")
    g = (grid_run.data or {}).get("objective", {}).get("final")
    b = (box_alone.data or {}).get("objective", {}).get("final")
    agree = f"{abs(b - g) / g:.2e}" if g and b else "-"
    print(f"Run of {start}: one run per row; load average (1 min) {load0:.2f} at the start, {load1:.2f} at the end.\n")
    print(
        "| row | what it includes | wall | peak RSS | objective.final | certificate | bound / reached "
        "| certificate wall | |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for label, what, run, extra in rows:
        print(_row(label, what, run, extra))
    print(
        "\nEvery row but the one 'with its figures' ran with --no-plots (until this run the rows without "
        "--analyze-only drew the figures although this docstring said --no-plots)."
    )
    print(
        f"\nGrid wall / box exchange wall (median): {ratio:.1f}x (target >= 20x); the exchange's objective against the "
        f"grid's: {agree} relative (target <= 1e-3)."
    )


if __name__ == "__main__":
    main()
