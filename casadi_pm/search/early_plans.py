"""Start plans made in this process while the Dask cluster starts.

A LocalCluster takes seconds to start (worker processes spawned, Dask and casadi_pm
imported: 2.3-7.7 s measured on 2 shared cores), and the search can order its tasks only
once every start is planned (search/mlsl.py).  So a thread plans the starts in order here
meanwhile (:func:`~.tasks.plan_start`, the function the workers run, with this process's
Analyzer, which the best task's re-run uses again); once the cluster answers, the thread
stops after its current start and the engine submits the rest to the workers.  The plans
are the same whichever process makes them (the same function of the same arguments)."""

from __future__ import annotations

import threading
from typing import List

from .tasks import StartPlan, plan_start


class EarlyPlans:
    """``with EarlyPlans(problem, designs, modes_per_start) as early: ...``; ``early.stop()``
    -> the plans made (starts 0..k-1, in order)."""

    def __init__(self, problem, designs, modes_per_start=None):
        self.problem, self.designs, self.modes_per_start = problem, designs, modes_per_start
        self.plans: List[StartPlan] = []
        self._halt = threading.Event()
        self._thread = threading.Thread(target=self._run, name="casadi_pm-early-plans", daemon=True)

    def _run(self) -> None:
        for i, design in enumerate(self.designs):
            if self._halt.is_set():
                return
            self.plans.append(plan_start(self.problem, i, list(map(float, design)), self.modes_per_start))

    def __enter__(self):
        self._thread.start()
        return self

    def stop(self) -> List[StartPlan]:
        """Stop after the current start; the plans made until then."""
        self._halt.set()
        self._thread.join()
        return list(self.plans)

    def __exit__(self, *exc):
        self._halt.set()  # an interrupted start: the thread ends after its current start
        return False
