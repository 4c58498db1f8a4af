"""Regenerate the committed results in results/, the small set (under 5 MB in git):

    .venv/bin/python scripts/regenerate_results.py              # every folder below, in order
    .venv/bin/python scripts/regenerate_results.py paper_example  # only those named

Each folder is one pm-optimize (or pm-calibrate) run of a shipped problem, as listed in
RUNS; wall-clock fields differ from run to run.  What keeps the set small:

* one folder keeps the 3D view: ``results/paper_example/`` (view.html, 24 kB); the
  plotly.min.js pm-optimize writes beside it (4.8 MB) is ignored by git (.gitignore), so a
  clone has the page without the script it loads: the page says so, and this script
  (``paper_example``, 10 s) writes it again; ``results/view_paper_example.png`` is its
  screenshot (scripts/screenshot_view.py).  Every other run is ``--no-view`` (its PNGs
  only) or ``--no-plots`` (no figures: the box, payload and Pareto runs, and
  paper_example_no_interference, whose optimum and so designs.png are paper_example's);
* hexapod_workspace.yaml has no folder of its own: hexapod_tolerances.yaml extends it
  and ``results/hexapod_tolerances/`` holds its optimum (the same design, poses,
  constraints and figures; its result.json equal to hexapod_workspace's but for the name,
  the timings and the error budget ``precision``) and the error budget besides;
* the modes' arrays are in poses.npz beside result.json, and result.json over 200 kB of
  compact JSON is written compact (output/io.py); every
  PNG as a 256-colour PNG (output/plots.py).

results/benchmarks.md is not regenerated here (benchmarks/run.py, tens of minutes).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent  # pm-optimize and pm-calibrate of this interpreter's environment
QUIET = ["--quiet"]

# folder under results/ -> the command's arguments after the program
RUNS = {
    "paper_example": ["pm-optimize", "problems/paper_example.yaml", *QUIET],
    "paper_example_no_interference": [
        "pm-optimize",
        "problems/paper_example_no_interference.yaml",
        "--no-plots",  # the optimum of paper_example: its figures would be paper_example's (designs.png byte-identical)
        *QUIET,
    ],
    "hexapod_tolerances": ["pm-optimize", "problems/hexapod_tolerances.yaml", "--no-view", *QUIET],
    "search_paper_example": [
        "pm-optimize",
        "problems/paper_example.yaml",
        *("--starts", "64", "--workers", "2"),
        "--no-view",
        *QUIET,
    ],
    "hexapod_region": ["pm-optimize", "problems/hexapod_region.yaml", "--no-plots", *QUIET],
    "hexapod_payload": ["pm-optimize", "problems/hexapod_payload.yaml", "--no-plots", *QUIET],
    "hexapod_payload_pareto": [
        "pm-optimize",
        "problems/hexapod_payload.yaml",
        *("--pareto", "precision,compliance", "--points", "12"),
        "--no-plots",
        *QUIET,
    ],
    "rus_hexapod": ["pm-optimize", "problems/rus_hexapod.yaml", "--no-plots", *QUIET],
    "rus_hexapod_workspace": ["pm-optimize", "problems/rus_hexapod_workspace.yaml", "--no-plots", *QUIET],
    "delta_workspace": ["pm-optimize", "problems/delta_workspace.yaml", "--no-plots", *QUIET],
    "prs3": ["pm-optimize", "problems/prs3.yaml", "--no-plots", *QUIET],
    "planar_3rrr": ["pm-optimize", "problems/planar_3rrr.yaml", "--no-plots", *QUIET],
    "planar_3rpr": ["pm-optimize", "problems/planar_3rpr.yaml", "--no-plots", *QUIET],
    "delta": ["pm-optimize", "problems/delta.yaml", "--no-plots", *QUIET],
    "hexapod_calibration": [
        "pm-calibrate",
        "problems/hexapod_calibration.yaml",
        "problems/hexapod_calibration_measurements.csv",
        *("--select-poses", "50"),
    ],
}


def command(folder: str) -> list:
    program, *args = RUNS[folder]
    return [str(BIN / program), *args, "-o", f"results/{folder}"]


def main(argv=None) -> int:
    folders = list(argv if argv is not None else sys.argv[1:]) or list(RUNS)
    unknown = [f for f in folders if f not in RUNS]
    if unknown:
        print(f"regenerate_results: unknown folder {', '.join(unknown)}; one of {', '.join(RUNS)}", file=sys.stderr)
        return 2
    for folder in folders:
        cmd = command(folder)
        print("$", " ".join(cmd[:1] + cmd[1:]).replace(str(BIN) + "/", ".venv/bin/"), flush=True)
        code = subprocess.run(cmd, cwd=ROOT).returncode
        if code not in (0, 1):  # 1: not converged, written all the same (the README's exit codes)
            print(f"regenerate_results: {folder}: exit {code}", file=sys.stderr)
            return code
    return 0


if __name__ == "__main__":
    sys.exit(main())
