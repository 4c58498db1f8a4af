"""Preloaded by each worker process of the search's LocalCluster (``dask_setup`` is Dask's
preload hook): a Ctrl-C at the terminal reaches the whole process group, and a worker
would print a traceback of its event loop; it is the main process's to handle (it stops
the cluster, which ends the workers)."""

from __future__ import annotations

import signal
import threading


def dask_setup(worker) -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
