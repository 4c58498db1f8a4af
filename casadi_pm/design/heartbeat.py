"""A line of progress from inside IPOPT: nobody waits a minute without one.

IPOPT runs inside one C call; its iteration callback sees every iterate, so the line can
say where the solve is, not only that it still runs.  One iteration can itself take
minutes (a 729-pose orientation workspace: no callback for 18 min at iteration 55 while
MUMPS grew to 4 GB), so a watch thread (CasADi releases the GIL during the solve,
measured) says so when no line came for an interval.  :class:`Heartbeat` is that callback (a CasADi ``Callback``
named ``iteration_heartbeat``, given to ``nlpsol`` as ``iteration_callback``): at most one
line per interval (:func:`casadi_pm.progress.interval_s`: 60 s; ``CASADI_PM_PROGRESS_INTERVAL`` overrides it,
for tests and impatient designers) with the iteration, the elapsed time, the epigraph
objective t and the iterate's largest constraint violation, on stderr even under
``--quiet``.  A short solve prints nothing.
"""

from __future__ import annotations

import threading
import time

import casadi as ca
import numpy as np

from ..notices import notice
from ..progress import elapsed_text, interval_s


class Heartbeat(ca.Callback):
    """IPOPT's iteration callback printing a progress line at most every ``interval`` seconds."""

    def __init__(self, nx: int, ng: int, lbg, ubg, label: str, interval: float | None = None, stop_when=None):
        ca.Callback.__init__(self)
        # stop_when(x, t, violation) -> a reason to stop IPOPT (User_Requested_Stop) or None:
        # the search's basin stop (search/basin.py); the reason is kept in stop_reason
        self.stop_when = stop_when
        self.stop_reason: str | None = None
        self.nx, self.ng = nx, ng
        self.lbg, self.ubg = np.asarray(lbg, float), np.asarray(ubg, float)
        self.label = label
        self.interval = interval_s() if interval is None else interval
        self.start = self.last = time.monotonic()
        self.iteration = -1
        self.lines = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._watch: threading.Thread | None = None
        self.construct("iteration_heartbeat", {})

    def __enter__(self):
        """Start the watch thread (a line when an iteration outlasts the interval)."""
        if self.interval > 0:
            self._watch = threading.Thread(target=self._watching, name="casadi_pm-heartbeat", daemon=True)
            self._watch.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        if self._watch is not None:
            self._watch.join(timeout=5)
        return False

    def _watching(self):
        while not self._stop.wait(self.interval / 4):
            now = time.monotonic()
            with self._lock:
                if now - self.last < self.interval:
                    continue
                self.last = now
                self.lines += 1
            notice(
                f"{self.label}: IPOPT still in iteration {self.iteration + 1}, {elapsed_text(now - self.start)} "
                "(one iteration's linear algebra; the line above gave the last iterate)"
            )

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def _violation(self, arg) -> float:
        """The iterate's largest constraint violation (IPOPT's g against its bounds)."""
        g = np.asarray(arg[ca.nlpsol_out().index("g")], float).ravel()
        return max(float(np.max(self.lbg - g, initial=0)), float(np.max(g - self.ubg, initial=0)))

    def eval(self, arg):
        self.iteration += 1
        t = float(arg[ca.nlpsol_out().index("f")])
        viol = self._violation(arg) if self.stop_when is not None else None
        if self.stop_when is not None:
            x = np.asarray(arg[ca.nlpsol_out().index("x")], float).ravel()
            reason = self.stop_when(x, t, viol)
            if reason:
                self.stop_reason = reason
                return [1]  # nonzero: IPOPT stops with User_Requested_Stop
        now = time.monotonic()
        with self._lock:
            due = now - self.last >= self.interval
            if due:
                self.last = now
                self.lines += 1
        if due:
            viol = self._violation(arg) if viol is None else viol
            notice(
                f"{self.label}: IPOPT iteration {self.iteration}, {elapsed_text(now - self.start)}, "
                f"objective (epigraph t) {t:.7g}, max constraint violation {viol:.2e}"
            )
        return [0]
