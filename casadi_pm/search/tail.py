"""The best task's re-run started during the search's tail.

The run's final design is the best task's solve re-run in this process with the full
analysis (:func:`.driver.final_result`): a whole local solve, after the last task.  Once
nothing is left to submit and a worker is idle (the last tasks run on fewer workers than
there are), that core would idle until the end; so the re-run of the best task so far
starts then, in a thread of this process (IPOPT runs without the GIL), and the driver uses
it when that task belongs to the search's best optimum at the end (its objective and design
within the distinctness rule of the best member's: the same optimum), else re-runs the best
member as before.  A re-run is a deterministic function of the task's start design and
mode, so its Result is the one a re-run after the search would give."""

from __future__ import annotations

import threading
import time
from typing import Callable, Optional


def best_so_far(tasks):
    """The task the aggregation would call best now: the converged one of lowest objective
    (ties by start, mode), as :func:`.aggregate.cluster_optima` ranks them."""
    ok = [t for t in tasks if t.success and not t.way_in and t.objective is not None and t.final_design]
    return min(ok, key=lambda t: (t.objective, t.start, t.mode), default=None)


class TailRerun:
    """``offer(tasks)`` when a worker idles with nothing left to submit: the re-run of the best
    task so far starts in a thread (once); ``result_for(key)`` the Result if that task is
    ``key``, else None (the caller re-runs)."""

    def __init__(self, rerun: Callable):
        self.rerun = rerun
        self.key: Optional[tuple] = None
        self.started_s: Optional[float] = None  # time.perf_counter() at its start
        self.wall_s: Optional[float] = None
        self._value = None
        self._error: Optional[BaseException] = None
        self._thread: Optional[threading.Thread] = None

    def offer(self, tasks) -> None:
        if self._thread is not None:
            return
        best = best_so_far(tasks)
        if best is None:
            return
        self.key = (best.start, best.mode)
        self.started_s = time.perf_counter()
        self._thread = threading.Thread(target=self._run, args=(best,), name="casadi_pm-tail-rerun", daemon=True)
        self._thread.start()

    def _run(self, task) -> None:
        try:
            self._value = self.rerun(task)
        except BaseException as exc:  # handed to the caller, raised there as a re-run after the search would
            self._error = exc
        self.wall_s = time.perf_counter() - (self.started_s or 0.0)

    def result_for(self, keys):
        """The re-run's Result if its task is one of ``keys`` ((start, mode) pairs), waiting for
        it; None when it re-ran another task or never started."""
        if self._thread is None or self.key not in {tuple(k) for k in keys}:
            return None
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value
