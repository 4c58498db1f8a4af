"""Where the batches of a certificate's branch and bound are enclosed: in this process, or on
the workers of a Dask client the caller passes (``certify_box(..., client=...)``).

A runner takes a batch (``submit(lo, hi)``) and gives its verdicts back in submission order
(``result(handle)``); ``depth`` batches may be in flight at once, so a Dask runner keeps every
worker busy while this process learns from the batch before. Each worker builds the design's
:class:`~casadi_pm.certify.box_eval.BoxEvaluator` once per certification (the problem and the
design are scattered to the workers once) and keeps the last few.

Measured on this project's 2-core machine (6-D workspace box, 13571 boxes, the same
certificate every way): in-process 3.7-8.6 s; a LocalCluster of 2 threads 6.3 s (the NumPy
work is in small arrays and holds the GIL); of 2 processes 23 s, or 14.7 s with
``distributed.nanny.pre-spawn-environ`` emptied. Dask's workers get
``MALLOC_TRIM_THRESHOLD_=65536``, which turns off glibc's adaptive mmap threshold, so every
large temporary array is mapped and unmapped: the same evaluation in one process with that
variable took 132 ms of CPU instead of 44. Start workers without it (``dask.config.set(
{"distributed.nanny.pre-spawn-environ": {}})`` before the cluster) on a machine with cores
to spare.

In this process, a pool of threads (:class:`LocalRunner` with ``threads``, one per core, at
most 2): the batches of 256 boxes are arrays large enough that NumPy releases the GIL for
most of their work. Measured on the H-811-class box (given design, 28,651 boxes, the machine
shared at load 17-24): 8 batches in 4.2-4.7 s on one thread, 3.0-3.4 s on two; the whole
certificate 66 s wall (15.4 CPU s) on one, 58 s (13.2 CPU s) on two.
"""

from __future__ import annotations

import os
import uuid
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..design.pose_map import PoseMap
from .box_eval import BoxEvaluator

MAX_THREADS = 2
_WORKER_EVALUATORS: OrderedDict = OrderedDict()  # token -> BoxEvaluator, on each Dask worker
_KEPT = 4


def local_threads() -> int:
    """Threads of an in-process certificate: one per core, at most :data:`MAX_THREADS`."""
    return max(1, min(MAX_THREADS, os.cpu_count() or 1))


class LocalRunner:
    """Each batch enclosed here; with ``threads`` > 1, that many batches at once on a thread
    pool of this process (the NumPy work of a batch of 256 boxes is mostly in arrays large
    enough for NumPy to release the GIL; the evaluator holds no mutable state)."""

    def __init__(self, evaluator: BoxEvaluator, threads: int = 1):
        self.evaluator = evaluator
        self.depth = max(1, int(threads))
        self._pool = ThreadPoolExecutor(self.depth, thread_name_prefix="certify") if self.depth > 1 else None

    def submit(self, lo, hi, threshold=-np.inf, need=None):
        if self._pool is None:
            return self.evaluator.evaluate(lo, hi, threshold, need)
        return self._pool.submit(self.evaluator.evaluate, lo, hi, threshold, need)

    def result(self, handle):
        return handle if self._pool is None else handle.result()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


class DaskRunner:
    """Batches enclosed on the workers of ``client``; two in flight per worker."""

    def __init__(self, client, problem, design, length: float):
        workers = len(client.scheduler_info().get("workers", {}))
        if workers < 1:
            raise ValueError("certify: the Dask client has no workers")
        self.client = client
        self.depth = 2 * workers
        self.token = uuid.uuid4().hex
        self.length = float(length)
        self._problem, self._design = client.scatter([problem, design], broadcast=True)

    def submit(self, lo, hi, threshold=-np.inf, need=None):
        return self.client.submit(
            _evaluate_on_worker,
            self.token,
            self._problem,
            self._design,
            self.length,
            lo,
            hi,
            threshold,
            need,
            pure=False,
        )

    def result(self, handle):
        return handle.result()

    def close(self) -> None:
        self.client.cancel([self._problem, self._design])


def _evaluate_on_worker(token, problem, design, length, lo, hi, threshold, need):
    evaluator = _WORKER_EVALUATORS.get(token)
    if evaluator is None:
        evaluator = BoxEvaluator(PoseMap(problem), design, length)
        _WORKER_EVALUATORS[token] = evaluator
        while len(_WORKER_EVALUATORS) > _KEPT:
            _WORKER_EVALUATORS.popitem(last=False)
    return evaluator.evaluate(lo, hi, threshold, need)
