"""The PNG figures of a run drawn in worker processes, beside the main work.

On a small problem the figures cost more than the solve (the paper's example, measured
by benchmarks/run.py: designs.png ~1.0 s, history.png ~0.45 s, about 0.4 s of that
importing matplotlib, against 0.16 s of IPOPT).  A :class:`FigurePool` started when a
run starts forks up to :data:`WORKERS` processes that import matplotlib while the main
process analyses and solves; when the result is known each PNG is drawn in a worker,
while the main process writes view.html, result.json and report.md: the figures then
take the longest of them, not their sum.

The workers ignore SIGINT (a Ctrl-C is the main process's to handle: it stops the pool),
die with the main process however it ends (``PR_SET_PDEATHSIG`` on Linux, a thread
watching the parent's pid elsewhere) and do not hold its standard output and error (a
caller reading them to the end would wait for orphaned workers), and draw into the
staging folder of the output set, so a figure still lands with the others or not at all.
An error in a worker is raised again in the main process.  Where
processes cannot be forked (no ``fork`` start method) or ``CASADI_PM_FIGURE_WORKERS=0``,
the figures are drawn in the main process, one after the other.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, List, Optional

from ..errors import OutputError

WORKERS = 2  # designs.png (the 3D panels) and the rest: the two longest jobs side by side
ENV = "CASADI_PM_FIGURE_WORKERS"


PR_SET_PDEATHSIG = 1  # linux/prctl.h
PARENT_POLL_S = 0.5


def _die_with_parent(parent: int) -> None:
    """This worker ends when ``parent`` does: the kernel sends SIGKILL on Linux; elsewhere a
    daemon thread polls the parent's pid."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:  # the parent died before the call: nobody would signal us
                    os._exit(0)
                return
        except (OSError, AttributeError):  # no prctl: the thread below
            pass

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(0)

    threading.Thread(target=watch, name="casadi_pm-parent-watch", daemon=True).start()


def _detach_standard_streams() -> None:
    """stdout and stderr to /dev/null: a worker writes its figures and reports through the pool."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        for target in (1, 2):
            os.dup2(fd, target)
        os.close(fd)
    except OSError:  # only a courtesy to the caller: the worker works without it
        pass


def _worker_start(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent)
    _detach_standard_streams()
    # the import is the point: done while the main process still solves
    import io

    import matplotlib.backends.backend_agg
    import matplotlib.figure
    import mpl_toolkits.mplot3d.art3d  # noqa: F401

    # and a first drawing: the font files, the 3D axes and the PNG writer load on first use
    # (measured on the paper's example: both PNGs written 0.38 s after they were asked for
    # without it, ~0.2 s with it)
    try:  # only saves time: a failure here must not take the worker down
        fig = matplotlib.figure.Figure(figsize=(1, 1))
        matplotlib.backends.backend_agg.FigureCanvasAgg(fig)
        fig.add_subplot(projection="3d").set_title("warm-up", fontsize=8)
        fig.savefig(io.BytesIO(), format="png", dpi=20)
    except Exception:  # the real drawing reports its own errors
        pass


def _warm() -> int:
    return os.getpid()


def _workers_wanted() -> int:
    raw = os.environ.get(ENV, "").strip()
    if not raw:
        return WORKERS
    try:
        return max(0, min(int(raw), 8))
    except ValueError:
        return WORKERS


class FigurePool:
    """Worker processes for figures; ``draw(fn, *args)`` runs ``fn(*args)`` in one of them
    (in the main process when there are none); ``wait()`` returns when every figure is
    written, raising the first error."""

    def __init__(self, workers: Optional[int] = None):
        n = _workers_wanted() if workers is None else workers
        self._executor: Optional[ProcessPoolExecutor] = None
        self._pending: List[Future] = []
        if n > 0 and "fork" in multiprocessing.get_all_start_methods():
            # fork: the workers start in milliseconds and inherit the imported package;
            # nothing in this process runs threads of its own yet when they are made
            self._executor = ProcessPoolExecutor(
                max_workers=n,
                mp_context=multiprocessing.get_context("fork"),
                initializer=_worker_start,
                initargs=(os.getpid(),),
            )
            for _ in range(n):
                self._pending.append(self._executor.submit(_warm))

    @property
    def parallel(self) -> bool:
        return self._executor is not None

    def draw(self, fn: Callable, *args) -> None:
        if self._executor is None:  # drawn now, its outcome kept like a worker's
            done: Future = Future()
            try:
                done.set_result(fn(*args))
            except Exception as exc:
                done.set_exception(exc)
            self._pending.append(done)
        else:
            self._pending.append(self._executor.submit(fn, *args))

    def wait(self, raise_errors: bool = True) -> None:
        """Every figure drawn so far is written (or failed); the first failure is raised
        unless ``raise_errors`` is False (the caller is already failing)."""
        pending, self._pending = self._pending, []
        try:
            for fut in pending:
                exc = fut.exception()
                if exc is not None and raise_errors:
                    raise exc
        except OSError as exc:
            raise OutputError(f"cannot write a figure: {exc.strerror or exc}") from None
        except BrokenProcessPool as exc:
            raise OutputError(f"a figure worker process died ({exc}); run again with {ENV}=0") from None

    def close(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None

    def __enter__(self) -> FigurePool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
