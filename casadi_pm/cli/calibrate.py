"""``pm-calibrate``: kinematic calibration on the command line, a thin layer over
:func:`casadi_pm.calibrate` and :func:`casadi_pm.select_calibration_poses` (:mod:`casadi_pm.calibration_api`).

    pm-calibrate problem.yaml measurements.csv [-o OUTDIR] [--parameters 'base_joint_*,...']
    pm-calibrate problem.yaml --select-poses N [--kind pose|point] [-o OUTDIR]

Exit codes as ``pm-optimize`` (:mod:`casadi_pm.cli.optimize`): 0 done, 1 Gauss-Newton did not
converge (results written), 2 bad input (the problem or the measurement file, an option),
3 kinematics, 4 environment, 130 interrupted, 70 internal error.  Failures are one line
on stderr, never a traceback (``CASADI_PM_DEBUG=1`` adds it for internal errors).  What
the measurements cannot identify is said on stderr as warnings, whatever the output.
"""

from __future__ import annotations

if __name__ == "__main__":  # python -m casadi_pm.cli.calibrate: a Ctrl-C during the imports below ends quietly
    from casadi_pm.startup import install

    install("pm-calibrate")

import argparse
import sys
from pathlib import Path

from .. import api, calibration_api
from ..errors import ProblemError
from ..output.calibration_outputs import write_selection
from .optimize import (
    EXIT_NOT_CONVERGED,
    EXIT_SOLVED,
    VersionAction,
    _GuardedStdout,
    _non_negative_int,
    run_guarded,
)

PROG = "pm-calibrate"


def _threshold(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), found {text[:60]!r}") from None
    try:
        return calibration_api.threshold_option(value)  # the Python API's rule and message
    except ProblemError as exc:
        raise argparse.ArgumentTypeError(exc.message) from None


def _parser():
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Kinematic calibration of a hexapod: identify the geometric deviations (joint centres, leg "
        "offsets, platform point) from measured actuator values and platform poses or points; or choose where "
        "to measure (--select-poses).",
        epilog="exit codes: 0 done, 1 not converged (results written), 2 bad input, 3 kinematics, "
        "4 environment (unwritable output), 130 interrupted",
    )
    ap.add_argument("--version", action=VersionAction)
    ap.add_argument("problem", help="problem file (YAML) of the machine as drawn")
    ap.add_argument(
        "measurements",
        nargs="?",
        help="measurement file (CSV: header q1..q6,x,y,z[,phi,psi,theta][,sigma,sigma_angle,sigma_q])",
    )
    ap.add_argument(
        "-o", "--outdir", help=f"output folder (default: {api.DEFAULT_OUTPUT_ROOT}/<problem name>_calibration/)"
    )
    ap.add_argument(
        "--parameters",
        metavar="PATTERNS",
        default=None,
        help="comma-separated glob patterns of the deviations to identify, e.g. 'base_joint_*,leg_offset_*' "
        "(default: those with a tolerance in the problem's tolerances section, else all)",
    )
    ap.add_argument(
        "--threshold",
        type=_threshold,
        default=None,
        help="singular values below this fraction of the largest are unidentifiable (default 1e-8)",
    )
    ap.add_argument("--max-iter", type=_non_negative_int, default=None, help="Gauss-Newton iterations (default 30)")
    ap.add_argument(
        "--quiet", action="store_true", help="no progress bar: a progress line a minute on stderr for long work"
    )
    ap.add_argument(
        "--select-poses",
        type=_non_negative_int,
        default=None,
        metavar="N",
        help="choose the N workspace poses of the problem that make the identification best conditioned "
        "(observability index O1) and write them as calibration_poses.csv",
    )
    ap.add_argument(
        "--kind",
        choices=("pose", "point"),
        default="pose",
        help="with --select-poses: what will be measured, full poses (default) or points P only",
    )
    return ap


def _g(v) -> str:
    return f"{v:.3g}"


