"""The files of one run's result as a set: which names a run may write (checked before any
work, :func:`check_outdir`), and writing them together (:func:`write_outputs`): result.json,
poses.npz, report.md, the figures (drawn by a figure pool while this process writes the rest), view.html
and the plotly.min.js it loads, and a search's or a Pareto front's own files; staged and moved in at once
(:mod:`casadi_pm.output.outputs`). Used by :mod:`casadi_pm.api` (its public names are
re-exported there)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .atomic import write_atomic
from .errors import OutputError, ProblemError
from .output.io import POSES_FILE, result_files
from .output.outputs import check_ownership, output_set
from .output.view3d import PLOTLY_JS
from .results.types import Result
from .spec.schema import Problem

FORCE_OPTION = "--force (force=True)"

OUTPUT_LINE_S = 10.0  # the outputs' progress line at most this often, off a terminal (result_set.py)


def result_file_names(plots=True, optimization=True, search=False, workspace=True, pareto=False, view=True) -> tuple:
    """Names (glob patterns) of the files a run may write into its output folder: what
    :func:`check_outdir` looks for before any work (:func:`_write_output_files` writes them).
    ``view``: with ``plots``, the 3D view (view.html and the plotly.min.js beside it)."""
    names = (
        ["result.json", POSES_FILE, "report.md"] + (["search.md"] if search else []) + (["pareto.md"] if pareto else [])
    )
    if plots:
        names += ["designs.png", "precision.png", "region.png"] + (["view.html", PLOTLY_JS] if view else [])
        names += (["history.png"] if optimization else []) + (["accuracy_*.png"] if workspace else [])
        names += ["search.png"] if search else []
        names += ["pareto.png"] if pareto else []
    return tuple(names)


def check_outdir(outdir, problem: Problem, *, force=False, **kinds) -> Path:
    """Before any work: ``outdir`` is writable and holds no file of the same name as one of
    the run's (``kinds``: :func:`result_file_names`) that casadi_pm did not write, unless
    ``force`` (then those are replaced)."""
    check_writable(outdir)
    names = result_file_names(workspace=bool(problem.platform_poses), **kinds)
    return check_ownership(outdir, "results", names, force=force, option=FORCE_OPTION)


def check_writable(folder) -> Path:
    """Create ``folder`` and prove a file can be written there, before any long computation."""
    if not isinstance(folder, (str, os.PathLike)) or not str(folder):
        raise ProblemError("outdir", f"expected a folder path, found {type(folder).__name__} {folder!r:.60}")
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".casadi_pm_probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(
            f"cannot write to {str(folder)!r}: {exc.strerror or exc}; choose another output folder"
        ) from None
    return folder


def _figure_pool(outdir, plots):
    """Figure workers started now (they import matplotlib while the run works) when the
    run will draw figures; a no-op context otherwise (:mod:`.output.figure_pool`)."""
    if outdir is None or not plots:
        return contextlib.nullcontext(None)
    from .output.figure_pool import FigurePool

    return FigurePool()


def write_outputs(
    result: Result,
    problem: Problem,
    outdir: Path,
    plots: bool = True,
    pool=None,
    force: bool = False,
    view: bool = True,
) -> list:
    """result.json, report.md and (with ``plots``) designs.png, view.html (interactive 3D;
    with ``view``) and the plotly.min.js it loads, history.png (an optimisation) and the
    accuracy maps (a workspace) of ``result``, an analysis or an optimisation; a search's
    result also search.md and (with ``plots``) search.png.  Returns the names of the figures written.

    The files are one output set (:mod:`casadi_pm.output.outputs`): staged, then moved
    in together, so ``outdir`` never holds a mix of two runs; other files there are kept,
    and one of the same name casadi_pm did not write is refused (OutputError) unless
    ``force``.  The PNGs are drawn in the worker processes of ``pool`` (a
    :class:`~.output.figure_pool.FigurePool`; one is made here if None)."""
    if not plots:
        with output_set(outdir, force=force, option=FORCE_OPTION) as staging:
            return _write_output_files(result, problem, staging, None, view)
    from .output.figure_pool import FigurePool

    with contextlib.ExitStack() as stack:
        if pool is None:
            pool = stack.enter_context(FigurePool())
        with output_set(outdir, force=force, option=FORCE_OPTION) as staging:
            return _write_output_files(result, problem, staging, pool, view)


def _write_output_files(result: Result, problem: Problem, outdir: Path, pool, view: bool = True) -> list:
    """Every file of the set into ``outdir``; figures (``pool`` not None) drawn by the pool
    while this process writes view.html (with ``view``), result.json and report.md."""
    from .output import report
    from .progress import Progress, interval_s

    names: list = []
    done = False
    steps = 2 + (pool is not None) * (1 + bool(view))  # [view.html,] result.json, report.md[, the figures]
    # a large pose set's outputs take long (15,625 poses: result.json 62 MB, ~25 s): a line
    # every OUTPUT_LINE_S off a terminal (a bar on one), none for outputs written sooner
    label = f"writing the outputs ({len(result.poses):,} poses)"
    with Progress(label, steps, "file", interval=min(interval_s(), OUTPUT_LINE_S)) as prog:
        try:  # the workers are waited for even when this process fails: they write into the staging folder
            if pool is not None:
                from .output import plots as figures
                from .output.view3d import write_view

                # each worker is sent its figure's data, not the result: a 15,625-pose grid's
                # result pickles to 35 MB (6.5 s), its figures' data to a few kB
                units = result.units
                pool.draw(figures.plot_designs, outdir / "designs.png", figures.result_design_panels(result), units)
                names += ["designs.png"] + (["view.html"] if view else [])
                if result.solver is not None:
                    title = f"{problem.name}: IPOPT {result.solver.status}"
                    pool.draw(figures.plot_history, outdir / "history.png", result.solver.history, title)
                    names.append("history.png")
                if result.accuracy and problem.platform_poses:
                    for tag in result.accuracy:
                        path = outdir / f"accuracy_{tag}.png"
                        data = figures.accuracy_data(result, tag)
                        pool.draw(figures.plot_accuracy_data, path, data, f"{problem.name}, {tag} design")
                        names.append(f"accuracy_{tag}.png")
                from .output.region_figure import plot_region, region_map_of

                if region_map_of(result) is not None:  # a box's accuracy map from its certificate
                    pool.draw(plot_region, outdir / "region.png", result, problem.name)
                    names.append("region.png")
                if result.precision:  # the error budget of tolerances: (results/precision.py)
                    from .output.precision_report import plot_precision

                    pool.draw(plot_precision, outdir / "precision.png", result, problem.name)
                    names.append("precision.png")
                if view:  # view.html and plotly.min.js: files of this set
                    write_view(outdir / "view.html", result, problem)
                    prog.step(last="view.html")
            for name, content in result_files(result):  # result.json and poses.npz (output/io.py)
                _write(write_atomic, outdir / name, content)
            prog.step(last="result.json")
            _write(write_atomic, outdir / "report.md", report.render(result, names))
            prog.step(last="report.md")
            if result.search is not None:  # search.md, search.png: files of the same set
                from .search import write_search_files

                write_search_files(result, problem, outdir, plots=pool is not None)
            if result.pareto is not None:  # pareto.md, pareto.png: files of the same set
                from .search.pareto_driver import write_pareto_files

                names += write_pareto_files(result, problem, outdir, pool)
            done = True
        finally:
            if pool is not None:
                prog.note(waiting="for the figures")
                pool.wait(raise_errors=done)
                prog.step(last="the figures")
    return names


def _write(writer, path, content):
    try:
        return writer(path, content)
    except OSError as exc:
        raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
