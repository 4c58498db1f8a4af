"""The API's model exports of one design for other tools: :func:`export_mjcf` (MuJoCo) and
:func:`export_urdf` (URDF), with the check of their output path before any work
(:func:`check_output_file`); the file layouts are :mod:`casadi_pm.exports`'."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

from .api import _int_option, _problem, analyze
from .atomic import special_kind
from .errors import OutputError, ProblemError
from .machine import PathLike, ProblemLike
from .result_set import check_writable
from .results.types import Result
from .spec.schema import Problem


def check_output_file(path, ours=None, force=False, option="path") -> Path:
    """Before any work: ``path`` can be written as a file (its folder is created and probed;
    an existing folder, symbolic link, device, fifo or socket of that name is refused, even
    with ``force``: the atomic write would replace it by a regular file).  An existing file
    for which ``ours(first bytes)`` is false (a file casadi_pm did not write) is refused
    unless ``force``."""
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise ProblemError(option, f"expected a file path, found {type(path).__name__} {path!r:.60}")
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"cannot write {str(path)!r}: it is a folder; give a file name")
    for parent in path.parents:  # a file where a folder must be: say so, not "File exists"
        if parent.exists() and not parent.is_dir():
            raise OutputError(f"cannot write {str(path)!r}: {str(parent)!r} is a file, not a folder")
        if parent.exists():
            break
    kind = special_kind(path)
    if kind is not None:  # even with force: replacing it would not write what the user named
        raise OutputError(
            f"cannot write {str(path)!r}: it is {kind}, not a regular file; give a regular file or a new path"
        )
    if ours is not None and not force and path.exists():
        try:
            with open(path, "rb") as fh:
                head = fh.read(512)
        except OSError as exc:
            raise OutputError(f"cannot read the existing {str(path)!r}: {exc.strerror or exc}") from None
        if not ours(head):
            raise OutputError(
                f"{str(path)!r} exists and was not written by casadi_pm; choose another file name, "
                f"or pass --force (force=True) to replace it"
            )
    check_writable(path.parent)
    return path


def export_mjcf(
    problem: ProblemLike, path: PathLike, result: Optional[Result] = None, pose: int = 0, force: bool = False
) -> Path:
    """A MuJoCo model (MJCF XML) of a design at an analysed pose (index ``pose``), written
    atomically to ``path`` (layout: :mod:`casadi_pm.exports.mjcf`).  The design is
    ``result``'s (the final one of an optimisation whose final design was analysed, else the
    initial one) or, without ``result``, ``problem``'s initial design, analysed here.
    Writing needs no ``mujoco``; loading the file does (``pip install 'casadi_pm[mujoco]'``).
    A family template or a lower-mobility DH problem is written joint by joint
    (:mod:`casadi_pm.exports.mjcf_loops`: a DH field that is not a constant plus or minus one
    joint variable is refused before any work); any other mechanism whose legs are not
    base-to-platform lines driven along their axis is refused (ProblemError), and so is a
    ``result`` that is not a Result of ``problem``.  An existing
    ``path`` that casadi_pm did not write is refused unless ``force``, one that is not a
    regular file (a device, a fifo, a link) always (OutputError)."""
    from .exports.mjcf import check_model, is_ours, write_mjcf
    from .exports.urdf_loops import by_loops
    from .model import ModelFunctions, build_model

    problem = _problem(problem)
    pose = _int_option(pose, "pose") or 0
    _check_export_result(problem, result)
    check_model(problem)
    path = check_output_file(path, ours=is_ours, force=force, option="--export-mjcf")
    if result is None:
        result = analyze(problem)
    if by_loops(problem):  # a family template or a lower-mobility DH problem: joint by joint
        from .exports.mjcf_loops import write_loops_mjcf

        return write_loops_mjcf(path, problem, result, pose=pose)
    return write_mjcf(path, problem, ModelFunctions(build_model(problem)), result, pose=pose)


def _check_export_result(problem: Problem, result: Optional[Result]) -> None:
    """An export's ``result``: None or a Result of ``problem`` (ProblemError otherwise)."""
    if result is not None and not isinstance(result, Result):
        raise ProblemError(
            "result",
            f"expected a casadi_pm Result (from analyze or optimize) or None, found {type(result).__name__} "
            f"{result!r:.60}",
        )
    if result is not None and result.problem != problem.name:
        raise ProblemError("result", f"is the result of problem {result.problem!r}, not of {problem.name!r}")


def export_urdf(
    problem: ProblemLike, path: PathLike, result: Optional[Result] = None, pose: int = 0, force: bool = False
) -> Path:
    """A URDF of a design at an analysed pose (index ``pose``), written atomically to
    ``path``: the tree base -> legs with the platform on leg 1, the other legs' loop closures
    as named frame pairs (layout: :mod:`casadi_pm.exports.urdf`); a family template or a
    lower-mobility DH problem one link per DH matrix, its loop closures as named frame pairs
    (:mod:`casadi_pm.exports.urdf_loops`).  The design is chosen as :func:`export_mjcf`
    chooses it.  Legs that are not base-to-platform lines driven along their axis, or a DH
    field that is not a constant plus or minus one joint variable, are refused (ProblemError),
    and so is a ``result`` that is not a Result of ``problem``.  An existing ``path`` that casadi_pm did
    not write is refused unless ``force``, one that is not a regular file always (OutputError)."""
    from .exports.urdf import check_model, is_ours, write_urdf
    from .model import ModelFunctions, build_model

    problem = _problem(problem)
    pose = _int_option(pose, "pose") or 0
    _check_export_result(problem, result)
    check_model(problem)  # before the analysis
    path = check_output_file(path, ours=is_ours, force=force, option="--export-urdf")
    if result is None:
        result = analyze(problem)
    return write_urdf(path, problem, ModelFunctions(build_model(problem)), result, pose=pose)
