"""Results: the typed result (``types``) and how it is computed: the one place it is
assembled (``build``), the constraint re-checks (``constraints``), the diagnostics
(``diagnostics``), accuracy, precision, loads and dynamics sections, the start check and
the units of the numbers.  Files and pictures of it are :mod:`casadi_pm.output`'s."""

from .types import Result

__all__ = ["Result"]
