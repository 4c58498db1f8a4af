"""``pm-optimize``: the command line, a thin layer over :mod:`casadi_pm.api`.

Exit codes (the only place they are decided):
    0    solved (or, with --analyze-only, analysed)
    1    the solver did not converge; results are written all the same
    2    bad input (problem file, options)
    3    kinematics: the mechanism does not assemble, or a pose is singular
    4    environment: no working compiler, an output that cannot be written, a search
         left incomplete by its Dask engine (a lost scheduler)
    130  interrupted (Ctrl-C)
    70   internal error (a bug in casadi_pm; please report it with the problem file)

Every failure is one paragraph on stderr, never a traceback (``CASADI_PM_DEBUG=1`` adds it
for internal errors).  A run IPOPT did not finish says on stderr what stopped it, even with
``--quiet``.  Standard output that cannot be written (a full device, a closed pipe) is
reported as such, after the result files were written.
"""

from __future__ import annotations

if __name__ == "__main__":  # python -m casadi_pm.cli.optimize: a Ctrl-C during the imports below ends quietly
    from casadi_pm.startup import install

    install("pm-optimize")

import argparse
import os
import sys
import traceback
import warnings
from pathlib import Path

from .. import api, export_api
from ..errors import KinematicsError, PMError, ProblemError, ResultWarning, SetupError, printable
from ..results.types import PoseDesign
from .report import print_analysis, print_optimization, stop_reason

EXIT_SOLVED, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT, EXIT_KINEMATICS, EXIT_ENVIRONMENT = 0, 1, 2, 3, 4
EXIT_INTERRUPTED, EXIT_INTERNAL = 130, 70


def version_text(prog: str) -> str:
    """``pm-optimize 0.2.0 (casadi 3.6.7)``: what ``--version`` prints, the installed package's
    version read from its metadata (the source tree's ``casadi_pm.__version__`` when it is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ours = version("casadi_pm")
    except PackageNotFoundError:
        from .. import __version__ as ours
    try:
        casadi = version("casadi")
    except PackageNotFoundError:
        casadi = "not installed"
    return f"{prog} {ours} (casadi {casadi})"


class VersionAction(argparse.Action):
    """``--version``: :func:`version_text`, read from the package metadata only when asked
    (argparse's own action takes the text when the parser is built: on every start, 0.02 s
    CPU and up to 0.2 s wall measured on the shared machine)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help or "show the version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text(parser.prog))
        parser.exit()


def _non_negative_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, found {text[:60]!r}") from None
    if not 0 <= value < 2**31:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer below 2**31, found {text[:60]}")
    return value


class StdoutError(OSError):
    """Standard output could not be written (a full device, a closed pipe)."""


class _GuardedStdout:
    """sys.stdout for the summary, turning a failed write into a :class:`StdoutError`."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text):
        try:
            return self.stream.write(text)
        except OSError as exc:
            raise StdoutError(exc.errno, exc.strerror or str(exc)) from None

    def flush(self):
        try:
            self.stream.flush()
        except OSError as exc:
            raise StdoutError(exc.errno, exc.strerror or str(exc)) from None


def _silence_stdout():
    """After a failed write: send what is still buffered to /dev/null, so the interpreter's
    flush at exit does not fail again with a traceback."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)
    except (OSError, ValueError, AttributeError):  # no real file descriptor (captured by a test)
        pass


