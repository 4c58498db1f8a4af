# CasADi as mypy reads it here: untyped.  The annotations CasADi ships (casadi.pyi) type SX and DM but
# leave MX out of most signatures, so every MX passed to mtimes, vertcat, a Function call or nlpsol is
# an error to mypy (about 50 false reports over casadi_pm); pyproject's mypy_path puts this stub first.
from typing import Any

def __getattr__(name: str) -> Any: ...
