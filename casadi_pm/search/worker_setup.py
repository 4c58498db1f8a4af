"""Preloaded by each worker process of the search's LocalCluster (``dask_setup`` is Dask's
preload hook): a Ctrl-C at the terminal reaches the whole process group, and a worker
would print a traceback of its event loop; it is the main process's to handle (it stops
the cluster, which ends the workers).  The modules a task runs are imported here, while
the cluster starts and the main process plans the first starts (search/early_plans.py),
not by the first task (2.8 s measured on 2 shared cores)."""

from __future__ import annotations

import importlib
import signal
import threading

TASK_MODULES = (
    "casadi_pm.numeric.analysis",
    "casadi_pm.design.optimize",
    "casadi_pm.design.exchange",
    "casadi_pm.design.box_exchange",  # a box workspace's local searches (design/box_workers.py)
    "casadi_pm.certify.box_eval",  # and its certificate's boxes (certify/runners.py)
)


def dask_setup(worker) -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in TASK_MODULES:  # see the module docstring
        importlib.import_module(name)