def _parser():
    ap = argparse.ArgumentParser(
        prog="pm-optimize",
        description="Optimum kinematic design of parallel manipulators (DH loop-closure models, CasADi + IPOPT).",
        epilog="exit codes: 0 solved, 1 not converged (results written), 2 bad input, 3 kinematics "
        "(unassemblable, singular), 4 environment (compiler, unwritable output), 70 internal error (a bug: "
        "please report it), 130 interrupted",
    )
    ap.add_argument("--version", action=VersionAction)
    ap.add_argument("problem", help="problem file (YAML)")
    ap.add_argument("-o", "--outdir", help=f"output folder (default: {api.DEFAULT_OUTPUT_ROOT}/<problem name>/)")
    ap.add_argument("--analyze-only", action="store_true", help="analyse the initial design, do not optimise")
    ap.add_argument(
        "--quiet",
        action="store_true",
        help="no solver progress on the terminal, no progress bar: a progress line a minute on stderr for long work",
    )
    ap.add_argument("--max-iter", type=_non_negative_int, default=None, help="override solver.max_iter")
    ap.add_argument(
        "--no-plots", action="store_true", help="do not write the figures (the PNGs and the 3D view view.html)"
    )
    ap.add_argument(
        "--no-view",
        action="store_true",
        help="write the PNGs but not the 3D view (view.html and the 4.8 MB plotly.min.js it loads beside it)",
    )
    ap.add_argument(
        "--force",
        action="store_true",
        help="replace files casadi_pm did not write: those of the same name in the output folder "
        "(e.g. your own report.md, refused otherwise with exit 4), let --export-c write into a non-empty "
        "folder (files of the same name, e.g. Makefile, are replaced; nothing else is touched), and "
        "--export-mjcf / --export-urdf replace a regular file casadi_pm did not write (never a device, fifo or link)",
    )
    ap.add_argument(
        "--export-c",
        metavar="DIR",
        default=None,
        help="write self-contained C (FK, pose, Jacobian, forces; Makefile, example) for the final "
        "design (the initial one with --analyze-only)",
    )
    ap.add_argument(
        "--export-mjcf",
        metavar="FILE.xml",
        default=None,
        help="write a MuJoCo model (MJCF: bodies, slide actuators with their strokes, loop closure by "
        "equality constraints, keyframe at pose 1) of the final design (the initial one with --analyze-only)",
    )
    ap.add_argument(
        "--export-urdf",
        metavar="FILE.urdf",
        default=None,
        help="write a URDF (the tree base -> legs with the platform on leg 1, the other legs' loop "
        "closures as named frame pairs; strokes as limits; a family template one link per DH matrix) of the final "
        "design at pose 1 (the initial one with --analyze-only)",
    )
    ap.add_argument(
        "--starts",
        type=_non_negative_int,
        default=None,
        metavar="N",
        help="global search: N start designs (0: the file's initial design, then scrambled Sobol "
        "points), every assembly mode, on Dask (default: search.starts when the file has search:)",
    )
    ap.add_argument("--seed", type=_non_negative_int, default=None, metavar="S", help="seed of the search's starts")
    ap.add_argument(
        "--modes-per-start",
        type=_non_negative_int,
        default=None,
        metavar="K",
        help="search: at most K assembly modes per start (default: all)",
    )
    ap.add_argument(
        "--way-in",
        action="store_true",
        help="search: a start without assembly also runs the NLP from its least-squares configuration",
    )
    ap.add_argument(
        "--no-mlsl",
        action="store_true",
        help="search: run every start's tasks in (start, mode) order (default: best starts first, a task "
        "within the critical distance of a better start that converged is skipped; search.mlsl)",
    )
    ap.add_argument(
        "--pareto",
        metavar="KIND1,KIND2[,KIND3]",
        default=None,
        help="a Pareto front of two objective kinds (e.g. precision,force; three with --pareto-method nbi): "
        "pareto.md, pareto.png, result.json's pareto section; the main result is the knee's design",
    )
    ap.add_argument(
        "--pareto-method",
        choices=("epsilon", "nbi"),
        default=None,
        help="--pareto: how the interior points are placed: epsilon (default: eps evenly in KIND2) or nbi "
        "(normal boundary intersection: evenly along the anchors' utopia line, for fronts that bend sharply "
        "or are not convex)",
    )
    ap.add_argument(
        "--points",
        type=_non_negative_int,
        default=None,
        metavar="N",
        help="--pareto: N points along the front, the two anchors included (default 20)",
    )
    engine = ap.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=_non_negative_int,
        default=None,
        metavar="W",
        help="search: W local Dask worker processes (default: one per core; 1: in-process, no Dask); on a "
        "workspace box also the box search's local maximisations and the certificate's boxes (with --analyze-only too)",
    )
    engine.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="search: run the tasks on the Dask cluster at ADDRESS (tcp://HOST:PORT); on a workspace box also "
        "the box search's local maximisations and the certificate's boxes (with --analyze-only too)",
    )
    return ap


