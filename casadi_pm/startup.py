"""The signals of a command-line process outside its run (the entry points of
``pm-optimize`` and ``pm-calibrate`` are in :mod:`casadi_pm.entry`).

A Ctrl-C while NumPy, CasADi and SciPy are imported (the first seconds of a run) or after
the run's outcome is known (the interpreter's shutdown) has nothing to clean up: it ends
the process with exit 130 and one line, never a traceback.  This module imports only the
standard library, so its handler is in place before those imports (``import casadi_pm``
loads the API lazily).  During the run (:func:`casadi_pm.cli.optimize.run_guarded`, through
:func:`run_phase`) a Ctrl-C is a KeyboardInterrupt again, and so is SIGTERM: the run's
cleanup (the figure workers, the Dask cluster, the staging folder) happens as for Ctrl-C.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

EXIT_INTERRUPTED = 130
_prog = None  # set by install(): this process is a command-line run


def _exit_now(signum, frame) -> None:
    with contextlib.suppress(Exception):  # a closed or full stdout: the exit code still says what happened
        sys.stdout.flush()
    with contextlib.suppress(OSError):
        os.write(2, f"{_prog}: interrupted\n".encode())
    os._exit(EXIT_INTERRUPTED)


def install(prog: str) -> None:
    """From now on a Ctrl-C ends this process at once: exit 130, one line on stderr."""
    global _prog
    _prog = prog
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _exit_now)


def _terminated(signum, frame) -> None:
    raise KeyboardInterrupt("by SIGTERM")


@contextlib.contextmanager
def run_phase():
    """While the block runs, Ctrl-C and SIGTERM raise KeyboardInterrupt (the run cleans up);
    afterwards :func:`install`'s handler again.  Does nothing unless :func:`install` ran (the
    CLI called from Python, e.g. by a test, keeps the caller's handlers)."""
    if _prog is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous_term = signal.signal(signal.SIGTERM, _terminated)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, _exit_now)
        signal.signal(signal.SIGTERM, previous_term)
