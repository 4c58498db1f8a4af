"""What a calibration and a pose selection return: the identified deviations with their
covariance and what could not be identified (:class:`CalibrationResult`, ``to_json()`` is
calibration.json), a combination the measurements cannot see (:class:`Combination`), the
residual statistics (:class:`Residuals`) and the chosen poses (:class:`PoseSelection`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np

SV_THRESHOLD = 1e-8  # relative to the largest singular value: below it a direction is unidentifiable


@dataclass(frozen=True)
class Combination:
    """A parameter combination the measurements cannot identify."""

    description: str
    components: Tuple[Tuple[str, float], ...]  # (parameter, coefficient), unit vector in the scaled parameters
    recognised: bool  # a named motion of the frames (True) or a bare null direction (False)

    def formula(self, terms: int = 8) -> str:
        shown = [(n, c) for n, c in self.components if abs(c) >= 0.05 * abs(self.components[0][1])][:terms]
        text = " ".join(f"{'+' if c >= 0 else '-'} {abs(c):.3g} {n}" for n, c in shown).lstrip("+ ")
        more = len([c for _, c in self.components if abs(c) > 1e-12]) - len(shown)
        return text + (f" + ... ({more} more)" if more > 0 else "")


@dataclass(frozen=True)
class Residuals:
    rms: float  # natural units (leg length or point distance), unweighted
    max: float
    weighted_rms: float  # of the whitened residuals (~1 at the noise level when sigmas are given)


@dataclass(frozen=True)
class CalibrationResult:
    """Everything a calibration found; ``to_json()`` is calibration.json."""

    problem: str
    kind: str  # "pose" or "point"
    method: str
    n_measurements: int
    n_equations: int
    parameters: Tuple[str, ...]  # the identified deviations (columns), in order
    scale: np.ndarray  # reference scale of each parameter (tolerance or 1)
    estimate: np.ndarray  # identified deviation of each parameter (minimum-norm in the scaled parameters)
    std: np.ndarray  # standard deviation of each estimate (0 along what cannot be identified)
    covariance: np.ndarray
    singular_values: np.ndarray  # of the whitened, scaled identification Jacobian at the estimate
    threshold: float  # relative singular-value threshold
    rank: int
    identifiable_basis: np.ndarray  # (n, rank) orthonormal, scaled parameters: the identifiable combinations
    unidentifiable: Tuple[Combination, ...]
    before: Residuals
    after: Residuals
    variance_factor: float  # s0^2 of the fit
    weighted: bool  # sigma columns were given
    iterations: int
    converged: bool
    observability: Dict[str, float]
    residual_unit: str
    weakest: Optional[Tuple[Combination, float]] = None  # least well identified combination, its std (scaled)
    leg_offsets: Dict[str, float] = field(default_factory=dict)
    calibrated: Optional[dict] = None  # the calibrated problem mapping (calibrated.yaml)
    warnings: Tuple[str, ...] = ()  # what makes the estimate doubtful (see :func:`fit_warnings`)
    outliers: Tuple[Tuple[int, float], ...] = ()  # (file line, residual / robust scale) of suspect rows

    def deviation(self, name: str) -> float:
        return float(self.estimate[self.parameters.index(name)])

    def to_json(self) -> dict:
        return {
            "problem": self.problem,
            "kind": self.kind,
            "method": self.method,
            "n_measurements": self.n_measurements,
            "n_equations": self.n_equations,
            "residual_unit": self.residual_unit,
            "weighted": self.weighted,
            "variance_factor": self.variance_factor,
            "iterations": self.iterations,
            "converged": self.converged,
            "residuals": {"before": vars(self.before), "after": vars(self.after)},
            "identifiability": {
                "threshold": self.threshold,
                "rank": self.rank,
                "n_parameters": len(self.parameters),
                "singular_values": self.singular_values.tolist(),
                "observability": self.observability,
                "unidentifiable": [
                    {
                        "description": c.description,
                        "recognised": c.recognised,
                        "formula": c.formula(),
                        "components": dict(c.components),
                    }
                    for c in self.unidentifiable
                ],
            },
            "parameters": {
                n: {"estimate": float(e), "std": float(s), "scale": float(sc)}
                for n, e, s, sc in zip(self.parameters, self.estimate, self.std, self.scale)
            },
            "weakest": None
            if self.weakest is None
            else {
                "formula": self.weakest[0].formula(),
                "components": dict(self.weakest[0].components),
                "std_scaled": self.weakest[1],
                "about": "the identifiable combination of the scaled parameters (deviation / scale) with the "
                "largest standard deviation: the direction of the smallest identifiable singular value",
            },
            "covariance": self.covariance.tolist(),
            "leg_offsets": self.leg_offsets,
            "warnings": list(self.warnings),
            "outliers": [{"line": line, "residual_over_robust_scale": v} for line, v in self.outliers],
        }


@dataclass(frozen=True)
class PoseSelection:
    """The N workspace poses that make the identification best conditioned."""

    kind: str
    indices: Tuple[int, ...]  # into the problem's poses
    points: np.ndarray  # (N, 3)
    euler: np.ndarray  # (N, 3)
    q: np.ndarray  # (N, m) nominal actuator values (inverse kinematics of the drawing)
    index: Dict[str, float]  # O1, O3 (smallest singular value), condition of the selected set
    index_all: Dict[str, float]  # the same for every usable candidate pose
    rank: int
    n_candidates: int
    skipped: Tuple[str, ...]  # candidate poses left out and why
