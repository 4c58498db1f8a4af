"""Progress lines of a global search: ``search: task 7 of 16 finished, best 1.1467, 2 min
40 s elapsed, ~3 min left``.

The number of tasks is known only once every start is planned (its assembly modes
enumerated): until then the line says ``of at least N`` (the tasks of the starts planned
so far) and how many starts are planned.  The estimate left is the mean wall time of the
finished tasks times the tasks not finished, over the workers.  With a ``say`` callable
(the command line without ``--quiet``) a line follows every finished task; without one
(``--quiet``, a script) the line goes to stderr as a notice at most once per interval
(60 s, ``CASADI_PM_PROGRESS_INTERVAL`` seconds if set: :func:`casadi_pm.progress.interval_s`,
as the IPOPT heartbeat's and every long loop's), also while no task finishes."""

from __future__ import annotations

import math
import time
from typing import Callable, Optional

from ..notices import notice
from ..progress import elapsed_text, interval_s, rough_text


class Progress:
    def __init__(self, starts: int, workers: int, say: Optional[Callable[[str], None]] = None):
        self.starts, self.workers = int(starts), max(1, int(workers))
        self.say = say
        self.interval = interval_s()
        self.t0 = self.last = time.monotonic()
        self.planned = 0  # starts planned
        self.known = 0  # tasks of the planned starts (re-runs included)
        self.done = 0
        self.task_s = 0.0  # wall time of the finished tasks
        self.best: Optional[float] = None

    def planned_start(self, tasks: int) -> None:
        self.planned += 1
        self.known += int(tasks)

    def added(self, tasks: int = 1) -> None:
        """Tasks added after planning (a stopped task run again without budget)."""
        self.known += int(tasks)

    def finished(self, rec) -> None:
        self.done += 1
        self.task_s += float(rec.wall_s or 0.0)
        if rec.success and not rec.way_in and rec.objective is not None:
            self.best = rec.objective if self.best is None else min(self.best, rec.objective)
        self._emit(self.line(finished=True), force=self.say is not None)

    def tick(self) -> None:
        """While waiting: a line if the interval has passed (quiet runs only)."""
        if self.say is None:
            self._emit(self.line(finished=False), force=False)

    def _emit(self, line: str, force: bool) -> None:
        now = time.monotonic()
        if self.say is not None:
            if force:
                self.say(line)
            return
        if self.interval > 0 and now - self.last >= self.interval:
            self.last = now
            notice(line)

    def line(self, finished: bool) -> str:
        all_planned = self.planned >= self.starts
        total = f"{self.known}" if all_planned else f"at least {self.known}"
        head = (
            f"search: task {self.done} of {total} finished"
            if finished
            else f"search: {self.done} of {total} tasks finished"
        )
        if not all_planned:
            head += f" ({self.planned} of {self.starts} starts planned)"
        parts = [head, "best " + (f"{self.best:.6g}" if self.best is not None else "none yet")]
        parts.append(f"{elapsed_text(time.monotonic() - self.t0)} elapsed")
        left = self.known - self.done
        if self.done and left > 0:
            est = self.task_s / self.done * math.ceil(left / self.workers)
            parts.append(("" if all_planned else "at least ") + f"~{rough_text(est)} left")
        return ", ".join(parts)
