"""Where the box search's local maximisations run (design/box_exchange.py, step 3): one after
the other in this process, or as one task each on the workers of a Dask engine
(search/cluster.py: ``--workers W`` / ``--scheduler ADDRESS`` with ``--starts`` on a box
workspace, or with ``--analyze-only``).

Each maximisation is a projected BFGS run (design/box_minimize.py) from one of the worst samples, independent of the
others, so they are mapped over the workers; each worker builds the problem's
:class:`~.box_exchange.BoxSearch` (its CasADi Functions) once per problem (the problem is
scattered once and keyed by a token) and keeps the last few. The local searches are
deterministic, so the poses found are the same wherever they run.
"""

from __future__ import annotations

import uuid
from collections import OrderedDict
from typing import List, Optional, Tuple

import numpy as np

_WORKER_SEARCHES: OrderedDict = OrderedDict()  # token -> BoxSearch, on each Dask worker
_KEPT = 4
FAILED = (RuntimeError, ValueError, FloatingPointError)  # a local search that fails leaves its sample


def refine_all(search, design, starts: List[Tuple[str, np.ndarray]]) -> List[np.ndarray]:
    """The local maximisers from ``starts`` ((kind, x0) pairs), in this process."""
    out = []
    for kind, x0 in starts:
        try:
            out.append(search.refine(kind, design, x0))
        except FAILED:
            continue
    return out


class DaskRefiner:
    """The local maximisations as Dask tasks on ``engine``'s workers; ``searcher``: the class
    each worker builds for the problem (BoxSearch, passed in: this module is imported by it)."""

    def __init__(self, engine, problem, searcher):
        self.client = engine.client
        self.token = uuid.uuid4().hex
        self.searcher = searcher
        [self._problem] = self.client.scatter([problem], broadcast=True)

    def refine_all(self, design, starts: List[Tuple[str, np.ndarray]]) -> List[np.ndarray]:
        futures = [
            self.client.submit(
                _refine_on_worker, self.token, self.searcher, self._problem, kind, design, x0, pure=False
            )
            for kind, x0 in starts
        ]
        return [x for x in self.client.gather(futures) if x is not None]


def _refine_on_worker(token, searcher, problem, kind, design, x0) -> Optional[np.ndarray]:
    search = _WORKER_SEARCHES.get(token)
    if search is None:
        search = searcher(problem)
        _WORKER_SEARCHES[token] = search
        while len(_WORKER_SEARCHES) > _KEPT:
            _WORKER_SEARCHES.popitem(last=False)
    try:
        return search.refine(kind, design, x0)
    except FAILED:
        return None
