"""Benchmarks for casadi_pm (not tests): prints a table and writes results/benchmarks.md.

    .venv/bin/python benchmarks/run.py [--quick]

Every ratio is measured in this one run.  Medians over repeats.  Per-pose times of the
CasADi paths are measured on batches (Function.map) because one Python call of a CasADi
Function costs ~30 us by itself.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import signal
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import numpy_baseline as base  # noqa: E402
from end_to_end import HEADER, PREVIOUS_TIMEOUT, SHIPPED, STRIPPED, end_to_end  # noqa: E402
from homotopy_speed import homotopy_rows  # noqa: E402
from kinematics_speed import kinematics_rows  # noqa: E402
from search_vs_local import TITLE as SEARCH_TITLE  # noqa: E402
from search_vs_local import markdown as search_markdown  # noqa: E402
from search_vs_local import search_rows  # noqa: E402

from casadi_pm.codegen.cache import compile_functions  # noqa: E402
from casadi_pm.design.nlp import DesignNLP  # noqa: E402
from casadi_pm.model import build_model, dh  # noqa: E402
from casadi_pm.model.kinematic_model import loop_residual  # noqa: E402
from casadi_pm.numeric.analysis import Analyzer  # noqa: E402
from casadi_pm.numeric.evaluate import NumericFunction  # noqa: E402
from casadi_pm.numeric.kinematics import Kinematics  # noqa: E402
from casadi_pm.spec import load_problem  # noqa: E402
from casadi_pm.spec.expr import resolve_all  # noqa: E402
from casadi_pm.spec.schema import ActuatorPose  # noqa: E402
from casadi_pm.spec.workspace import workspace  # noqa: E402


def median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def fmt_t(s):
    if s < 1e-3:
        return f"{s * 1e6:.2f} us"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def table(title, header, rows):
    out = [f"### {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def pack(nlp, kin, p0, confs):
    return nlp.pack(p0, confs, [kin.sensitivity(c.theta, c.q, p0) for c in confs])


def solve_nlp(problem, an, p0, confs, codegen):
    nlp = DesignNLP(problem, an.functions, codegen=codegen)
    sol = nlp.solve(pack(nlp, an.kin, p0, confs), quiet=True)  # confs: analysed configurations
    return nlp, sol


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repeats, fewer poses, no large workspaces")
    ap.add_argument(
        "--end-to-end-only", action="store_true", help="only the end-to-end table (pm-optimize in fresh processes)"
    )
    ap.add_argument(
        "--previous",
        default="5554a0c",
        metavar="REF",
        help="git ref of the previous main, measured side by side (default: 5554a0c, the last landed main; '' = none)",
    )
    ap.add_argument(
        "--search-previous",
        default="",
        metavar="REF",
        help="git ref whose local solve and search the search table measures in the same rounds (default: none)",
    )
    ap.add_argument(
        "--search-only",
        action="store_true",
        help="only the search-against-one-solve table, put in place of its section in results/benchmarks.md",
    )
    args = ap.parse_args()
    if args.search_only:
        replace_section(SEARCH_TITLE, search_markdown(*search_rows(2 if args.quick else 3, args.search_previous)))
        return
    # a TERM (timeout, kill PID) unwinds like Ctrl-C: the previous main's temporary worktree is removed
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    started = time.strftime("%Y-%m-%d %H:%M %Z")
    load_start = os.getloadavg()  # said in the header: other work on the cores shifts absolute times
    rep = 3 if args.quick else 7
    batch = 1000
    sections = [
        table(
            f"End to end: `pm-optimize --quiet --no-plots` in a fresh process (the paper example with its PNGs), "
            f"process start to files written, warm kinematics cache (previous main = {args.previous or 'not measured'}"
            f", same interpreter, from a temporary git worktree; a previous-main run is killed after "
            f"{PREVIOUS_TIMEOUT:.0f} s; iterations, status, objective and IPOPT wall from result.json)",
            HEADER,
            end_to_end(args.previous, args.quick),
        )
    ]
    sections.append(search_markdown(*search_rows(2 if args.quick else 3, args.search_previous)))
    if args.end_to_end_only:
        write(args, started, load_start, rep, sections)
        return
    sections.append(
        table(
            "Kinematics per pose, batch of 1000 via Function.map (CPU-time medians; structured = the loop-structured "
            "Newton step and sensitivity of model/block_solve.py, dense = ca.solve(J, F, 'qr') without the loop "
            "structure; previous main = e5c3ac2's construction)",
            ["path", "FK per pose", "Jacobian per pose", "notes"],
            kinematics_rows(args.quick),
        )
    )
    prob = load_problem(ROOT / "problems" / "paper_example_no_interference.yaml")
    an = Analyzer(prob)
    kin_c = an.kin
    kin_vm = Kinematics(an.functions, codegen=False)
    p0 = np.asarray(prob.design_initial)
    conf = an.analyze_design(p0)[0].configuration
    rng = np.random.default_rng(0)

    # ---------------- per-pose FK (warm start from a nearby pose) and Jacobian
    dq = rng.uniform(-0.01, 0.01, (6, batch))
    qs = conf.q[:, None] + dq
    th0 = np.tile(conf.theta[:, None], (1, batch))
    pp = np.tile(p0[:, None], (1, batch))
    rows = []
    res = {}
    for tag, kin in (("generated C", kin_c), ("CasADi VM (MX/SX)", kin_vm)):
        fk_map = NumericFunction(kin.evaluators["fk_newton"].map(batch))
        jac_map = NumericFunction(kin.evaluators["platform_jacobian"].map(batch))
        out = fk_map(th0, qs, pp)
        worst = float(np.max(out[1]))
        t_fk = median_time(lambda: fk_map(th0, qs, pp), rep) / batch
        t_jac = median_time(lambda: jac_map(out[0], qs, pp), rep) / batch
        res[tag] = (t_fk, t_jac)
        rows.append([tag, fmt_t(t_fk), f"{worst:.1e}", fmt_t(t_jac)])
    m = 40
    fk_np = median_time(lambda: [base.fk(qs[:, k], p0, conf.theta) for k in range(m)], max(1, rep // 2)) / m
    worst_np = max(np.max(np.abs(base.residual(base.fk(qs[:, k], p0, conf.theta)[0], qs[:, k], p0))) for k in range(m))
    m2 = 5
    jac_np = median_time(lambda: [base.position_jacobian(qs[:, k], p0, conf.theta) for k in range(m2)], 1) / m2
    rows.append(["NumPy + scipy fsolve (FD Jacobian: 12 FK solves)", fmt_t(fk_np), f"{worst_np:.1e}", fmt_t(jac_np)])
    c_fk, c_jac = res["generated C"]
    rows.append(["ratio NumPy/C", f"{fk_np / c_fk:.0f}x", "", f"{jac_np / c_jac:.0f}x"])
    rows.append(
        ["ratio VM/C", f"{res['CasADi VM (MX/SX)'][0] / c_fk:.1f}x", "", f"{res['CasADi VM (MX/SX)'][1] / c_jac:.1f}x"]
    )
    sections.append(
        table(
            f"Per pose (batch of {batch} poses within +-0.01 of the paper's q; "
            f"targets: FK <= 20 us, Jacobian <= 5 us in C)",
            ["path", "FK warm start", "max closure residual", "platform Jacobian 6x6"],
            rows,
        )
    )

    # ---------------- full optimisation of the paper example (no interference: the baseline has none)
    thetas = [conf]
    rows = []
    t_c = median_time(lambda: solve_nlp(prob, an, p0, thetas, True), rep)
    nlp, sol_c = solve_nlp(prob, an, p0, thetas, True)
    obj_c = float(np.max(np.abs(np.asarray(nlp.entries_fn(sol_c.x)))))
    bounds = [(d.lower, d.upper) for d in prob.design]
    t0 = time.perf_counter()
    sp = base.optimise(conf.q, p0, conf.theta, bounds)
    t_sp = time.perf_counter() - t0
    rows.append(
        [
            "casadi_pm, one pose: expanded SX NLP, exact Hessian by nlpsol",
            fmt_t(t_c),
            sol_c.iterations,
            f"{obj_c:.9f}",
            ", ".join(f"{v:.6f}" for v in sol_c.design),
        ]
    )
    rows.append(
        [
            f"SciPy SLSQP (epigraph) + FD gradients + fsolve FK ({sp.message})",
            fmt_t(t_sp),
            sp.nit,
            f"{sp.objective:.9f}",
            ", ".join(f"{v:.6f}" for v in sp.design),
        ]
    )
    same = abs(sp.objective - obj_c) < 1e-6
    rows.append(
        [
            "ratio SciPy / casadi_pm",
            f"{t_sp / t_c:.0f}x",
            "",
            "same optimum to 1e-6: " + ("yes" if same else f"no (differs by {sp.objective - obj_c:.2e})"),
            "",
        ]
    )
    sections.append(
        table(
            "Design optimisation of the paper's example (build + solve from the analysed initial "
            "configuration; target >= 20x faster than SciPy to the same optimum)",
            ["path", "wall", "iterations", "max abs dP/dq", "design (a_1,12, alpha_16, alpha_1,12)"],
            rows,
        )
    )

    # ---------------- growth with the number of poses
    rows = []
    counts = [1, 10] if args.quick else [1, 10, 100]
    for k_poses in counts:
        qk = [tuple(conf.q)] + [tuple(conf.q + rng.uniform(-0.05, 0.05, 6)) for _ in range(k_poses - 1)]
        pk = dataclasses.replace(prob, poses=tuple(ActuatorPose(q) for q in qk))
        ths = [kin_c.continuation(q, p0, conf.theta, conf.q, steps=3) for q in qk]
        t0 = time.perf_counter()
        nlp_k = DesignNLP(pk, an.functions)
        x0 = pack(nlp_k, kin_c, p0, ths)
        t_build = time.perf_counter() - t0
        sol_k = nlp_k.solve(x0, quiet=True)
        mode = "pose blocks, assembled derivatives" if nlp_k.assembled else "SX (expanded)"
        rows.append(
            [
                k_poses,
                mode,
                nlp_k.x.numel(),
                fmt_t(t_build),
                fmt_t(sol_k.wall_s),
                sol_k.iterations,
                fmt_t(sol_k.wall_s / max(sol_k.iterations, 1)),
                sol_k.status,
                f"{sol_k.t:.6f}",
            ]
        )
    sections.append(
        table(
            "Optimisation cost against the number of poses (DH model of the paper; poses within "
            "+-0.05 of the paper's q; build = NLP transcription + pack, one phase)",
            [
                "poses",
                "NLP graph",
                "variables",
                "build (Python + nlpsol)",
                "IPOPT wall",
                "iterations",
                "per iteration",
                "status",
                "objective",
            ],
            rows,
        )
    )

    # ---------------- whole-workspace hexapod design: growth with the number of platform poses
    sections.append(
        workspace_scaling(
            [(SHIPPED, (5, 2, 1)), (SHIPPED, (5, 5, 4)), (STRIPPED, (5, 2, 1)), (STRIPPED, (5, 5, 4))]
            + ([] if args.quick else [(STRIPPED, (10, 10, 10))])
        )
    )
    sections.append(block_threads((5, 5, 4) if args.quick else (10, 10, 10), rep=1 if args.quick else 3))

    sections.append(homotopy_table(args.quick))

    # ---------------- the paper's simplified 3x4 product (section 2.2)
    sections.append(compact_vs_full(prob, rep))

    write(args, started, load_start, rep, sections)


def write(args, started, load_start, rep, sections):
    """Print the tables and write results/benchmarks.md, with a header naming the run."""
    flags = (" --quick" if args.quick else "") + (" --end-to-end-only" if args.end_to_end_only else "")
    head = (
        f"# Benchmarks\n\nRun of {started}: `.venv/bin/python benchmarks/run.py{flags}` on "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, CasADi "
        f"{ca.__version__}, NumPy {np.__version__}; previous main measured side by side: "
        f"{args.previous or 'none'}; medians of {rep} runs; load average (1 min) "
        f"{load_start[0]:.2f} at the start, {os.getloadavg()[0]:.2f} at the end ({os.cpu_count()} cores, shared "
        f"with other work: absolute times drift, the ratios of one run are what compares).\n\n"
        "Problems are run as shipped unless the row says what it changes; `stripped` rows are "
        "benchmarks/workspace_base.yaml, the workspace problem without joint cones and leg clearance.\n\n"
    )
    if args.end_to_end_only:
        head += "Only the end-to-end table was run (`--end-to-end-only`).\n\n"
    text = head + "\n".join(sections)
    print(text)
    out = ROOT / "results" / "benchmarks.md"
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text(text)
    tmp.replace(out)


def replace_section(title: str, section: str) -> None:
    """``section`` (a ``### title`` table) in place of the section of that title in
    results/benchmarks.md, else after the first table; the other tables stay as they were
    (the section says its own run and load)."""
    out = ROOT / "results" / "benchmarks.md"
    text = out.read_text()
    head = f"### {title}"
    print(section)
    if head in text:
        start = text.index(head)
        nxt = [i for i in (text.find("\n### ", start + 1), text.find("\n## ", start + 1)) if i >= 0]
        end = min(nxt) + 1 if nxt else len(text)
        text = text[:start] + section + "\n" + text[end:]
    else:
        first = text.index("\n### ") + 1
        nxt = [i for i in (text.find("\n### ", first + 1), text.find("\n## ", first + 1)) if i >= 0]
        at = min(nxt) + 1 if nxt else len(text)
        text = text[:at] + section + "\n" + text[at:]
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text(text)
    tmp.replace(out)


def workspace_scaling(cases):
    """(problem file, grid) pairs: the file with its grid resized, one NLP over every pose
    (no exchange): analysis (IK), NLP, IPOPT."""
    rows = []
    for path, (nx, ny, nz) in cases:
        base_problem = load_problem(path)
        targets = workspace(
            {"grid": {"x": [-0.2, 0.2, nx], "y": [-0.2, 0.2, ny], "z": [1.0, 1.3, nz]}, "euler": [0, 0, 0]}, "hexapod"
        )
        prob = dataclasses.replace(base_problem, poses=targets)
        an = Analyzer(prob)
        p0 = np.asarray(prob.design_initial)
        t0 = time.perf_counter()
        poses = an.analyze_design(p0)
        t_ik = time.perf_counter() - t0
        t0 = time.perf_counter()
        nlp = DesignNLP(prob, an.functions)
        x0 = pack(nlp, an.kin, p0, [pa.configuration for pa in poses])
        t_build = time.perf_counter() - t0
        sol = nlp.solve(x0, quiet=True)
        rows.append(
            [
                "shipped: strokes, interference, cones, clearance"
                if path == SHIPPED
                else "stripped: no cones, no clearance",
                len(targets),
                nlp.x.numel(),
                nlp.g.numel(),
                fmt_t(t_ik),
                fmt_t(t_build),
                fmt_t(sol.wall_s),
                sol.iterations,
                fmt_t(sol.wall_s / max(sol.iterations, 1)),
                fmt_t(sol.wall_s / max(sol.iterations, 1) / len(targets)),
                sol.status,
                f"{sol.t:.6f}",
            ]
        )
    return table(
        "Whole-workspace hexapod design, phase by phase, one NLP over every pose (no exchange; in process): "
        "problems/hexapod_workspace.yaml as shipped and the stripped benchmarks/workspace_base.yaml, grid resized; "
        "pose blocks compiled, every constraint of the file at every pose",
        [
            "problem",
            "poses",
            "variables",
            "constraints",
            "IK of all poses",
            "NLP build",
            "IPOPT wall",
            "iterations",
            "per iteration",
            "per iteration and pose",
            "status",
            "objective",
        ],
        rows,
    )


def homotopy_table(quick):
    return table(
        "Every forward-kinematics solution of one pose: the 40-path homotopy (numeric/homotopy.py, one "
        "solve_distance_fk call: all paths, retries included; target: under 0.2 s)",
        ["platforms", "wall median", "wall max", "CPU median", "outcome"],
        homotopy_rows(quick),
    )


def block_threads(grid, rep):
    """IPOPT on the workspace NLP with the pose blocks' Jacobian and Hessian mapped on one
    thread against two (casadi_pm.design.nlp._THREADS), alternated in one run."""
    import casadi_pm.design.nlp as nlp_module

    nx, ny, nz = grid
    base_problem = load_problem(STRIPPED)
    targets = workspace(
        {"grid": {"x": [-0.2, 0.2, nx], "y": [-0.2, 0.2, ny], "z": [1.0, 1.3, nz]}, "euler": [0, 0, 0]}, "hexapod"
    )
    prob = dataclasses.replace(base_problem, poses=targets)
    an = Analyzer(prob)
    p0 = np.asarray(prob.design_initial)
    confs = [pa.configuration for pa in an.analyze_design(p0)]
    default = dict(nlp_module._THREADS)
    walls: dict = {1: [], 2: []}
    result = {}
    try:
        for _ in range(rep):
            for threads in walls:
                nlp_module._THREADS = {"max_num_threads": threads}
                nlp = DesignNLP(prob, an.functions)
                sol = nlp.solve(pack(nlp, an.kin, p0, confs), quiet=True)
                walls[threads].append(sol.wall_s)
                result[threads] = (sol.iterations, sol.t)
    finally:
        nlp_module._THREADS = default
    rows = [
        [f"{threads} thread(s)", fmt_t(statistics.median(w)), result[threads][0], f"{result[threads][1]:.6f}"]
        for threads, w in walls.items()
    ]
    one, many = (statistics.median(w) for w in walls.values())
    rows.append(["ratio 1 thread / 2 threads", f"{one / many:.2f}x", "", ""])
    return table(
        f"Pose-block derivatives on one thread against two (stripped: no cones, no clearance - "
        f"benchmarks/workspace_base.yaml, {len(targets)}-pose grid, one NLP; IPOPT wall alone, median of {rep})",
        ["pose-block map", "IPOPT wall", "iterations", "objective"],
        rows,
    )


def count_ops(f):
    """Arithmetic operations of an SX Function (instructions other than inputs, outputs, constants)."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    ops = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op not in skip:
            ops[op] = ops.get(op, 0) + 1
    mul = ops.get(ca.OP_MUL, 0)
    add = ops.get(ca.OP_ADD, 0) + ops.get(ca.OP_SUB, 0)
    return sum(ops.values()), mul, add


def compact_vs_full(prob, rep):
    model_compact = build_model(prob)
    # the same closure from full 4x4 products
    th, q, p = model_compact.theta, model_compact.q, model_compact.p
    mech = prob.mechanism
    env = {n: th[i] for i, n in enumerate(prob.joints)}
    env.update({n: q[i] for i, n in enumerate(prob.actuators)})
    env.update({n: p[i] for i, n in enumerate(prob.design_names)})
    resolve_all(prob.parameters, env)
    full = {
        k: dh.dh_matrix(*(getattr(mm, f).build(env) for f in ("theta", "s", "a", "alpha")))
        for k, mm in mech.matrices.items()
    }
    res_full = ca.vertcat(*(loop_residual(dh.chain_full([full[k] for k in loop])[1:, :]) for loop in mech.loops))
    f_full = ca.Function("closure_full4x4", [th, q, p], [res_full])
    f_comp = ca.Function("closure_compact3x4", [th, q, p], [model_compact.closure])
    rows = []
    n_full, m_full, a_full = count_ops(f_full)
    n_comp, m_comp, a_comp = count_ops(f_comp)
    rows.append(
        [
            "CasADi SX closure: operations (mul, add)",
            f"{n_full} ({m_full}, {a_full})",
            f"{n_comp} ({m_comp}, {a_comp})",
            f"{100 * (1 - n_comp / n_full):.1f} %",
        ]
    )
    batch = 2000
    rng = np.random.default_rng(1)
    args = [
        rng.uniform(-3, 3, (th.numel(), batch)),
        rng.uniform(1, 3, (q.numel(), batch)),
        rng.uniform(-1, 1, (p.numel(), batch)),
    ]
    for tag, cg in (("CasADi VM", False), ("generated C", True)):
        times = []
        for f in (f_full, f_comp):
            g = (compile_functions([f]) or {f.name(): f})[f.name()] if cg else f
            num = NumericFunction(g.map(batch))
            times.append(median_time(lambda: num(*args), rep) / batch)
        rows.append(
            [
                f"{tag}: closure evaluation per pose",
                fmt_t(times[0]),
                fmt_t(times[1]),
                f"{100 * (1 - times[1] / times[0]):.1f} %",
            ]
        )
    # plain NumPy: a chain of 12 DH products, batched over many matrices
    nb = 20000
    mats = rng.normal(size=(12, nb, 4, 4))
    mats[:, :, 0, :] = [1, 0, 0, 0]

    def full_chain():
        out = mats[0]
        for k in range(1, 12):
            out = out @ mats[k]
        return out

    def compact_chain():
        t, r = mats[0][:, 1:, 0], mats[0][:, 1:, 1:]
        for k in range(1, 12):
            tk, rk = mats[k][:, 1:, 0], mats[k][:, 1:, 1:]
            t = t + np.einsum("nij,nj->ni", r, tk)
            r = r @ rk
        return t, r

    assert np.allclose(compact_chain()[1], full_chain()[:, 1:, 1:])
    t_full = median_time(full_chain, rep) / nb
    t_comp = median_time(compact_chain, rep) / nb
    rows.append(
        [
            "NumPy: 12-matrix chain per chain (batched)",
            fmt_t(t_full),
            fmt_t(t_comp),
            f"{100 * (1 - t_comp / t_full):.1f} %",
        ]
    )
    rows.append(["flop count of one product (hand count)", "112 (64 mul, 48 add)", "63 (36 mul, 27 add)", "43.8 %"])
    return table(
        "The paper's simplified 3x4 DH product against the full 4x4 (paper: about 45 % less time)",
        ["setting", "full 4x4", "compact 3x4", "saving"],
        rows,
    ) + (
        "\nIn CasADi SX the multiplications by the constant 0s and 1s of the first row are simplified away "
        "when the expression is built, so both forms give the same operation count: the paper's saving is "
        "already had by the symbolic framework, and timing differences between the two generated closures "
        "are ordering effects, not arithmetic.  In NumPy the compact rule costs more array operations per "
        "product (a matrix-vector and a matrix-matrix product instead of one batched 4x4 product), which "
        "outweighs its 44 % fewer flops.  The paper's 45 % matches the hand flop count only.\n"
    )


if __name__ == "__main__":
    main()
