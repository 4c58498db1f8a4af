"""The words and numbers of report.md: numbers, vectors, points with units, Euler angles,
design values with their units (shared by the report, its warnings and the 3D view)."""

from __future__ import annotations

import math

from ..results.types import EulerAngles, Result
from ..results.units import with_unit


def _num(v) -> str:
    return "-" if v is None else f"{v:.6g}"


def vector_text(v) -> str:
    """``(0.1, 0, 1.2)``: a point, round-off below 1e-12 shown as 0."""
    return "(" + ", ".join(f"{float(x) if abs(float(x)) > 1e-12 else 0.0:.4g}" for x in v) + ")"


def point_text(v, unit: str) -> str:
    """``(17, -17, 91.5) mm``: a point with its length unit."""
    return with_unit(vector_text(v), unit)


def _deg(a) -> str:
    d = math.degrees(float(a))
    return f"{d if abs(d) > 1e-9 else 0.0:.4g}"  # round-off of an angle that is zero reads as 0


def euler_text(e: EulerAngles) -> str:
    """``Euler zyx (phi, psi, theta) = (90, 0, 0) deg``."""
    return f"Euler {e.convention} (phi, psi, theta) = ({', '.join(_deg(a) for a in (e.phi, e.psi, e.theta))}) deg"


def design_unit(result: Result, name: str) -> str:
    """The unit ``name``'s values are written in ("" a pure number or not known)."""
    return (result.design.units or {}).get(name, "")


def design_value(result: Result, name: str, v) -> str:
    """``60 mm``: a design value with its unit."""
    return with_unit(_num(v), design_unit(result, name))
