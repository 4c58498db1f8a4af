"""Dask clusters of separate processes for the search tests: ``dask scheduler`` and
single-threaded ``dask worker`` processes on 127.0.0.1."""

import os
import socket
import subprocess
import sys
from pathlib import Path


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_workers(address, n, timeout=60):
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(n, timeout=timeout)
        return client.run(os.getpid)  # worker address -> pid


def start_cluster(folder, n_workers):
    """(address, [scheduler, worker, ...] Popen, worker pids): single-threaded workers without
    nanny (a killed worker stays dead).  The caller stops them (:func:`stop_cluster`)."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "CASADI_PM_CODEGEN": "0"}
    quiet = {"cwd": folder, "env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port)]
    procs = [subprocess.Popen([*scheduler, "--no-dashboard"], **quiet)]
    try:
        for k in range(n_workers):
            worker = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--host", "127.0.0.1"]
            worker += ["--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{k}"]
            procs.append(subprocess.Popen([*worker, "--local-directory", str(Path(folder) / f"w{k}")], **quiet))
        return address, procs, wait_for_workers(address, n_workers)
    except BaseException:
        stop_cluster(procs)
        raise


def stop_cluster(procs):
    for p in reversed(procs):  # workers first, then the scheduler
        if p.poll() is None:
            p.terminate()
        try:
            p.wait(timeout=3)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
