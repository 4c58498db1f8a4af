"""End-to-end benchmarks: ``pm-optimize`` as a user runs it, process start to files written.

Each row runs the CLI in a fresh process (``python -m casadi_pm.cli.optimize``) on a problem file
and says what the problem includes: the shipped problems are run AS SHIPPED (every
constraint they have); a variant derived from one (``extends:`` the shipped file, only the
named keys changed, written in a temporary folder) says what it changes, and the stripped
workspace (benchmarks/workspace_base.yaml: no joint cones, no leg clearance) is a row of
its own, named so.  The previous main is measured in the same run, from a temporary git
worktree of ``--previous REF`` (its own code, the same interpreter and packages), so the
ratios compare like with like.  Peak memory is the child's maximum resident set size;
iterations, status and objective are result.json's ``solver.iterations``,
``solver.status`` and ``objective.final``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Optional

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "problems" / "hexapod_workspace.yaml"
STRIPPED = ROOT / "benchmarks" / "workspace_base.yaml"  # fixed: the previous main must accept it
H811_M = ROOT / "tests" / "problems" / "h811_m.yaml"
H811_MM = ROOT / "tests" / "problems" / "h811_mm.yaml"
PAPER_RUNS = 5
PREVIOUS_TIMEOUT = 300.0  # s: a previous-main run longer than this is killed and said so
REPEAT_OVER = 60.0  # s: a previous-main first (compiling) run longer than this is the row, not repeated
NO_BOX = "previous main: no workspace.box (new in this tree)"
NOT_RUN_SLOW = "previous main: not run (took > 900 s in issue 21)"
H811_ORIENTATIONS = (
    "[[0, 0, 0], [0.1745, 0, 0], [-0.1745, 0, 0], [0, 0.1745, 0], [0, -0.1745, 0], [0, 0, 0.1745], [0, 0, -0.1745]]"
)
H811_DEGREES = "[[0, 0, 0], [10, 0, 0], [-10, 0, 0], [0, 10, 0], [0, -10, 0], [0, 0, 10], [0, 0, -10]]"
# h811's design variables in order: platform_radius is a length (mm = 1000 m), the spacings angles
H811_MM_SCALE = {"platform_radius": 1000.0, "base_spacing": 1.0, "platform_spacing": 1.0}


class Run(NamedTuple):
    wall: float
    rss_mb: float
    data: Optional[dict]  # result.json, None when none was written
    code: int  # exit code; negative: killed by that signal
    err: str  # the end of stderr
    timed_out: bool


@dataclass
class Case:
    label: str
    includes: str
    problem: Path
    previous: Optional[str] = None  # None: measure the previous main too; else why not
    extra: tuple = ("--no-plots",)
    timeout: float = 900.0


def variant(folder: Path, base: Path, name: str, workspace: str) -> Path:
    """A problem file that ``extends:`` ``base`` with only its ``workspace:`` section replaced."""
    path = folder / f"{name}.yaml"
    path.write_text(f"extends: {base}\nname: {name}\nworkspace:\n{workspace}")
    return path


def grid(n: tuple, euler="  euler: [0, 0, 0]\n") -> str:
    """The shipped workspace box (x, y +-0.2 m, z 1.0..1.3 m) as an n[0] x n[1] x n[2] grid."""
    return f"  grid: {{x: [-0.2, 0.2, {n[0]}], y: [-0.2, 0.2, {n[1]}], z: [1.0, 1.3, {n[2]}]}}\n{euler}"


def orientation_grid() -> str:
    """27 orientations: each Euler angle in {-0.15, 0, 0.15} rad."""
    e = (-0.15, 0.0, 0.15)
    return "  orientations:\n" + "".join(f"    - [{a}, {b}, {c}]\n" for a in e for b in e for c in e)


def box(angles: float = 0.0) -> str:
    """The shipped workspace's range as a continuous box (workspace.box), with every Euler
    angle in [-angles, angles] rad when ``angles`` is given."""
    turn = f", phi: [-{angles}, {angles}], psi: [-{angles}, {angles}], theta: [-{angles}, {angles}]" if angles else ""
    return f"  box: {{x: [-0.2, 0.2], y: [-0.2, 0.2], z: [1.0, 1.3]{turn}}}\n"


def small_orientation_grid() -> str:
    """27 orientations: each Euler angle in {-0.05, 0, 0.05} rad."""
    e = (-0.05, 0.0, 0.05)
    return "  orientations:\n" + "".join(f"    - [{a}, {b}, {c}]\n" for a in e for b in e for c in e)


# The measured process is started by this small launcher, not forked from the benchmark
# itself: a child's ru_maxrss counts the pages of the process it was forked from (the
# benchmark, ~110 MB by then), so every run would read at least that much.
LAUNCHER = (
    "import os, sys, time\n"
    "t = time.perf_counter()\n"
    "pid = os.posix_spawn(sys.argv[2], sys.argv[2:], os.environ)\n"
    "_, status, usage = os.wait4(pid, 0)\n"
    "wall = time.perf_counter() - t\n"
    "open(sys.argv[1], 'w').write(f'{wall} {usage.ru_maxrss} {os.waitstatus_to_exitcode(status)}')\n"
)


def run_cli(code_root: Path, problem: Path, outdir: Path, cache: Path, extra=(), timeout=1800.0) -> Run:
    """One CLI run: wall from spawn to exit and peak RSS (the largest of the CLI process and
    the processes it waited for: figure workers, the compiler), both measured by the
    launcher.  A run still going after ``timeout`` s is killed (``timed_out``)."""
    env = dict(os.environ, PYTHONPATH=str(code_root), CASADI_PM_CACHE=str(cache))
    cmd = [sys.executable, "-m", "casadi_pm.cli.optimize", str(problem), "-o", str(outdir), "--quiet", *extra]
    shutil.rmtree(outdir, ignore_errors=True)
    timed_out = threading.Event()
    with tempfile.TemporaryFile() as err, tempfile.TemporaryDirectory() as scratch:
        report = Path(scratch) / "usage"
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-S", "-c", LAUNCHER, str(report), *cmd],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=err,
            cwd=code_root,
            start_new_session=True,  # its own process group: a timeout kills the CLI and its children
        )

        def kill():
            timed_out.set()
            os.killpg(proc.pid, signal.SIGKILL)

        killer = threading.Timer(timeout, kill)
        killer.start()
        try:
            proc.wait()
        finally:
            killer.cancel()
        outer = time.perf_counter() - t0
        err.seek(0)
        tail = err.read().decode(errors="replace")[-2000:]
        if report.exists():
            wall_s, rss_kb, code_s = report.read_text().split()
            wall, rss_mb, code = float(wall_s), int(rss_kb) / 1024, int(code_s)
        else:  # killed
            wall, rss_mb, code = outer, float("nan"), proc.returncode
    if code not in (0, 1, 2):
        print(f"{' '.join(cmd)}: exit {code}\n{tail}", file=sys.stderr)
    result = outdir / "result.json"
    data = json.loads(result.read_text()) if result.exists() and code in (0, 1) else None
    return Run(wall, rss_mb, data, code, tail, timed_out.is_set())


def median_run(runs):
    """The run of median wall time among ``runs``."""
    return sorted(runs, key=lambda r: r.wall)[len(runs) // 2]


def compile_bytecode(code_root: Path) -> None:
    """Byte-compile ``code_root``'s package, as ``pip install`` does: with
    PYTHONDONTWRITEBYTECODE set, a PYTHONPATH checkout would otherwise compile ~60 modules
    from source on every run (~0.1 s)."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(code_root / "casadi_pm")], check=False)