def run(args, out=None) -> int:
    out = out or _GuardedStdout(sys.stdout)
    problem = api.load_problem(args.problem)
    outdir = Path(args.outdir) if args.outdir else api.default_outdir(problem)
    args.outdir_used = outdir
    na = len(problem.actuators)
    searching = not args.analyze_only and (
        problem.search is not None
        or any(
            getattr(args, k, None) is not None for k in ("starts", "seed", "modes_per_start", "workers", "scheduler")
        )
    )
    mjcf = getattr(args, "export_mjcf", None)
    urdf = getattr(args, "export_urdf", None)
    if any(getattr(args, k, None) is not None for k in ("pareto", "points", "pareto_method")):
        return run_pareto(args, problem, outdir, out)
    if mjcf is not None:  # before any work: exit 2 / 4 now, not after the solve
        from ..exports.mjcf import check_model as check_mjcf_model
        from ..exports.mjcf import is_ours

        check_mjcf_model(problem)
        export_api.check_output_file(mjcf, ours=is_ours, force=args.force, option="--export-mjcf")
    if urdf is not None:
        from ..exports.urdf import check_model
        from ..exports.urdf import is_ours as is_our_urdf

        check_model(problem)
        export_api.check_output_file(urdf, ours=is_our_urdf, force=args.force, option="--export-urdf")
    if searching:
        from ..search.aggregate import summary_lines
        from ..search.engine import progress_printer

        if args.export_c or mjcf is not None or urdf is not None:
            flag = "--export-c" if args.export_c else "--export-mjcf" if mjcf is not None else "--export-urdf"
            raise ProblemError(
                flag,
                f"not available with a global search; export the final design with {flag} on a problem file "
                "starting from it",
            )
        result = api.search(
            problem,
            starts=args.starts,
            seed=args.seed,
            modes_per_start=args.modes_per_start,
            workers=args.workers,
            scheduler=args.scheduler,
            outdir=outdir,
            quiet=True,
            max_iter=args.max_iter,
            plots=not args.no_plots,
            view=not args.no_view,
            progress=None if args.quiet else progress_printer(),
            way_in=args.way_in,
            force=args.force,
            mlsl=False if args.no_mlsl else None,
        )
        for line in summary_lines(result.search):
            print(line, file=out)
        (print_optimization if result.solver is not None else print_analysis)(result, out)
        figures = (
            []
            if args.no_plots
            else ["designs.png", "search.png"]
            + ([] if args.no_view else ["view.html", "plotly.min.js"])
            + (["history.png"] if result.solver is not None else [])
        )
        print(
            f"wrote {outdir / 'result.json'}, {outdir / 'report.md'}, {outdir / 'search.md'}"
            + "".join(f", {f}" for f in figures),
            file=out,
        )
        out.flush()
        incomplete = getattr(result.search, "incomplete", None)
        if incomplete:  # the engine failed: what was found is written, the search is not done
            print(
                f"pm-optimize: error: search incomplete: {incomplete}; the finished tasks' "
                f"results were written to {outdir}",
                file=sys.stderr,
            )
            return EXIT_ENVIRONMENT
        if result.converged:
            return EXIT_SOLVED
        print(
            f"pm-optimize: not converged: {stop_reason(result, problem, args.max_iter)}; results written to {outdir}",
            file=sys.stderr,
        )
        return EXIT_NOT_CONVERGED
    if args.analyze_only:
        result = api.analyze(
            problem,
            outdir,
            export_dir=args.export_c,
            plots=not args.no_plots,
            view=not args.no_view,
            force=args.force,
            workers=args.workers,
            scheduler=args.scheduler,
        )
        print_analysis(result, out)
    else:
        result = api.optimize(
            problem,
            outdir,
            quiet=args.quiet,
            max_iter=args.max_iter,
            export_dir=args.export_c,
            plots=not args.no_plots,
            view=not args.no_view,
            force=args.force,
        )
        print_optimization(result, out)
    print(_wrote_line(outdir), file=out)
    if args.export_c:
        print(f"wrote C export to {args.export_c} (make; ./pm_example q1 ... q{na})", file=out)
    if mjcf:
        which = "final" if isinstance(result.poses[0].final, PoseDesign) else "initial"
        export_api.export_mjcf(problem, mjcf, result=result, force=args.force)
        print(f"wrote MuJoCo model {mjcf} ({which} design, keyframe 'analysed' at pose 1)", file=out)
    if urdf:
        which = "final" if isinstance(result.poses[0].final, PoseDesign) else "initial"
        export_api.export_urdf(problem, urdf, result=result, force=args.force)
        print(f"wrote URDF {urdf} ({which} design at pose 1; loop closures named in it)", file=out)
    out.flush()
    if args.analyze_only or result.converged:
        return EXIT_SOLVED
    # what stopped IPOPT, on stderr even with --quiet (the summary above may be hidden or redirected)
    print(
        f"pm-optimize: not converged: {stop_reason(result, problem, args.max_iter)}; results written to {outdir}",
        file=sys.stderr,
    )
    return EXIT_NOT_CONVERGED


