"""Progress of long work while it runs: a bar on a terminal, a line an interval elsewhere.

A long loop (every pose's assembly modes or inverse kinematics, the Monte Carlo's samples,
a calibration's Gauss-Newton iterations, the choice of calibration poses) steps a
:class:`Progress`:

* stderr is a terminal and the run is not quiet: a tqdm bar on stderr, shown once the work
  has run :data:`BAR_DELAY_S` (3 s; never for shorter work), redrawn at least every second
  also while one step lasts (its elapsed time keeps counting), removed when the work ends;
* otherwise (``--quiet``, stderr a pipe or a log file, a notebook): one line on stderr per
  interval (:func:`interval_s`: 60 s, ``CASADI_PM_PROGRESS_INTERVAL`` seconds if set), the
  first after one interval, also while one step lasts longer (a watch thread), so nobody
  waits an interval without a line, and work shorter than it prints nothing:
  ``casadi_pm: Monte Carlo: 4,000 of 10,000 samples, 1 min 05 s elapsed, ~1 min left``,
  ``casadi_pm: calibration (Gauss-Newton): 3 of <=30 iterations, cost 0.00123, 40 s elapsed``
  (``<=``: an upper bound, no estimate left).  Interval 0: a line per step, no watch.

Quiet is the command lines' ``--quiet`` (and ``casadi_pm.optimize(quiet=True)``, a search):
:func:`quiet` turns the bars into lines for the work inside it.  :func:`paused` lets a
notice (:mod:`.notices`) clear the bars, print, and redraw them.

Why tqdm for the bar: maintained for over a decade and widely used, no dependencies of
its own, writes to any stream (here stderr, never the summary on stdout), fits the bar to
the terminal's width with an ASCII fallback, computes the rate and the time left from a
smoothed rate, and clears and redraws its bars around other output
(``tqdm.external_write_mode``).  It is imported only when a bar is shown.  The lines are
this module's own: tqdm's non-terminal output is carriage-return frames, not lines.
"""

from __future__ import annotations

import contextlib
import functools
import math
import multiprocessing
import os
import sys
import threading
import time
from typing import Any, Dict, Iterator, Optional

import casadi_pm.notices as notices  # (as a module: its `paused` hook is set below)

INTERVAL_S = 60.0  # a line at most this often (and at least this often while work runs) off a terminal
BAR_DELAY_S = 3.0  # a bar only for work that has run this long
BAR_REDRAW_S = 1.0  # a shown bar redrawn at least this often, also while one step lasts
WATCH_MIN_S = 0.05  # the watch wakes at most this often (a tiny test interval must not spin a core)

_quiet = False
_bars = 0  # bars on the screen now (a notice clears them first)
_bars_lock = threading.Lock()


def interval_s() -> float:
    """The period of the progress lines: ``CASADI_PM_PROGRESS_INTERVAL`` seconds if set and valid, else 60."""
    text = os.environ.get("CASADI_PM_PROGRESS_INTERVAL", "")
    try:
        value = float(text)
    except ValueError:
        return INTERVAL_S
    return value if 0 <= value < 1e9 else INTERVAL_S


def elapsed_text(seconds: float) -> str:
    """``45 s``, ``3 min 05 s``."""
    if seconds < 60:
        return f"{seconds:.0f} s"
    return f"{int(seconds // 60)} min {int(seconds % 60):02d} s"


def plural(unit: str) -> str:
    """``sample`` -> ``samples``, ``box`` -> ``boxes``."""
    return unit + ("es" if unit.endswith(("s", "x", "sh", "ch")) else "s")


def rough_text(seconds: float) -> str:
    """An estimate's words: ``40 s``, ``3 min``, ``1 h 20 min``."""
    if seconds < 60:
        return f"{max(1, round(seconds / 5) * 5):.0f} s"
    minutes = round(seconds / 60)
    if minutes < 60:
        return f"{minutes} min"
    return f"{minutes // 60} h {minutes % 60:02d} min"


@contextlib.contextmanager
def quiet(on: bool = True) -> Iterator[None]:
    """Inside: progress as lines, never a bar (``on`` False leaves an outer quiet in force)."""
    global _quiet
    before = _quiet
    _quiet = before or bool(on)
    try:
        yield
    finally:
        _quiet = before


def is_quiet() -> bool:
    return _quiet


@contextlib.contextmanager
def paused() -> Iterator[None]:
    """Clear the bars on the screen for the writes inside, redraw them after (nothing to do,
    and tqdm not imported, while no bar is shown)."""
    if not _bars:
        yield
        return
    from tqdm import tqdm

    with tqdm.external_write_mode(file=sys.stderr):
        yield


@functools.cache
def _bar_class():
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0  # no tqdm monitor thread: the watch of :class:`Progress` redraws

    return Bar


notices.paused = paused  # a notice clears the bars and redraws them


def _stderr_is_terminal() -> bool:
    """stderr is a terminal of this process's own: not a worker process started by another
    (a Dask worker of a search shares its parent's terminal, where the search writes its
    lines; its progress goes as lines)."""
    if multiprocessing.parent_process() is not None:
        return False
    try:
        return sys.stderr is not None and sys.stderr.isatty()
    except (AttributeError, ValueError, OSError):  # replaced or closed stderr
        return False