def previous_worktree(ref: str, folder: Path):
    """A worktree of ``ref`` (None if git cannot make one)."""
    target = folder / "previous"
    proc = subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(target), ref], capture_output=True, text=True
    )
    return target if proc.returncode == 0 else None


def drop_worktree(path):
    if path is not None:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(path)], capture_output=True)


def fmt(s):
    return "-" if s is None else (f"{s * 1e3:.0f} ms" if s < 1 else f"{s:.2f} s")


def first_line(text: str, limit=110) -> str:
    """The last error line of stderr, shortened for a table cell (no '|')."""
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    line = (lines[-1] if lines else "").replace("|", "/")
    return line if len(line) <= limit else line[: limit - 3] + "..."


def cells(r: Optional[Run], why_not: Optional[str] = None) -> list:
    """wall (exit), peak RSS, iterations, status, objective, IPOPT wall of one run."""
    if r is None:
        return [why_not or "not run", "", "", "", "", ""]
    if r.timed_out:
        return [f"killed at {fmt(r.wall)} (timeout)", "-", "-", "did not finish", "-", "-"]
    wall = f"{fmt(r.wall)} (exit {r.code})"
    if r.data is None:
        return [wall, f"{r.rss_mb:.0f} MB", "-", f"refused: {first_line(r.err)}" if r.code else "-", "-", "-"]
    solver, objective = r.data.get("solver"), r.data["objective"]
    final = objective.get("final", objective.get("initial"))
    return [
        wall,
        f"{r.rss_mb:.0f} MB",
        "-" if solver is None else str(solver["iterations"]),
        "-" if solver is None else solver["status"],
        "-" if final is None else f"{final:.6f}",
        "-" if solver is None else fmt(solver["wall_s"]),
    ]


