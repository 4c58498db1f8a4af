"""Lines a designer must see while a run works, on stderr even under ``--quiet``.

One place for them, so the CLI and a notebook get the same words: what the start violates
before a long solve, which slower path was taken.  They go through :mod:`logging`, on the
logger ``casadi_pm`` (:data:`LOGGER`; level WARNING for lines that start with ``warning``,
INFO for the others), whose default handler (:class:`StderrNotices`) writes each line to the
stderr of the moment as ``casadi_pm: <line>``, standing apart from IPOPT's own output.

A program that routes them itself (a file, its own format) calls :func:`route_to_logging`:
the default handler goes and the records propagate to the program's handlers;
``logging.getLogger("casadi_pm").setLevel(logging.WARNING)`` keeps the warnings only.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from typing import Callable, ContextManager

LOGGER = logging.getLogger("casadi_pm")

# set by casadi_pm.progress when imported: clears the progress bars on the screen for the
# lines written inside it and redraws them after (no bar can exist before that import)
paused: Callable[[], ContextManager] = contextlib.nullcontext


class StderrNotices(logging.Handler):
    """``casadi_pm: <line>`` for each line of a record, on ``sys.stderr`` as it is when the
    record comes (a test's capture, a redirected stream), flushed; the progress bars on the
    screen are cleared first and redrawn after.  A closed or full stderr must not stop the run."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = "".join(f"casadi_pm: {line}\n" for line in record.getMessage().split("\n"))
            with paused():
                sys.stderr.write(text)
                sys.stderr.flush()
        except (OSError, ValueError):
            pass


DEFAULT_HANDLER = StderrNotices()
LOGGER.addHandler(DEFAULT_HANDLER)
LOGGER.propagate = False  # the default handler speaks; a program's root handlers would repeat every line
if LOGGER.level == logging.NOTSET:
    LOGGER.setLevel(logging.INFO)  # the notices that are not warnings are meant to be seen too


def route_to_logging() -> None:
    """Leave the notices to the program's own logging: the default stderr handler removed,
    the records propagated to the root logger's handlers."""
    LOGGER.removeHandler(DEFAULT_HANDLER)
    LOGGER.propagate = True


def notice(*lines: str) -> None:
    """Say ``lines`` at once (one record; flushed: a line is seen before a long computation)."""
    if not lines:
        return
    level = logging.WARNING if any(line.startswith("warning") for line in lines) else logging.INFO
    LOGGER.log(level, "\n".join(lines))
