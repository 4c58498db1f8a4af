"""The public Python API; the command line (:mod:`casadi_pm.cli.optimize`) is a thin layer over it.

    problem = casadi_pm.load_problem("problems/paper_example.yaml")
    result = casadi_pm.analyze(problem)                 # typed Result, nothing written
    result = casadi_pm.optimize(problem, outdir="out")  # result.json, report.md, PNGs
    J = casadi_pm.jacobian_at(problem, {"a_1_12": 0.2}, pose=0)
    state = casadi_pm.fk(problem, q)                    # direct, inverse kinematics (casadi_pm.machine)

Functions raise the project's exceptions (:mod:`casadi_pm.errors`) and return results;
exit codes are the CLI's business.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .errors import OutputError, ProblemError, ResultWarning
from .machine import (  # noqa: F401  (public names of the API)
    DesignValues,
    Machine,
    PathLike,
    PlatformState,
    ProblemLike,
    fk,
    ik,
    jacobian_at,
)
from .notices import notice
from .numeric.analysis import Analyzer
from .output.outputs import check_target, output_set
from .progress import quiet as progress_quiet
from .result_set import (  # noqa: F401  (public names of the API)
    FORCE_OPTION,
    _figure_pool,
    _write,
    check_outdir,
    check_writable,
    result_file_names,
    write_outputs,
)
from .results import build
from .results.types import Result
from .spec import load_problem as _load
from .spec.schema import Problem

DEFAULT_OUTPUT_ROOT = Path("pm_results")


def load_problem(path_or_dict: Union[PathLike, Mapping[str, Any]], *, name: Optional[str] = None) -> Problem:
    """A validated problem from a YAML file or an already-parsed mapping.

    Args:
        path_or_dict: the problem file's path, or its content as a mapping.
        name: the problem's name (default: the file's ``name:``, else the file's stem).

    Returns:
        The :class:`~casadi_pm.spec.schema.Problem`; a malformed file is a ProblemError naming its key path.
    """
    return _load(path_or_dict, name=name)


def default_outdir(problem: Problem) -> Path:
    """Where the CLI writes when no ``-o`` is given: ``pm_results/<problem name>/`` in the
    working folder (never the committed ``results/`` of a clone).

    Args:
        problem: a loaded Problem.
    """
    return DEFAULT_OUTPUT_ROOT / problem.name


def _problem(problem) -> Problem:
    return problem if isinstance(problem, Problem) else load_problem(problem)


def _int_option(value, name: str) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2**31:
        raise ProblemError(name, f"expected a non-negative integer below 2**31, found {value!r:.60}")
    return int(value)


def analyze(
    problem: ProblemLike,
    outdir: Optional[PathLike] = None,
    export_dir: Optional[PathLike] = None,
    design: DesignValues = None,
    plots: bool = True,
    force: bool = False,
    view: bool = True,
    workers: Optional[int] = None,
    scheduler: Optional[str] = None,
) -> Result:
    """Analyse one design of a problem at every pose, without optimising.

    A singular platform pose is recorded in the result (named by its pose), the others are
    analysed.

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        outdir: write result.json, report.md and (with ``plots``) designs.png, view.html and
            the accuracy maps there; None writes nothing.
        export_dir: also write the self-contained C of the design there (:func:`export`).
        design: the design values (a mapping name -> value, a sequence, or None: the initial design).
        plots: write the figures too.
        force: replace files in ``outdir`` / ``export_dir`` that casadi_pm did not write.
        view: with ``plots``, also view.html and the plotly.min.js it loads (written beside it).
        workers: on a box workspace, run its box search's local maximisations and its
            certificate's boxes on that many Dask processes (refused without a box).
        scheduler: on a box workspace, the address of a running Dask scheduler to use instead.

    Returns:
        The :class:`~casadi_pm.results.types.Result` (``result.solver`` is None).
    """
    problem = _problem(problem)
    p = np.asarray(problem.design_vector(design), float)
    workers = _engine_options(problem, workers, scheduler)
    if outdir is not None:
        check_outdir(outdir, problem, force=force, plots=plots, optimization=False, view=view)
    if export_dir is not None:
        check_writable(export_dir)
    _check_export_dir(export_dir, force)
    from .spec.units import angle_unit_hints

    hints = angle_unit_hints(problem)  # degree-looking radians, radian-looking degrees: said first
    notice(*(f"warning: {line}" for line in hints))
    with _figure_pool(outdir, plots) as pool:
        analyzer = Analyzer(problem)
        poses = analyzer.analyze_design(p, singular="record")
        result = build.analysis_result(problem, analyzer, poses, p)
        if hints and result.diagnostics is not None:
            result.diagnostics.before_solve = hints
        if problem.workspace_box is not None:  # the pose set is a sample: what lies beyond it
            from .certify.section import certificate_section
            from .design.box_exchange import box_analysis
            from .results.box_types import box_search_record
            from .search.cluster import engine_for

            with engine_for(workers, scheduler) as engine:
                summary = box_analysis(problem, p, engine)
                summary["certificate"] = certificate_section(problem, p, None, engine)
                result.workspace_box = box_search_record(summary)
            _certified(result, problem)
        if export_dir is not None:
            _export(problem, analyzer, p, poses[0].configuration, export_dir, force)
        if outdir is not None:
            write_outputs(result, problem, Path(outdir), plots=plots, pool=pool, force=force, view=view)
    warn_result(result)
    return result


def optimize(
    problem: ProblemLike,
    outdir: Optional[PathLike] = None,
    quiet: bool = False,
    max_iter: Optional[int] = None,
    plots: bool = True,
    export_dir: Optional[PathLike] = None,
    force: bool = False,
    view: bool = True,
) -> Result:
    """Analyse the initial design, optimise it by IPOPT, re-analyse the final design.

    A solve that does not converge is not an exception: the result says so
    (``result.converged``, ``result.solver.status``) and is written all the same, with the
    last iterate and its constraint violation.

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        outdir: write result.json, report.md and the figures there; None writes nothing.
        quiet: progress as plain lines and no IPOPT output.
        max_iter: IPOPT's iteration limit instead of the file's ``solver.max_iter``.
        plots: write the figures too.
        export_dir: also write the self-contained C of the final design there.
        force: replace files in ``outdir`` / ``export_dir`` that casadi_pm did not write.
        view: with ``plots``, also view.html and the plotly.min.js it loads (written beside it).

    Returns:
        The :class:`~casadi_pm.results.types.Result`.
    """
    problem = _problem(problem)
    max_iter = _int_option(max_iter, "max_iter")
    if outdir is not None:
        check_outdir(outdir, problem, force=force, plots=plots, view=view)
    result = _optimized(problem, outdir, quiet, max_iter, plots, export_dir, force, view=view)[0]
    warn_result(result)
    return result


def _engine_options(problem, workers, scheduler) -> Optional[int]:
    """``workers`` checked (a positive integer, capped at this machine's cores with a line
    saying so); a Dask engine only serves a box workspace here."""
    from .search.engine import capped_workers

    if workers is None and scheduler is None:
        return None
    if problem.workspace_box is None:
        key = "--workers" if scheduler is None else "--scheduler"
        raise ProblemError(
            key, "a Dask engine for an analysis serves a workspace box (workspace.box) only; this problem has none"
        )
    n = _int_option(workers, "workers")
    if n is not None and n < 1:
        raise ProblemError("workers", f"expected a positive integer, found {n}")
    return capped_workers(n, scheduler, [], notice, "analysis")


def _optimized(
    problem, outdir, quiet, max_iter, plots, export_dir, force, engine=None, view=True
) -> Tuple[Result, Problem]:
    """:func:`optimize` after its argument checks: (the Result, the problem its poses are
    those of: a box workspace's final pose set, else ``problem``).  ``engine``: a running
    Dask engine for a box workspace's local maximisations and certificate (left open)."""
    from .design.cone_reach import check_cones_reachable
    from .design.optimize import optimize_design
    from .design.reachability import check_reachable
    from .spec.units import angle_unit_hints

    if export_dir is not None:
        check_writable(export_dir)
    _check_export_dir(export_dir, force)
    before_solve: list = []  # what the checks below found, kept in result.diagnostics.before_solve
    reach = None  # the stroke reachability check (design/reachability.py), with a design
    if problem.design:  # before anything is compiled: a workspace the strokes cannot reach is refused here
        before_solve += angle_unit_hints(problem)
        notice(*(f"warning: {line}" for line in before_solve))  # said on its own line, before a stroke refusal
        reach = check_reachable(problem)
        checks = check_cones_reachable(problem)  # a warning only: the solve runs all the same
        notice(*(f"warning: {line}" for line in checks))
        before_solve += checks
    with _figure_pool(outdir, plots) as pool, progress_quiet(quiet):  # quiet: progress as lines, no bar
        t0 = time.perf_counter()
        analyzer = Analyzer(problem)
        initial = analyzer.analyze_design(np.asarray(problem.design_initial, float))
        if problem.design:
            if (
                reach is not None and reach.feasible_design is not None and not reach.ok
            ):  # the strokes' design, checked for the rest
                from .results.start_check import suggested_design_line

                others = suggested_design_line(problem, analyzer, reach.feasible_design)
                notice(*(f"warning: {line.replace('**', '')}" for line in reach.lines(others)))
                before_solve += reach.lines(others)
            _notice_start_violations(problem, analyzer, initial)
        box = None
        with _sigint_noted() as interrupted:
            if problem.workspace_box is not None and problem.design:
                from .design.box_exchange import solve_box

                box = solve_box(problem, analyzer, quiet=quiet, max_iter=max_iter, engine=engine)
                problem, analyzer, initial, outcome = box.problem, box.analyzer, box.initial, box.outcome
                if box.converged:  # the search is evidence; the certificate over the box is the proof
                    from .certify.section import certificate_section

                    box.certificate = certificate_section(problem, outcome.design, outcome.objective, engine)
            else:
                outcome = optimize_design(problem, analyzer, initial, quiet=quiet, max_iter=max_iter)
        if interrupted or outcome.solution.status == "User_Requested_Stop":  # Ctrl-C inside IPOPT: stop here
            raise KeyboardInterrupt(f"during the IPOPT solve, status {outcome.solution.status}; nothing written")
        result = build.optimization_result(problem, analyzer, initial, outcome, time.perf_counter() - t0)
        if before_solve and result.diagnostics is not None:
            result.diagnostics.before_solve = before_solve
        if box is not None:
            from .results.box_types import box_search_record

            result.workspace_box = box_search_record(box.summary())
            _certified(result, problem)
        if export_dir is not None:
            poses = outcome.final_poses or initial
            design = outcome.design if outcome.final_poses else np.asarray(problem.design_initial, float)
            _export(problem, analyzer, design, poses[0].configuration, export_dir, force)
        if outdir is not None:
            write_outputs(result, problem, Path(outdir), plots=plots, pool=pool, force=force, view=view)
    return result, problem


def warn_result(result: Result) -> None:
    """Issue the result's warnings (report.md's "Warnings and diagnostics" of the kinds that
    concern it: not converged, worse than the start, an infeasible start, design variables on
    their bounds, final violations, singular poses) as :class:`casadi_pm.ResultWarning`, to
    the caller of the public function.  The command line ignores them: it prints them itself."""
    from .output.report_warnings import RESULT_WARNING_KINDS, flagged, plain

    for kind, lines in flagged(result):
        if kind in RESULT_WARNING_KINDS:
            warnings.warn(plain(lines), ResultWarning, stacklevel=3)


def _certified(result, problem) -> None:
    """result.certificate from the box's certificate; a certified bound becomes the
    objective (the max over the whole box, proved, instead of over the pose set)."""
    from .certify.section import certificate_record
    from .results.box_types import certificate_summary

    box = result.workspace_box
    section = box.certificate if box is not None else None
    if section is None or not section.computed:
        return
    on_set = result.objective.final if result.optimized else result.objective.initial
    summary = {"largest_found": box.largest_found, "min_singular_value": box.min_singular_value, "rounds": box.rounds}
    result.certificate = certificate_summary(certificate_record(problem, section.to_dict(), summary, on_set))
    if result.optimized and result.certificate.certified and result.certificate.objective_bound is not None:
        result.objective.final = result.certificate.objective_bound


def _notice_start_violations(problem, analyzer, initial) -> None:
    """Every constraint the start violates, said before the solve (also under --quiet)."""
    from .results.start_check import start_violation_lines

    lines = start_violation_lines(problem, analyzer, initial, np.asarray(problem.design_initial, float))
    if lines:
        notice(*lines)
    if problem.constraints.min_frequency is not None and problem.workspace_box is None:
        from .design.frequency_start import frequency_reach

        reach = frequency_reach(problem, analyzer, initial)  # how far the start is, and whether it is in reach
        if reach is not None and reach.lines():
            notice(*reach.lines())


@contextlib.contextmanager
def _sigint_noted():
    """IPOPT, through CasADi, turns a Ctrl-C into a return status and returns normally: note
    every SIGINT while the block runs (the list yielded) so the caller can still stop."""
    noted: list = []
    if threading.current_thread() is not threading.main_thread() or (
        signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield noted
        return

    def handler(signum, frame):
        noted.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield noted
    finally:
        signal.signal(signal.SIGINT, previous)


def _check_export_dir(export_dir, force):
    """Before any work: an export folder holding files casadi_pm did not write (the user's
    own Makefile) is refused unless ``force``."""
    from .exports.c import BUILD_PRODUCTS

    if export_dir is not None:
        check_target(export_dir, force=force, derived=BUILD_PRODUCTS, what="C export", option="--force (force=True)")


def _export(problem, analyzer, design, conf, outdir, force=False):
    from .exports.c import BUILD_PRODUCTS, export_c

    _check_export_dir(outdir, force)
    try:
        with output_set(outdir, kind="c-export", derived=BUILD_PRODUCTS, force=force, option=FORCE_OPTION) as staging:
            export_c(analyzer.functions, problem, design, (conf.q, conf.theta), staging)
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write the C export to {str(outdir)!r}: {exc.strerror or exc}") from None
    return Path(outdir)


def search(
    problem: ProblemLike,
    starts: Optional[int] = None,
    seed: Optional[int] = None,
    modes_per_start: Optional[int] = None,
    workers: Optional[int] = None,
    scheduler: Optional[str] = None,
    outdir: Optional[PathLike] = None,
    quiet: bool = True,
    max_iter: Optional[int] = None,
    plots: bool = True,
    progress: Optional[Callable[[str], None]] = None,
    way_in: bool = False,
    force: bool = False,
    view: bool = True,
    mlsl: Optional[bool] = None,
) -> Result:
    """Global design search: many start designs, every assembly mode, one local solve each, on Dask.

    Dask starts its local workers by spawn: a script calling this with more than one worker
    needs ``if __name__ == "__main__":``.  Arguments left None come from the problem's
    ``search:`` section.

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        starts: how many start designs (0: the file's initial design, then scrambled Sobol points).
        seed: the Sobol points' seed.
        modes_per_start: at most this many assembly modes at the first pose per start.
        workers: local Dask processes (default one per core; 1 runs in this process).
        scheduler: a running Dask scheduler's address ``tcp://HOST:PORT`` instead.
        outdir: write result.json, report.md, search.md, search.png and the figures there.
        quiet: no IPOPT output from the tasks.
        max_iter: IPOPT's iteration limit per task instead of the file's.
        plots: write the figures too.
        progress: a callable given one line per finished task.
        way_in: a start without assembly also runs the NLP from its least-squares configuration
            (``result.search.way_in`` records whether that reached a design that assembles).
        force: replace files of the same name in ``outdir`` that casadi_pm did not write.
        view: with ``plots``, also view.html and the plotly.min.js it loads (written beside it).
        mlsl: best starts first and near starts skipped (:mod:`casadi_pm.search.mlsl`; None:
            the problem's ``search.mlsl``, default on; False runs every start).

    Returns:
        The Result of the best task's re-run, ``result.search`` holding every task's record and the ranked optima.
    """
    from .search import search as _search

    problem = _problem(problem)
    if outdir is not None:
        check_outdir(outdir, problem, force=force, plots=plots, search=True, view=view)
    with contextlib.ExitStack() as stack:
        shared = None
        if problem.workspace_box is not None:  # one cluster for the tasks, the exchange and the certificate
            shared = stack.enter_context(_box_engine(problem, starts, seed, modes_per_start, workers, scheduler))
        with progress_quiet():  # the search's progress is its task lines: no bar inside a task
            result = _search(
                problem,
                starts=starts,
                seed=seed,
                modes_per_start=modes_per_start,
                workers=workers,
                scheduler=scheduler,
                quiet=quiet,
                max_iter=_int_option(max_iter, "max_iter"),
                progress=progress,
                way_in=way_in,
                mlsl=mlsl,
                shared=shared,
            )
        if problem.workspace_box is not None and result.design.final is not None:
            # the tasks solved on the box's start poses (centre and corners); the box exchange
            # (design/box_exchange.py) goes on from the best of them over the whole box
            where = (
                "in this process" if shared is None else f"its local searches and certificate on {shared.description}"
            )
            notice(f"search: the box workspace's exchange goes on from the best task's design, {where}")
            summary = result.search
            summary.final += f"; then the box exchange over the whole box from its design, {where}"
            result, problem = _optimized(
                problem.with_design(_within_bounds(problem, result.design.final)),
                None,
                quiet,
                max_iter,
                plots,
                None,
                force,
                shared,
            )
            result.search = summary
    if outdir is not None:
        write_outputs(result, problem, Path(outdir), plots=plots, force=force, view=view)
    warn_result(result)
    return result


def _box_engine(problem, starts, seed, modes_per_start, workers, scheduler):
    """The Dask engine a search on a box keeps open for its exchange and certificate: the
    search's own (its ``workers``, default one per core, capped at the cores), or none when
    that is one worker (in-process)."""
    from .search.cluster import engine_for
    from .search.driver import settings
    from .search.engine import available_cores, default_workers

    n = settings(problem, starts, seed, modes_per_start, workers)["workers"] or default_workers()  # checked there
    return engine_for(min(int(n), available_cores()), scheduler)


def pareto(
    problem: ProblemLike,
    kinds: Union[str, Sequence[str]] = ("precision", "force"),
    points: int = 20,
    workers: Optional[int] = None,
    scheduler: Optional[str] = None,
    outdir: Optional[PathLike] = None,
    max_iter: Optional[int] = None,
    plots: bool = True,
    progress: Optional[Callable[[str], None]] = None,
    force: bool = False,
    view: bool = True,
    method: str = "epsilon",
) -> Result:
    """A two-objective Pareto front by the epsilon-constraint method or normal boundary
    intersection (:mod:`casadi_pm.design.pareto`, :mod:`casadi_pm.design.nbi`,
    :mod:`casadi_pm.search.pareto_run`).  Every option is checked before any solve (ProblemError).

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        kinds: the two objective kinds, a pair or one string ``"precision,force"``.
        points: how many points from the anchor minimising kind 1 to the one minimising kind 2.
        workers: more than 1: on that many local Dask processes (as :func:`search`: a script
            calling it with workers needs ``if __name__ == "__main__":``); None: in this process.
        scheduler: a running Dask scheduler's address instead.
        outdir: write result.json, report.md, pareto.md, pareto.png and the figures there.
        max_iter: IPOPT's iteration limit per point instead of the file's.
        plots: write the figures too.
        progress: a callable given one line per finished point.
        force: replace files of the same name in ``outdir`` that casadi_pm did not write.
        view: with ``plots``, also view.html and the plotly.min.js it loads (written beside it).
        method: "epsilon" (eps evenly in objective 2) or "nbi" (normal boundary intersection,
            :mod:`casadi_pm.design.nbi`: the points evenly along the anchors' utopia line).

    Returns:
        The Result of the knee's design (re-solved from the knee's own design; anchor 1 when
        there is no knee), ``result.pareto`` (a ``ParetoFront``) holding every point.
    """
    from .search.pareto_driver import check_method, check_pareto, check_three, run_pareto

    problem = _problem(problem)
    kinds, points = check_pareto(problem, kinds, points)
    method = check_method(method)
    check_three(kinds, method)
    max_iter = _int_option(max_iter, "max_iter")
    if scheduler is None and workers is not None and (_int_option(workers, "workers") or 0) < 1:
        raise ProblemError("workers", f"expected a positive integer, found {workers!r:.60}")
    if outdir is not None:
        check_outdir(outdir, problem, force=force, plots=plots, pareto=True, view=view)
    with progress_quiet():  # the front's progress is its point lines
        result = run_pareto(problem, kinds, points, workers, scheduler, max_iter, progress, method)
    if outdir is not None:
        write_outputs(result, problem, Path(outdir), plots=plots, force=force, view=view)
    warn_result(result)
    return result


def _within_bounds(problem, values: dict) -> dict:
    """Design values clipped to their bounds (IPOPT keeps them to its tolerance)."""
    return {d.name: min(max(values[d.name], d.lower), d.upper) for d in problem.design}


def export(problem: ProblemLike, outdir: PathLike, design: DesignValues = None, force: bool = False) -> Path:
    """Self-contained C of one design's kinematics (:mod:`casadi_pm.exports.c`).

    The reference configuration embedded for continuation is the selected mode at the
    first pose of an analysis of that design.

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        outdir: the folder to write; a non-empty one casadi_pm did not write is refused
            (OutputError) unless ``force``.
        design: the design values (a mapping, a sequence, or None: the initial design).
        force: replace a folder's files casadi_pm did not write.

    Returns:
        The folder written.
    """
    problem = _problem(problem)
    p = np.asarray(problem.design_vector(design), float)
    check_writable(outdir)
    _check_export_dir(outdir, force)
    analyzer = Analyzer(problem)
    return _export(problem, analyzer, p, analyzer.analyze_design(p)[0].configuration, outdir, force)