def rows_for(case: Case, now: Run, before: Optional[Run], measured_previous: bool) -> list:
    """Table rows: this tree, the previous main, ratio."""
    out = [[case.label, case.includes, "this tree", *cells(now)]]
    if not measured_previous:
        return out
    out.append([case.label, case.includes, "previous main", *cells(before, case.previous)])
    if before is not None and not before.timed_out and now.wall > 0:
        out.append(
            [case.label, "ratio previous / now (wall)", "", f"{before.wall / now.wall:.1f}x", "", "", "", "", ""]
        )
    elif before is not None and before.timed_out:
        out.append(
            [case.label, "ratio previous / now (wall)", "", f"> {before.wall / now.wall:.0f}x", "", "", "", "", ""]
        )
    return out


def same_design(m: Optional[Run], mm: Optional[Run]) -> list:
    """A row comparing the h811 designs in m and mm (target: same to 1e-6 relative,
    iterations within 10 %)."""
    if m is None or mm is None or m.data is None or mm.data is None:
        return ["-", "", "", "", "", ""]
    dm, dmm = m.data["design"]["final"], mm.data["design"]["final"]
    rel = max(abs(dmm[k] / H811_MM_SCALE[k] - dm[k]) / max(abs(dm[k]), 1e-300) for k in dm)
    im, imm = m.data["solver"]["iterations"], mm.data["solver"]["iterations"]
    within = abs(imm - im) <= 0.1 * max(im, imm)
    return [
        f"design differs by {rel:.1e} relative ({'<=' if rel <= 1e-6 else '>'} 1e-6)",
        "",
        f"{im} vs {imm} ({'within' if within else 'NOT within'} 10 %)",
        "",
        "",
        "",
    ]


def cases(tmp: Path, quick: bool) -> list:
    """The problems of the end-to-end table (quick: the shipped 100-pose workspace, h811 and
    the refusals; the large workspaces only in the full run)."""
    ws = "hexapod_workspace.yaml AS SHIPPED: strokes, interference rule, joint cones 40 deg, leg clearance"
    out = [
        Case("problems/hexapod_workspace.yaml (100 poses)", ws, SHIPPED),
        Case(
            "tests/problems/h811_m.yaml (189 poses, metres)",
            "as shipped: strokes, interference, joint cones 45 deg, leg clearance",
            H811_M,
        ),
        Case(
            "tests/problems/h811_mm.yaml (189 poses, millimetres)",
            "as shipped: h811_m.yaml with every length x 1000",
            H811_MM,
        ),
        Case(
            "h811 unreachable: h811_m.yaml with the workspace 50 mm higher (z 128.5..141.5 mm)",
            "time to the refusal (target: exit 2 before anything is compiled)",
            variant(
                tmp,
                H811_M,
                "h811_unreachable",
                "  grid: {x: [-0.017, 0.017, 3], y: [-0.017, 0.017, 3], z: [0.1285, 0.1415, 3]}\n"
                f"  orientations: {H811_ORIENTATIONS}\n",
            ),
        ),
        Case(
            "h811 degrees in a radian file: h811_m.yaml with its orientations written as 10 (deg) for 0.1745 (rad)",
            "time to the refusal (target: exit 2)",
            variant(
                tmp,
                H811_M,
                "h811_degrees",
                "  grid: {x: [-0.017, 0.017, 3], y: [-0.017, 0.017, 3], z: [0.0785, 0.0915, 3]}\n"
                f"  orientations: {H811_DEGREES}\n",
            ),
        ),
    ]
    if quick:  # the previous main only on the paper example and the shipped workspace (it needs minutes on h811)
        return [out[0]] + [dataclasses.replace(c, previous="previous main: not run in --quick") for c in out[1:]]
    return out + [
        Case(
            "hexapod_workspace on a 10x10x10 grid (1000 poses)",
            "the shipped file, only the grid changed: strokes, interference, joint cones, leg clearance "
            "(target <= 10 s, <= 400 MB)",
            variant(tmp, SHIPPED, "workspace_1000_shipped", grid((10, 10, 10))),
            previous=NOT_RUN_SLOW,
        ),
        Case(
            "stripped: no cones, no clearance - benchmarks/workspace_base.yaml on a 10x10x10 grid (1000 poses)",
            "strokes and interference only (the shipped file before cones and clearance, start 0.5/0.3/0.3)",
            variant(tmp, STRIPPED, "workspace_1000_stripped", grid((10, 10, 10))),
        ),
        Case(
            "orientation workspace: hexapod_workspace, 3x3x3 grid x 27 orientations (729 poses)",
            "the shipped file, only the workspace changed (each Euler angle in {-0.15, 0, 0.15} rad): "
            "strokes, interference, joint cones, leg clearance (target <= 60 s, <= 1.5 GB, converged)",
            variant(tmp, SHIPPED, "workspace_729_orientations", grid((3, 3, 3), orientation_grid())),
            previous=NOT_RUN_SLOW,
        ),
        Case(
            "continuous workspace: hexapod_workspace as a box (x, y +-0.2 m, z 1.0..1.3 m)",
            "the shipped file, only the workspace changed to workspace.box: strokes, interference, joint cones, "
            "leg clearance; semi-infinite exchange (compare the 10x10x10 grid row)",
            variant(tmp, SHIPPED, "workspace_box", box()),
            previous=NO_BOX,
        ),
        Case(
            "continuous workspace with orientations: the box above, every Euler angle in [-0.05, 0.05] rad",
            "as the row above, a 6-D box (65 start poses: centre and corners)",
            variant(tmp, SHIPPED, "workspace_box_6d", box(0.05)),
            previous=NO_BOX,
        ),
        Case(
            "the same region as a grid: 5x5x4 points x 27 orientations in {-0.05, 0, 0.05} rad (2700 poses)",
            "the shipped file, only the workspace changed: strokes, interference, joint cones, leg clearance",
            variant(tmp, SHIPPED, "workspace_2700_orientations", grid((5, 5, 4), small_orientation_grid())),
            previous=NOT_RUN_SLOW,
        ),
    ]


