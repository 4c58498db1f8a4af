"""The files of a calibration run, written as one output set (:mod:`.outputs`):
``calibration.json`` (every number of :class:`~casadi_pm.precision.calibration.result.CalibrationResult`),
``calibration.md`` (the report, :mod:`.calibration_report`) and ``calibrated.yaml`` (the calibrated problem file, which
``casadi_pm.load_problem`` reads); and of a pose selection: ``calibration_poses.csv`` (the
poses to measure, in the measurement file's format, with the drawing's actuator values)
and ``calibration_poses.md``.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ..errors import OutputError, ProblemError
from ..spec.load import _read_yaml, _resolve_extends, load_problem
from ..spec.measurements import write_measurements_csv
from .calibration_report import render_markdown, selection_markdown
from .io import write_json
from .outputs import output_set

CALIBRATION_FILES = ("calibration.json", "calibration.md", "calibrated.yaml")
SELECTION_FILES = ("calibration_poses.csv", "calibration_poses.md")


def raw_mapping(problem_input):
    """The problem's mapping as its file holds it (``extends`` resolved), to write the
    calibrated file from; None for a Problem built without a file."""
    if isinstance(problem_input, dict):
        return problem_input
    source = problem_input if isinstance(problem_input, (str, Path)) else getattr(problem_input, "source", None)
    if source is None:
        return None
    path = Path(source)
    return _resolve_extends(_read_yaml(path), path, (path.resolve(),))


def calibrated_yaml(mapping: dict, result) -> str:
    """The calibrated problem file: a header saying where it came from, then the mapping
    (floats written by ``repr``: read back exactly).  Checked to load before it is written."""
    try:
        load_problem(dict(mapping))
    except ProblemError as exc:  # a bug, not the user's input: say what failed
        raise RuntimeError(f"the calibrated problem does not load: {exc}") from None
    source = f"{result.n_measurements} measurements of {result.problem}"
    head = [f"# {mapping['name']}: written by pm-calibrate from {source}."]
    if result.warnings:  # said first: a doubtful calibration must not pass for a good one
        head.append("# WARNING: this calibration is doubtful (calibration.md, 'Warnings'); do not use it as is:")
        head += [f"#   - {w}" for w in result.warnings]
    if "hexapod" in mapping:
        offsets = ", ".join(f"{k} {v:.6g}" for k, v in result.leg_offsets.items())
        head += [
            "# Joint centres, leg offsets and the platform point are the drawing's plus the identified",
            "# deviations (a semi_regular layout is written as explicit legs; design variables are fixed at",
            "# their initial values).  Identified leg offsets, added to hexapod.offsets (leg length =",
            f"# sign * (q + offset)): {offsets or 'none'}.",
        ]
    else:
        head += [
            "# Each DH field and the platform point are the drawing's plus the identified deviation (the",
            "# expressions gain '+ (deviation)'); design variables are parameters fixed at their initial values.",
        ]
    if result.unidentifiable:
        head.append("# Not identifiable from the measurements, left at the drawing:")
        head += [f"#   {c.description}" for c in result.unidentifiable]
    body = yaml.safe_dump(mapping, sort_keys=False, default_flow_style=None, width=120)
    return "\n".join(head) + "\n" + body


def write_calibration(result, outdir) -> list:
    """calibration.json, calibration.md and (when ``result.calibrated``) calibrated.yaml into ``outdir``."""
    from ..atomic import write_atomic

    names = list(CALIBRATION_FILES if result.calibrated is not None else CALIBRATION_FILES[:2])
    with output_set(outdir, kind="calibration") as staging:
        try:
            write_json(staging / "calibration.json", result.to_json())
            write_atomic(staging / "calibration.md", render_markdown(result, names))
            if result.calibrated is not None:
                write_atomic(staging / "calibrated.yaml", calibrated_yaml(result.calibrated, result))
        except OSError as exc:
            raise OutputError(
                f"cannot write the calibration outputs to {str(outdir)!r}: {exc.strerror or exc}"
            ) from None
    return names


def write_selection(problem, selection, outdir) -> list:
    """calibration_poses.csv and calibration_poses.md into ``outdir``."""
    import numpy as np

    from ..atomic import write_atomic

    columns = [*problem.actuators, "x", "y", "z", "phi", "psi", "theta"]
    comment = (
        f"{len(selection.indices)} calibration poses of {problem.name} chosen by pm-calibrate --select-poses "
        f"(O1 = {selection.index['O1']:.4g}).\n"
        "q: the drawing's actuator values (inverse kinematics); x, y, z and phi, psi, theta "
        f"({problem.platform.euler}, rad): the pose to reach.\n"
        "Replace the values by the measured ones (keep the header) and run pm-calibrate problem.yaml this.csv."
    )
    rows = np.hstack([selection.q, selection.points, selection.euler])
    with output_set(outdir, kind="calibration-poses") as staging:
        try:
            write_measurements_csv(staging / "calibration_poses.csv", comment, columns, rows)
            write_atomic(staging / "calibration_poses.md", selection_markdown(problem.name, selection))
        except OSError as exc:
            raise OutputError(f"cannot write the pose selection to {str(outdir)!r}: {exc.strerror or exc}") from None
    return list(SELECTION_FILES)
