"""Kinematic calibration (being split into one module per concept)."""

from .model import (
    MAX_ITER,
    SV_THRESHOLD,
    CalibrationResult,
    Combination,
    IdentificationModel,
    PoseCandidates,
    PoseSelection,
    Residuals,
    _Residuals,
    calibrate,
    calibrated_mapping,
    check_supported,
    observability,
    render_markdown,
    select_poses,
    selection_markdown,
)

__all__ = [
    "MAX_ITER",
    "SV_THRESHOLD",
    "CalibrationResult",
    "Combination",
    "IdentificationModel",
    "PoseCandidates",
    "PoseSelection",
    "Residuals",
    "_Residuals",
    "calibrate",
    "calibrated_mapping",
    "check_supported",
    "observability",
    "render_markdown",
    "select_poses",
    "selection_markdown",
]
