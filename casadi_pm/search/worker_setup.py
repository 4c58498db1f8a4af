"""Preloaded by each worker process of the search's LocalCluster (``dask_setup`` is Dask's
preload hook): a Ctrl-C at the terminal reaches the whole process group, and a worker
would print a traceback of its event loop; it is the main process's to handle (it stops
the cluster, which ends the workers).  The modules a task runs are imported here, while
the cluster starts and the main process plans the first starts (search/early_plans.py),
not by the first task (2.8 s measured on 2 shared cores).  A worker's own Dask log records
keep their one line and lose their traceback: on 2 loaded cores a worker's heartbeat timed
out at the end of a 6-RUS search and printed two tracebacks of Dask's TCP layer on the
run's stderr (the search itself had finished)."""

from __future__ import annotations

import importlib
import logging
import signal
import threading

TASK_MODULES = (
    "casadi_pm.numeric.analysis",
    "casadi_pm.design.optimize",
    "casadi_pm.design.exchange",
    "casadi_pm.design.box_exchange",  # a box workspace's local searches (design/box_workers.py)
    "casadi_pm.certify.box_eval",  # and its certificate's boxes (certify/runners.py)
)


class _LineOnly(logging.Filter):
    """A log record without its traceback (the line stays)."""

    def filter(self, record):
        record.exc_info, record.exc_text, record.stack_info = None, None, None
        return True


def dask_setup(worker) -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    line_only = _LineOnly()
    for name in ("distributed", "tornado", "asyncio", ""):
        for handler in logging.getLogger(name).handlers:
            handler.addFilter(line_only)
    for name in TASK_MODULES:  # see the module docstring
        importlib.import_module(name)
