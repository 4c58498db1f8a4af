"""End-to-end benchmarks: ``pm-optimize`` as a user runs it, process start to files written.

Each row runs the CLI in a fresh process (``python -m casadi_pm.cli``) and says what it
includes.  The previous main is measured in the same run, from a temporary git worktree
of ``--previous REF`` (its own code, the same interpreter and packages), so the ratios
compare like with like.  Peak memory is the child's maximum resident set size.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORKSPACE = ROOT / "benchmarks" / "workspace_base.yaml"  # fixed: the previous main must accept it
PAPER_RUNS = 5


def grid_problem(folder: Path, n: tuple) -> Path:
    """benchmarks/workspace_base.yaml with an nx x ny x nz grid (same box)."""
    path = folder / f"workspace_{n[0] * n[1] * n[2]}.yaml"
    path.write_text(
        f"extends: {WORKSPACE}\nname: workspace_{n[0] * n[1] * n[2]}\nworkspace:\n"
        f"  grid: {{x: [-0.2, 0.2, {n[0]}], y: [-0.2, 0.2, {n[1]}], z: [1.0, 1.3, {n[2]}]}}\n"
        f"  euler: [0, 0, 0]\n"
    )
    return path


def run_cli(code_root: Path, problem: Path, outdir: Path, cache: Path, extra=(), timeout=1800):
    """(wall s, peak RSS MB, result.json or None, return code) of one CLI run.  The peak
    is this child's (os.wait4): the largest of it and the processes it waited for (figure
    workers, the compiler).  A failed run's stderr is printed."""
    env = dict(os.environ, PYTHONPATH=str(code_root), CASADI_PM_CACHE=str(cache))
    cmd = [sys.executable, "-m", "casadi_pm.cli", str(problem), "-o", str(outdir), "--quiet", *extra]
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=err, cwd=code_root)
        killer = threading.Timer(timeout, proc.kill)
        killer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            killer.cancel()
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode not in (0, 1):
            err.seek(0)
            tail = err.read().decode(errors="replace")[-2000:]
            print(f"{' '.join(cmd)}: exit {proc.returncode}\n{tail}", file=sys.stderr)
    result = outdir / "result.json"
    data = json.loads(result.read_text()) if result.exists() else None
    return wall, usage.ru_maxrss / 1024, data, proc.returncode


def median_run(runs):
    """The run of median wall time among ``runs`` (each a run_cli tuple)."""
    return sorted(runs, key=lambda r: r[0])[len(runs) // 2]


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


def rows_for(label, includes, now, before):
    """Table rows: now, previous main, ratio."""

    def cell(r):
        if r is None:
            return ["not run", "", ""]
        wall, rss, data, code = r
        what = "-" if data is None else f"{data['objective'].get('final', data['objective'].get('initial')):.6f}"
        ipopt = "-" if data is None or "solver" not in data else fmt(data["solver"]["wall_s"])
        return [f"{fmt(wall)} (exit {code})", f"{rss:.0f} MB", f"{ipopt}; objective {what}"]

    out = [[label, includes, "this tree", *cell(now)]]
    if before is not None:
        out.append([label, includes, "previous main", *cell(before)])
        if now and before and before[0] > 0:
            out.append([label, "ratio previous / now", "", f"{before[0] / now[0]:.1f}x", "", ""])
    return out


def end_to_end(previous_ref: str, quick: bool) -> list:
    """Rows of the end-to-end table."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="casadi_pm_bench_") as tmp:
        tmp = Path(tmp)
        prev = previous_worktree(previous_ref, tmp) if previous_ref else None
        try:
            cache_now, cache_prev = tmp / "cache_now", tmp / "cache_prev"
            paper = ROOT / "problems" / "paper_example.yaml"
            # warm the caches (kinematics libraries), then measure the warm runs, alternated
            for root, cache in ((ROOT, cache_now), (prev, cache_prev)):
                if root is not None:
                    compile_bytecode(root)
                    run_cli(root, paper, tmp / "warm", cache)
            now_runs, prev_runs = [], []
            for _ in range(PAPER_RUNS):
                now_runs.append(run_cli(ROOT, paper, tmp / "p_now", cache_now))
                if prev is not None:
                    prev_runs.append(run_cli(prev, paper, tmp / "p_prev", cache_prev))
            rows += rows_for(
                f"paper example, pm-optimize, default outputs (PNGs); median of {PAPER_RUNS} runs",
                "end to end, warm cache",
                median_run(now_runs),
                median_run(prev_runs) if prev_runs else None,
            )
            sizes = [(10, 10, 10)] if quick else [(10, 10, 10), (25, 20, 20)]
            for n in sizes:
                k = n[0] * n[1] * n[2]
                problem = grid_problem(tmp, n)
                # a cold compile of the pose block is part of the first run: warm it first
                cold = run_cli(ROOT, problem, tmp / f"cold_{k}", tmp / f"cache_cold_{k}", ("--no-plots",))
                rows.append(
                    [
                        f"{k}-pose workspace",
                        "end to end, COLD cache (compiles kinematics and pose block)",
                        "this tree",
                        f"{fmt(cold[0])} (exit {cold[3]})",
                        f"{cold[1]:.0f} MB",
                        "",
                    ]
                )
                now = run_cli(ROOT, problem, tmp / f"w_now_{k}", tmp / f"cache_cold_{k}", ("--no-plots",))
                before = None
                if prev is not None and k <= 1000:  # the previous main needs ~100 s at 1000 poses; 10,000 infeasible
                    run_cli(prev, problem, tmp / "warm_prev", cache_prev, ("--no-plots",))
                    before = run_cli(prev, problem, tmp / f"w_prev_{k}", cache_prev, ("--no-plots",))
                rows += rows_for(f"{k}-pose workspace, --no-plots", "end to end, warm cache", now, before)
        finally:
            drop_worktree(prev)
            shutil.rmtree(tmp, ignore_errors=True)
    return rows
