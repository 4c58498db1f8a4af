"""The Dask engine a run uses: a ``LocalCluster`` of single-threaded worker processes on
127.0.0.1 started (and closed) by the run, or a user's cluster at ``scheduler``.

One place starts it for every user: the global search's tasks (search/engine.py), and for a
box workspace the worst-pose local searches of the exchange (design/box_workers.py) and the
certificate's interval boxes (certify/runners.py), which a search on a box hands the same
client so the cluster is started once.

The local workers get Dask's ``distributed.nanny.pre-spawn-environ`` without
``MALLOC_TRIM_THRESHOLD_``: Dask sets it to 65536, which turns off glibc's adaptive mmap
threshold, so every large temporary array is mapped and unmapped; the certificate's interval
evaluation took 132 ms of CPU instead of 44 with it (certify/runners.py). The thread limits
(``OMP_NUM_THREADS`` and the like) are kept.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any, Iterator, Optional

from ..errors import SetupError


@dataclass
class Engine:
    """A running Dask client and what it is, in words."""

    client: Any
    cluster: Any  # the LocalCluster this run started, or None (a user's scheduler)
    description: str

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))


def start_engine(workers: Optional[int], scheduler: Optional[str], what: str = "the Dask engine") -> Engine:
    """A client of the cluster at ``scheduler``, else of a new LocalCluster of ``workers``
    single-threaded processes (SetupError when Dask is missing or the scheduler unreachable;
    ``what`` names the run in that message)."""
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - a dependency of the package
        raise SetupError(
            f"{what} needs Dask distributed ({exc}); pip install 'dask[distributed]' or use --workers 1"
        ) from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except Exception as exc:  # OSError, TimeoutError, ValueError for a malformed address
            raise SetupError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None
        return Engine(client, None, f"Dask scheduler {scheduler}")
    n = int(workers or 1)
    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)  # see the module docstring
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # no dashboard, and the scheduler's HTTP routes on a free port of 127.0.0.1:
            # with None it still binds 8787 and warns when another run holds it
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=40,
            preload=["casadi_pm.search.worker_setup"],  # the workers leave a Ctrl-C to this process
        )
    try:
        client = Client(cluster)
    except BaseException:
        cluster.close()
        raise
    return Engine(client, cluster, f"Dask LocalCluster ({n} single-threaded worker processes)")


def close_engine(engine: Optional[Engine]) -> None:
    """Close the client, and the cluster where this run started it."""
    if engine is None:
        return
    engine.client.close()
    if engine.cluster is not None:
        engine.cluster.close()


@contextlib.contextmanager
def engine_for(workers: Optional[int], scheduler: Optional[str]) -> Iterator[Optional[Engine]]:
    """An Engine for the run's ``workers`` / ``scheduler`` (None: in this process, when
    neither asks for more than one worker); closed on leaving."""
    if scheduler is None and (workers is None or int(workers) <= 1):
        yield None
        return
    engine = start_engine(workers, scheduler)
    try:
        yield engine
    finally:
        close_engine(engine)