def print_calibration(result, outdir, files, out) -> None:
    r = result

    def w(s=""):
        print(s, file=out)

    what = "full poses" if r.kind == "pose" else "points"
    w(f"calibration of {r.problem}: {r.n_measurements} {what} ({r.n_equations} equations), {r.method}")
    w(
        f"parameters: {len(r.parameters)}; identifiable combinations: {r.rank} "
        f"(singular values {_g(r.singular_values[0])} .. {_g(r.singular_values[r.rank - 1])}"
        + (f", then {_g(r.singular_values[r.rank])}" if r.rank < len(r.singular_values) else "")
        + f"; threshold {r.threshold:g} x largest)"
    )
    w(
        f"Gauss-Newton: {r.iterations} iterations, {'converged' if r.converged else 'NOT converged'}; "
        f"variance factor s0^2 = {_g(r.variance_factor)}"
    )
    w(
        f"residual RMS {_g(r.before.rms)} -> {_g(r.after.rms)}, max {_g(r.before.max)} -> {_g(r.after.max)} "
        f"({r.residual_unit})"
    )
    order = sorted(range(len(r.parameters)), key=lambda i: -abs(r.estimate[i]))[:6]
    w("largest deviations: " + ", ".join(f"{r.parameters[i]} {r.estimate[i]:.3g} +- {r.std[i]:.2g}" for i in order))
    w(f"wrote {', '.join(str(Path(outdir) / f) for f in files)}")


def run(args, out=None) -> int:
    out = out or _GuardedStdout(sys.stdout)
    if args.measurements is None and args.select_poses is None:
        raise ProblemError("measurements", "give a measurement file, or --select-poses N to choose where to measure")
    problem = api.load_problem(args.problem)
    outdir = Path(args.outdir) if args.outdir else calibration_api.default_calibration_outdir(problem)
    args.outdir_used = outdir
    api.check_writable(outdir)
    code = EXIT_SOLVED
    selection = None
    if args.select_poses is not None:  # its N and the problem's poses checked before the calibration runs
        selection = calibration_api.select_calibration_poses(
            problem, args.select_poses, kind=args.kind, parameters=args.parameters
        )
    if args.measurements is not None:
        result = calibration_api.calibrate(
            args.problem,
            args.measurements,
            outdir=outdir,
            parameters=args.parameters,
            threshold=args.threshold,
            max_iter=args.max_iter,
        )
        files = ["calibration.json", "calibration.md"] + (["calibrated.yaml"] if result.calibrated else [])
        for w in result.warnings:
            print(f"{PROG}: warning: {w}", file=sys.stderr)
        for c in result.unidentifiable:
            print(
                f"{PROG}: warning: not identifiable from these measurements (left at the drawing): "
                f"{c.description}: {c.formula(8)}",
                file=sys.stderr,
            )
        print_calibration(result, outdir, files, out)
        if not result.converged:
            print(
                f"{PROG}: not converged after {result.iterations} Gauss-Newton iterations; results written to {outdir}",
                file=sys.stderr,
            )
            code = EXIT_NOT_CONVERGED
    if selection is not None:
        sel = selection
        write_selection(problem, sel, outdir)
        print(
            f"selected {len(sel.indices)} of {sel.n_candidates} workspace poses to measure as "
            f"{'full poses' if sel.kind == 'pose' else 'points'}: O1 = {sel.index['O1']:.4g} "
            f"(all candidates {sel.index_all['O1']:.4g}), smallest singular value {sel.index['O3_smallest_sv']:.3g}, "
            f"condition {sel.index['condition']:.3g}; {sel.rank} identifiable combinations",
            file=out,
        )
        print(f"poses (1-based): {', '.join(str(i + 1) for i in sel.indices)}", file=out)
        print(f"wrote {outdir / 'calibration_poses.csv'}, {outdir / 'calibration_poses.md'}", file=out)
    out.flush()
    return code


def main(argv=None) -> int:
    return run_guarded(PROG, run, _parser().parse_args(argv), "input", "the problem and measurement files")


if __name__ == "__main__":
    sys.exit(main())