PARETO_EXCLUDES = {
    "analyze_only": "--analyze-only",
    "starts": "--starts",
    "seed": "--seed",
    "modes_per_start": "--modes-per-start",
    "way_in": "--way-in",
    "no_mlsl": "--no-mlsl",
    "export_c": "--export-c",
    "export_mjcf": "--export-mjcf",
    "export_urdf": "--export-urdf",
}


def run_pareto(args, problem, outdir, out) -> int:
    """``--pareto KIND1,KIND2 [--points N]``: options refused before any solve (exit 2)."""
    from ..output.pareto_report import ParetoFront
    from ..search.engine import progress_printer
    from ..search.pareto_driver import summary_lines

    if args.pareto is None:
        flag = "--points" if args.points is not None else "--pareto-method"
        raise ProblemError(flag, "only with --pareto KIND1,KIND2 (how a Pareto front is computed)")
    for key, flag in PARETO_EXCLUDES.items():
        if getattr(args, key, None) not in (None, False):
            raise ProblemError("--pareto", f"cannot be combined with {flag}; run them separately")
    result = api.pareto(
        problem,
        args.pareto,
        20 if args.points is None else args.points,
        workers=args.workers,
        scheduler=args.scheduler,
        outdir=outdir,
        max_iter=args.max_iter,
        plots=not args.no_plots,
        view=not args.no_view,
        progress=None if args.quiet else progress_printer(),
        force=args.force,
        method=args.pareto_method or "epsilon",
    )
    pf = result.pareto
    assert isinstance(pf, ParetoFront), "a Pareto result"
    for line in summary_lines(pf):
        print(line, file=out)
    print(_wrote_line(outdir), file=out)
    out.flush()
    if pf.incomplete:
        print(f"pm-optimize: error: Pareto front incomplete: {pf.incomplete}; written to {outdir}", file=sys.stderr)
        return EXIT_ENVIRONMENT
    failed = [p.index for p in pf.points if not p.success]
    if failed or not result.converged:
        what = (
            f"point(s) {', '.join(map(str, failed))} of the front did not converge" if failed else "the main re-solve"
        )
        print(f"pm-optimize: not converged: {what}; results written to {outdir}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_SOLVED


def exit_code(exc: BaseException) -> int:
    """The documented exit code of an exception that ends a run."""
    if isinstance(exc, ProblemError):
        return EXIT_BAD_INPUT
    if isinstance(exc, KinematicsError):
        return EXIT_KINEMATICS
    if isinstance(exc, (SetupError, OSError)):
        return EXIT_ENVIRONMENT
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    return EXIT_INTERNAL


def single_threaded_blas() -> None:
    """One BLAS thread for IPOPT unless the environment says otherwise.

    The OpenBLAS inside the casadi wheel (under MUMPS) reads its thread count when the IPOPT
    plugin loads, at the first solve, and otherwise starts a thread per core.  Measured on
    the 1000-pose workspace (2 cores): 9.7 s of CPU for 6.1 s of wall with the default, 6.1 s
    for the same wall on one thread; beside another run or Dask worker the spinning threads
    take its core.  numpy's BLAS in this process is loaded already and keeps its setting;
    child processes (the search's Dask workers, figure workers) inherit the variable, so
    their numpy runs single-threaded too, one process per core."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main(argv=None) -> int:
    return run_guarded("pm-optimize", run, _parser().parse_args(argv), "problem file", "the problem file")


# keys of a ProblemError that name a command-line option (or its API argument), not the file
OPTION_KEYS = frozenset(
    {"workers", "scheduler", "pareto", "pareto-method", "points", "starts", "seed", "max_iter", "outdir"}
)


def run_guarded(prog, run_fn, args, input_kind, report_with) -> int:
    """``run_fn(args)`` with every failure turned into one line on stderr and its exit code
    (the table in README.md); shared by ``pm-optimize`` and ``pm-calibrate``."""
    from ..progress import quiet as progress_quiet
    from ..startup import run_phase

    single_threaded_blas()
    with run_phase(), progress_quiet(getattr(args, "quiet", False)), warnings.catch_warnings():
        # --quiet: progress as lines, no bar.  The result's warnings are printed once by the
        # summary (cli/report.py print_warnings): the API's ResultWarning would repeat them
        warnings.simplefilter("ignore", ResultWarning)
        return _run_reported(prog, run_fn, args, input_kind, report_with)


def _run_reported(prog, run_fn, args, input_kind, report_with) -> int:
    def say(text):  # a file or key name from the input must not reach the terminal raw
        print(printable(text), file=sys.stderr)

    try:
        return run_fn(args)
    except StdoutError as exc:  # the results were written; only the summary was lost
        _silence_stdout()
        where = getattr(args, "outdir_used", None)
        say(
            f"{prog}: error: cannot write to standard output: {exc.strerror or exc}"
            + (f" (the results were written to {where})" if where else "")
        )
        return EXIT_ENVIRONMENT
    except ProblemError as exc:
        if exc.path in OPTION_KEYS or exc.path.startswith("--"):  # a command-line option, not the file
            say(f"{prog}: error in the command-line options: {exc.path}: {exc.message}")
            return EXIT_BAD_INPUT
        text = str(exc) if exc.source else f"{args.problem}: {exc}"  # errors found after loading name the file too
        say(f"{prog}: error in {input_kind}: {text}")
        return EXIT_BAD_INPUT
    except PMError as exc:
        say(f"{prog}: error: {exc}")
        return exit_code(exc)
    except OSError as exc:  # a full disk, a folder that vanished, ...
        say(f"{prog}: error: cannot write {exc.filename or 'the output'}: {exc.strerror or exc}")
        return EXIT_ENVIRONMENT
    except KeyboardInterrupt as exc:
        detail = f" ({exc})" if str(exc) else ""
        say(f"{prog}: interrupted{detail}")
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: one line, the traceback only on request
        say(
            f"{prog}: internal error ({type(exc).__name__}: {exc}); this is a bug in casadi_pm, please "
            f"report it with {report_with} (CASADI_PM_DEBUG=1 shows the traceback)"
        )
        if os.environ.get("CASADI_PM_DEBUG"):
            traceback.print_exc()
        return EXIT_INTERNAL


def _wrote_line(outdir: Path) -> str:
    """``wrote OUTDIR/result.json, OUTDIR/poses.npz, OUTDIR/report.md, designs.png, ...``: the set's files."""
    from ..output.outputs import read_manifest

    listed = read_manifest(outdir).get("results", [])
    first = ["result.json"] + (["poses.npz"] if "poses.npz" in listed else []) + ["report.md"]
    rest = [f for f in listed if f not in first]
    return "wrote " + ", ".join([str(outdir / f) for f in first] + rest)


if __name__ == "__main__":
    sys.exit(main())
