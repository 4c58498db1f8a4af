"""Kinematic calibration in Python (``pm-calibrate`` is a thin layer over it): identify the
geometric deviations of a machine from measurements, or choose where to measure.

    result = casadi_pm.calibrate("problems/hexapod_calibration.yaml", "measurements.csv", outdir="cal")
    selection = casadi_pm.select_calibration_poses(problem, 12, outdir="where_to_measure")
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np

from .api import DEFAULT_OUTPUT_ROOT, _int_option, _problem
from .errors import ProblemError
from .machine import PathLike, ProblemLike
from .output.outputs import check_ownership
from .result_set import check_writable
from .spec.load import as_dh_loops
from .spec.schema import Problem


def threshold_option(value: Any) -> Optional[float]:
    """The calibration's relative singular-value threshold, a number in (0, 1), or None (the default);
    ``pm-calibrate --threshold`` refuses the same values with the same message."""
    if value is None:
        return None
    number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and 0 < value < 1):
        raise ProblemError("threshold", f"expected a number in (0, 1), found {value!r:.60}")
    return float(value)


def parameter_patterns(value: Union[str, Sequence[str], None]) -> Optional[list]:
    """The deviations to identify: glob patterns as one comma-separated string (as
    ``pm-calibrate --parameters``) or a list of strings; None: the default set."""
    if value is None:
        return None
    if isinstance(value, str):
        return [p.strip() for p in value.split(",") if p.strip()]
    if isinstance(value, (list, tuple)) and all(isinstance(p, str) for p in value):
        return [p.strip() for p in value if p.strip()]
    raise ProblemError(
        "parameters",
        "expected glob patterns of the deviations to identify, a comma-separated string or a list of strings "
        f"(e.g. 'base_joint_*,leg_offset_*'), found {type(value).__name__} {value!r:.60}",
    )


def default_calibration_outdir(problem: Problem) -> Path:
    """``pm_results/<problem name>_calibration/``: where pm-calibrate writes without ``-o``."""
    return DEFAULT_OUTPUT_ROOT / f"{problem.name}_calibration"


def calibrate(
    problem: ProblemLike,
    measurements: Any,
    outdir: Optional[PathLike] = None,
    parameters: Union[str, Sequence[str], None] = None,
    threshold: Optional[float] = None,
    max_iter: Optional[int] = None,
) -> Any:
    """Identify the geometric deviations of ``problem``'s machine (a path, a mapping or a
    Problem) from ``measurements`` (a CSV path, :mod:`casadi_pm.spec.measurements`, or a
    ``Measurements``) by Gauss-Newton on the closure (:mod:`casadi_pm.precision.calibration`).

    Args:
        problem: the machine as drawn: a Problem, a problem file path or a parsed mapping.
        measurements: a measurement CSV's path or a ``Measurements``.
        outdir: write calibration.json, calibration.md and calibrated.yaml there.
        parameters: glob patterns of the deviations to identify (default: those with a
            tolerance, else all), a list or one comma-separated string.
        threshold: relative singular value below which a combination is unidentifiable (default 1e-8).
        max_iter: Gauss-Newton iterations (default 30).

    Returns:
        A ``CalibrationResult`` whose ``calibrated`` is the calibrated problem mapping (when
        the problem's file or mapping is known).
    """
    from .output.calibration_outputs import CALIBRATION_FILES, raw_mapping, write_calibration
    from .precision import calibration as cal
    from .spec.measurements import Measurements, read_measurements

    loaded = _problem(problem)  # validated first: a bad file is reported as pm-optimize would
    threshold, parameters = threshold_option(threshold), parameter_patterns(parameters)
    max_iter = _int_option(max_iter, "max_iter")
    raw = raw_mapping(problem if isinstance(problem, dict) else loaded)
    problem = loaded
    cal.check_supported(problem)
    if outdir is not None:
        check_writable(outdir)
        check_ownership(outdir, "calibration", CALIBRATION_FILES, option=None)
    if not isinstance(measurements, Measurements):
        if not isinstance(measurements, (str, os.PathLike)):
            raise ProblemError("measurements", f"expected a CSV file path, found {type(measurements).__name__}")
        measurements = read_measurements(measurements, problem.actuators, problem.platform.euler)
        measurements = crank_angles_in_radians(problem, measurements)
    result = cal.calibrate(
        problem,
        measurements,
        parameters=parameters,
        threshold=cal.SV_THRESHOLD if threshold is None else threshold,
        max_iter=cal.MAX_ITER if max_iter is None else max_iter,
    )
    if raw is not None:
        # a family's calibrated file is its template's DH loops (the deviations are those fields')
        result = replace(result, calibrated=cal.calibrated_mapping(problem, as_dh_loops(raw), result))
    if outdir is not None:
        write_calibration(result, Path(outdir))
    return result


ANGLE_ACTUATOR_FAMILIES = ("planar_3rrr", "rus_hexapod")  # their poses[].q are crank angles (spec/dh_template.py)


def crank_angles_in_radians(problem, measurements):
    """A measurement file of a degree file (``units: {angle: deg}``) whose family's actuators
    are crank angles holds them in degrees, as its ``poses[].q`` (and ``sigma_q``): turned into
    radians, as the loader turns the poses."""
    if problem.family not in ANGLE_ACTUATOR_FAMILIES or not problem.units.degrees:
        return measurements
    sigma = measurements.sigma
    if sigma is not None:
        sigma = sigma.copy()
        sigma[:, 2] = np.radians(sigma[:, 2])
    return replace(measurements, q=np.radians(measurements.q), sigma=sigma)


def select_calibration_poses(
    problem: ProblemLike,
    n: int,
    kind: str = "pose",
    outdir: Optional[PathLike] = None,
    parameters: Union[str, Sequence[str], None] = None,
) -> Any:
    """The ``n`` poses of ``problem``'s workspace where measuring makes the identification
    best conditioned (observability index O1, :func:`casadi_pm.precision.calibration.select_poses`).

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        n: how many poses.
        kind: ``pose`` (full poses measured) or ``point`` (the platform point only).
        outdir: write calibration_poses.csv (a measurement file to fill in) and calibration_poses.md there.
        parameters: glob patterns of the deviations to identify (as :func:`calibrate`).
    """
    from .output.calibration_outputs import SELECTION_FILES, write_selection
    from .precision import calibration as cal

    problem = _problem(problem)
    count = _int_option(n, "n")
    parameters = parameter_patterns(parameters)
    if outdir is not None:
        check_writable(outdir)
        check_ownership(outdir, "calibration-poses", SELECTION_FILES, option=None)
    selection = cal.select_poses(problem, count or 0, kind=kind, parameters=parameters)
    if outdir is not None:
        write_selection(problem, selection, Path(outdir))
    return selection