def end_to_end(previous_ref: str, quick: bool) -> list:
    """Rows of the end-to-end table."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="casadi_pm_bench_") as tmp_name:
        tmp = Path(tmp_name)
        prev = previous_worktree(previous_ref, tmp) if previous_ref else None
        try:
            cache_now, cache_prev = tmp / "cache_now", tmp / "cache_prev"
            paper = ROOT / "problems" / "paper_example.yaml"
            # warm the caches (kinematics libraries), then measure the warm runs, alternated
            for root, cache in ((ROOT, cache_now), (prev, cache_prev)):
                if root is not None:
                    compile_bytecode(root)
                    run_cli(root, paper, tmp / "warm", cache)
            runs = 2 if quick else PAPER_RUNS
            now_runs, prev_runs = [], []
            for _ in range(runs):
                now_runs.append(run_cli(ROOT, paper, tmp / "p_now", cache_now))
                if prev is not None:
                    prev_runs.append(run_cli(prev, paper, tmp / "p_prev", cache_prev))
            paper_case = Case(
                f"problems/paper_example.yaml, default outputs (PNGs); median of {runs} runs",
                "as shipped, end to end, warm cache",
                paper,
            )
            rows += rows_for(
                paper_case, median_run(now_runs), median_run(prev_runs) if prev_runs else None, prev is not None
            )
            measured: dict = {}
            for k, case in enumerate(cases(tmp, quick)):
                # the first run compiles what the cache lacks (pose blocks): reported below; the second is the row
                cold = run_cli(ROOT, case.problem, tmp / f"cold_{k}", cache_now, case.extra, case.timeout)
                now = cold if cold.timed_out else run_cli(ROOT, case.problem, tmp / f"now_{k}", cache_now, case.extra)
                before = None
                if prev is not None and case.previous is None:
                    first = run_cli(prev, case.problem, tmp / f"pw_{k}", cache_prev, case.extra, PREVIOUS_TIMEOUT)
                    # a refusal, or a first run over REPEAT_OVER s, is not repeated (the row says so)
                    once = first.timed_out or first.code == 2 or first.wall > REPEAT_OVER
                    before = (
                        first
                        if once
                        else run_cli(prev, case.problem, tmp / f"prev_{k}", cache_prev, case.extra, PREVIOUS_TIMEOUT)
                    )
                    if once and first.code != 2:
                        case = dataclasses.replace(
                            case,
                            includes=case.includes
                            + f"; previous main: one run (> {REPEAT_OVER:.0f} s), compile included",
                        )
                measured[case.problem] = (now, before)
                rows += rows_for(case, now, before, prev is not None)
                if cold is not now and cold.data is not None:
                    rows.append(
                        [
                            case.label,
                            "first run of this file in this run (compiles what the cache lacks)",
                            "this tree",
                            *cells(cold),
                        ]
                    )
            for tag, pick in (("this tree", 0), ("previous main", 1)):
                m, mm = measured[H811_M][pick], measured[H811_MM][pick]
                if m is not None or mm is not None:
                    rows.append(["h811: m against mm", "target: same design to 1e-6, iterations within 10 %", tag,
                                 *same_design(m, mm)])  # fmt: skip
        finally:
            drop_worktree(prev)
            shutil.rmtree(tmp, ignore_errors=True)
    return rows


HEADER = ["what", "includes", "code", "wall (exit code)", "peak RSS", "IPOPT iterations", "status", "objective",
          "IPOPT wall"]  # fmt: skip
