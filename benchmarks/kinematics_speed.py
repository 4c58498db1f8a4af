"""Per-pose FK and platform Jacobian: the structured closure solve against the dense QR.

    .venv/bin/python benchmarks/kinematics_speed.py [--quick]

For the paper's DH model (problems/paper_example.yaml: 30 joints, 5 loops) and the hexapod
workspace model (benchmarks/workspace_base.yaml: 6 x 6 closure), per pose in a batch
(Function.map over poses within +-0.01 of an analysed q, warm start from the analysed
configuration): generated C with the present construction (``closure_step`` /
``closure_sensitivity`` of :mod:`casadi_pm.model.block_solve`), generated C with the previous
construction (CasADi's QR node, :func:`dense_functions` below), and CasADi's virtual machine
for both, and the closure evaluations alone (the same calls without any linear solve: what
no solver can go below).  All paths are timed round-robin in one run, so the ratios are
measured under the same load; per-pose times are medians of the repeats of process CPU
time (robust against other processes taking the cores; on an idle machine it equals the
wall clock, which the notes give too).  ``kinematics_rows`` is what ``benchmarks/run.py``
prints.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from casadi_pm.codegen.cache import compile_functions  # noqa: E402
from casadi_pm.model.block_solve import nonzeros  # noqa: E402
from casadi_pm.numeric.analysis import Analyzer  # noqa: E402
from casadi_pm.numeric.evaluate import NumericFunction  # noqa: E402
from casadi_pm.spec import load_problem  # noqa: E402

MODELS = (
    ("paper DH", "paper_example.yaml"),
    ("hexapod", "../benchmarks/workspace_base.yaml"),
)


def dense_functions(functions, steps=None):
    """The previous construction: (fk_newton, platform_jacobian) solving with CasADi's QR node."""
    from casadi_pm.model.functions import FK_NEWTON_STEPS

    th, q, p = functions._mx_inputs()
    x = th
    for _ in range(FK_NEWTON_STEPS if steps is None else steps):
        fx, jx = functions.closure_newton(x, q, p)
        x = x - ca.solve(jx, fx, "qr")
    fk = ca.Function(
        "fk_newton_dense",
        [th, q, p],
        [x, ca.mmax(ca.fabs(functions.closure(x, q, p)))],
        ["theta0", "q", "p"],
        ["theta", "residual"],
    )
    a, b, g_th, g_q = functions.jacobian_parts(th, q, p)
    dth = -ca.solve(a, b, "qr")
    jac = ca.Function(
        "platform_jacobian_dense",
        [th, q, p],
        [g_q + ca.mtimes(g_th, dth), dth],
        ["theta", "q", "p"],
        ["J", "dtheta_dq"],
    )
    return fk, jac


def previous_functions(functions):
    """The previous main's construction (e5c3ac2): dF/dtheta by differentiating the chain
    with ca.jacobian (no screw-theory closure Jacobian) and the FK and platform Jacobian not
    flattened into one SX graph.  (fk_newton, platform_jacobian) under distinct names."""
    import dataclasses

    import casadi_pm.model.functions as fmod

    model = dataclasses.replace(functions.model, closure_jacobian=None)
    flatten = fmod._flattened
    fmod._flattened = lambda fn, max_instructions=None: fn
    try:
        old = fmod.ModelFunctions(model)
        fk, jac = old.fk_newton, old.platform_jacobian
    finally:
        fmod._flattened = flatten
    th, q, p = old._mx_inputs()
    fk_prev = ca.Function("fk_newton_previous", [th, q, p], fk(th, q, p), fk.name_in(), fk.name_out())
    jac_prev = ca.Function("platform_jacobian_previous", [th, q, p], jac(th, q, p), jac.name_in(), jac.name_out())
    return fk_prev, jac_prev


def floor_functions(functions, steps=None):
    """The same closure evaluations as (fk_newton, platform_jacobian) without any linear solve:
    FK_NEWTON_STEPS closure_newton calls and one closure call; jacobian_parts.  What the
    evaluation of F, dF/dtheta and the output derivatives costs by itself."""
    from casadi_pm.model.functions import FK_NEWTON_STEPS

    th, q, p = functions._mx_inputs()
    x = th
    for _ in range(FK_NEWTON_STEPS if steps is None else steps):
        fx, jx = functions.closure_newton(x, q, p)
        x = x - 1e-30 * (fx + ca.sum1(nonzeros(jx)))  # keeps every call (no CSE); ~nnz additions
    fk = ca.Function("fk_floor", [th, q, p], [x, ca.mmax(ca.fabs(functions.closure(x, q, p)))])
    a, b, g_th, g_q = functions.jacobian_parts(th, q, p)
    touch = ca.sum1(ca.vertcat(nonzeros(a), nonzeros(b), nonzeros(g_th)))
    # a dense 6 x m output like platform_jacobian's J (sparse outputs would cost NumPy scatters)
    jac = ca.Function("jacobian_floor", [th, q, p], [g_q + 1e-30 * touch])
    return fk, jac


def _fmt(s):
    return f"{s * 1e6:.2f} us" if s < 1e-3 else f"{s * 1e3:.2f} ms"


def _batch(problem_file, batch, seed=0):
    problem = load_problem(ROOT / "problems" / problem_file)
    an = Analyzer(problem)
    p0 = np.asarray(problem.design_initial)
    conf = an.analyze_design(p0)[0].configuration
    rng = np.random.default_rng(seed)
    qs = conf.q[:, None] + rng.uniform(-0.01, 0.01, (conf.q.size, batch))
    th0 = np.tile(conf.theta[:, None], (1, batch))
    pp = np.tile(p0[:, None], (1, batch))
    return an, (th0, qs, pp)