class Progress:
    """Progress of one loop of ``total`` steps (``bound``: at most ``total``) counted in ``unit``s.

    ``with Progress("Monte Carlo", 10000, "sample") as prog: ... prog.step(500)``; a step
    may carry words shown with the count (``prog.step(cost="0.00123")``)."""

    def __init__(self, label: str, total: int, unit: str, bound: bool = False, interval: Optional[float] = None):
        self.label, self.total, self.unit, self.bound = label, int(total), unit, bool(bound)
        self.interval = interval_s() if interval is None else float(interval)
        self.bar_mode = not _quiet and _stderr_is_terminal()
        self.delay = min(BAR_DELAY_S, self.interval) if self.bar_mode else self.interval
        self.n = 0
        self.info: Dict[str, str] = {}
        self.t0 = self.last = time.monotonic()
        self.lines = 0  # lines written (off a terminal)
        self._bar: Any = None  # the tqdm bar, made when first shown
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._watch: Optional[threading.Thread] = None

    def __enter__(self) -> Progress:
        period = min(BAR_REDRAW_S, self.interval / 4) if self.bar_mode else self.interval / 4
        if period > 0:  # interval 0: a line per step, nothing to watch
            period = max(period, WATCH_MIN_S)
            self._watch = threading.Thread(target=self._watching, args=(period,), name="casadi_pm-progress")
            self._watch.daemon = True
            self._watch.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._watch is not None:
            self._watch.join(timeout=5)
        with self._lock:
            if self._bar is not None:
                with contextlib.suppress(OSError, ValueError):  # a closed stderr: nothing to clear
                    self._close_bar()

    def step(self, n: int = 1, **info) -> None:
        """``n`` more steps done; ``info``: words to show with the count (name: value)."""
        with self._lock:
            self.n += int(n)
            self.info.update({k.replace("_", " "): str(v) for k, v in info.items()})
        self._show()

    def note(self, **info) -> None:
        """Words shown with the count from now on (``pose=12``), no step."""
        with self._lock:
            self.info.update({k.replace("_", " "): str(v) for k, v in info.items()})

    # ----------------------------------------------------------------- output

    def _watching(self, period: float) -> None:
        while not self._stop.wait(period):
            self._show()

    def _show(self) -> None:
        now = time.monotonic()
        if now - self.t0 < self.delay:
            return
        if self.bar_mode:
            with self._lock:
                if self._stop.is_set():
                    return
                try:
                    self._draw_bar()
                except (OSError, ValueError):  # a closed or full stderr must not stop the work
                    self.bar_mode = False
                    self.delay = self.last = math.inf  # nor turn into lines on it
            return
        with self._lock:
            if now - self.last < self.interval:
                return
            self.last = now
            self.lines += 1
            text = self.line(now)
        notices.notice(text)

    def line(self, now: Optional[float] = None) -> str:
        """``Monte Carlo: 4,000 of 10,000 samples, 1 min 05 s elapsed, ~1 min left``."""
        elapsed = (time.monotonic() if now is None else now) - self.t0
        total = f"<={self.total:,}" if self.bound else f"{self.total:,}"
        parts = [f"{self.label}: {self.n:,} of {total} {plural(self.unit)}"]
        parts += [f"{k} {v}" for k, v in self.info.items()]
        parts.append(f"{elapsed_text(elapsed)} elapsed")
        if not self.bound and 0 < self.n < self.total:
            parts.append(f"~{rough_text(elapsed / self.n * (self.total - self.n))} left")
        return ", ".join(parts)

    def _draw_bar(self) -> None:
        """Under ``self._lock``: the bar made on its first showing, then brought to the count."""
        global _bars
        postfix = ", ".join(f"{k} {v}" for k, v in self.info.items())
        if self._bar is None:
            desc = f"{self.label}, <={self.total:,} {plural(self.unit)}" if self.bound else self.label
            self._bar = _bar_class()(
                total=None if self.bound else self.total,
                initial=self.n,
                desc=desc,
                unit=f" {self.unit}",
                file=sys.stderr,
                leave=False,
                dynamic_ncols=True,
                mininterval=0.2,
                smoothing=0.3,
                postfix=postfix or None,
                delay=math.inf,  # drawn below, once its clock is set
            )
            with _bars_lock:
                _bars += 1
            self._bar.start_t -= time.monotonic() - self.t0  # elapsed (and the first rate) from the work's start
            self._bar.delay = 0
            self._bar.refresh()
            return
        if postfix:
            self._bar.set_postfix_str(postfix, refresh=False)
        if self.n > self._bar.n:
            self._bar.update(self.n - self._bar.n)  # redraws at most every mininterval
        else:
            self._bar.refresh()  # the same count: its elapsed time moves on

    def _close_bar(self) -> None:
        global _bars
        bar, self._bar = self._bar, None
        with _bars_lock:
            _bars -= 1
        bar.close()
