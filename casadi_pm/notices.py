"""Lines a designer must see while a run works, on stderr even under ``--quiet``.

One place for them, so the CLI and a notebook get the same words: what the start violates
before a long solve, which slower path was taken.  Each line starts with ``casadi_pm:``
so it stands apart from IPOPT's own output.
"""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, ContextManager

# set by casadi_pm.progress when imported: clears the progress bars on the screen for the
# lines written inside it and redraws them after (no bar can exist before that import)
paused: Callable[[], ContextManager] = contextlib.nullcontext


def notice(*lines: str) -> None:
    """Print ``lines`` to stderr at once (flushed: a line is seen before a long computation)."""
    try:
        with paused():  # a progress bar on the screen is cleared first and redrawn after
            for line in lines:
                print(f"casadi_pm: {line}", file=sys.stderr)
            sys.stderr.flush()
    except (OSError, ValueError):  # a closed or full stderr must not stop the run
        pass