def measure(problem_file, quick=False):
    """{path: (fk seconds/pose wall, jac s/pose wall, fk s/pose cpu, jac cpu)}, agreement, structure, backend."""
    batch = 200 if quick else 1000
    repeats = 7 if quick else 31
    an, (th0, qs, pp) = _batch(problem_file, batch)
    fns = an.functions
    kin = an.kin
    fk_d, jac_d = dense_functions(fns)
    fk_f, jac_f = floor_functions(fns)
    fk_p, jac_p = previous_functions(fns)
    dense_c = compile_functions([fk_d, jac_d, fk_f, jac_f, fk_p, jac_p]) or {}
    compiled = kin.backend.startswith("generated C")
    paths = {
        "generated C, structured": (
            kin.evaluators["fk_newton"] if compiled else None,
            kin.evaluators["platform_jacobian"] if compiled else None,
        ),
        "generated C, previous main's construction (chain differentiated by ca.jacobian, not flattened)": (
            dense_c.get("fk_newton_previous"),
            dense_c.get("platform_jacobian_previous"),
        ),
        "generated C, dense QR (no loop structure)": (
            dense_c.get("fk_newton_dense"),
            dense_c.get("platform_jacobian_dense"),
        ),
        "generated C, evaluations alone (no linear solve: the floor)": (
            dense_c.get("fk_floor"),
            dense_c.get("jacobian_floor"),
        ),
        "CasADi VM, structured": (fns.fk_newton, fns.platform_jacobian),
        "CasADi VM, dense QR (no loop structure)": (fk_d, jac_d),
    }
    paths = {k: v for k, v in paths.items() if v[0] is not None}
    vm_batch = max(batch // 10, 20)  # the VM is ~10x slower: fewer poses keep the run short
    calls = {}
    for tag, (fk, jac) in paths.items():
        nb = vm_batch if "VM" in tag else batch
        fk_map, jac_map = NumericFunction(fk.map(nb)), NumericFunction(jac.map(nb))
        args = (th0[:, :nb], qs[:, :nb], pp[:, :nb])
        theta, res = fk_map(*args)
        calls[tag] = (fk_map, jac_map, args, (theta, qs[:, :nb], pp[:, :nb]), nb, theta, res)
    walls = {tag: ([], []) for tag in calls}
    cpus = {tag: ([], []) for tag in calls}
    for _ in range(repeats):  # round-robin: every path sees the same load
        for tag, (fk_map, jac_map, args, jargs, _nb, _t, _r) in calls.items():
            for i, (fn, a) in enumerate(((fk_map, args), (jac_map, jargs))):
                w, c = time.perf_counter(), time.process_time()
                fn(*a)
                walls[tag][i].append(time.perf_counter() - w)
                cpus[tag][i].append(time.process_time() - c)
    out = {}
    for tag, c in calls.items():
        nb = c[4]
        out[tag] = tuple(statistics.median(v) / nb for v in (*walls[tag], *cpus[tag]))
    # agreement of the structured and the dense construction on the same poses
    s_tag = "generated C, structured" if compiled else "CasADi VM, structured"
    d_tag = "generated C, dense QR (no loop structure)" if dense_c else "CasADi VM, dense QR (no loop structure)"
    s_calls, d_calls = calls[s_tag], calls[d_tag]
    n = min(s_calls[4], d_calls[4])
    th_s, th_d = s_calls[5][:, :n], d_calls[5][:, :n]
    jac_args = (th_s, qs[:, :n], pp[:, :n])
    j_s = NumericFunction(paths[s_tag][1].map(n))(*jac_args)[0]
    j_d = NumericFunction(paths[d_tag][1].map(n))(*jac_args)[0]
    agree = {
        "theta": float(np.max(np.abs(th_s - th_d))),
        "jacobian": float(np.max(np.abs(j_s - j_d)) / np.max(np.abs(j_d))),
        "residual": float(np.max(s_calls[6])),
    }
    return out, agree, fns.closure_structure, kin.backend


def kinematics_rows(quick: bool) -> list[list[str]]:
    """Table rows [path, FK per pose, Jacobian per pose, notes] for both models; the two
    times are medians of process CPU time per pose (the wall clock is in the notes)."""
    rows = []
    for label, problem_file in MODELS:
        times, agree, structure, backend = measure(problem_file, quick)
        s_tag = "generated C, structured" if "generated C, structured" in times else "CasADi VM, structured"
        c_s = times[s_tag]
        for tag, (fk_w, jac_w, fk_c, jac_c) in times.items():
            notes = [f"wall {_fmt(fk_w)} / {_fmt(jac_w)}"]
            if tag == s_tag:
                notes.insert(0, f"solve: {structure.kind} ({structure.reason}); {backend}")
                notes.append(
                    f"max residual {agree['residual']:.1e}; vs dense: theta to {agree['theta']:.1e}, "
                    f"J to {agree['jacobian']:.1e} relative"
                )
            else:
                notes.insert(0, f"{fk_c / c_s[2]:.2f}x / {jac_c / c_s[3]:.2f}x the {s_tag}")
            rows.append([f"{label}: {tag}", _fmt(fk_c), _fmt(jac_c), "; ".join(notes)])
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller batches and fewer repeats")
    args = ap.parse_args()
    rows = kinematics_rows(args.quick)
    header = ["path", "FK per pose (CPU)", "Jacobian per pose (CPU)", "notes"]
    print("| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
