"""Where the tasks of a global search run: in this process (``workers=1``), on a Dask
``LocalCluster`` started and closed by the run (default: one single-threaded worker
process per core), or on a user's Dask cluster (``scheduler="tcp://HOST:PORT"``).

:func:`run_tasks` plans every start (its assembly modes) and, as each plan arrives,
submits one task per (start, mode); results come back in completion order and are
returned sorted by (start, mode), so the outcome does not depend on the worker count.
Arguments carry the parsed problem itself (never a path); each worker builds or loads
its compiled libraries itself.  Dask resubmits a task whose worker died (``retries``
also covers a raised exception, though tasks record their errors instead of raising).

A task Dask gives up on (its workers kept dying) or a lost scheduler ends the run with
``EngineRun.incomplete`` saying why: the tasks finished until then are kept, the others
are not counted as failed solves.  A wait of :data:`STALL_REPORT_S` without a finished
task is reported (with the scheduler's worker count), and a cluster without workers for
:data:`NO_WORKERS_GIVE_UP_S` ends the run as incomplete.  Local workers never start
more processes than this machine has cores (:func:`available_cores`), and they leave a
Ctrl-C to this process (:mod:`.worker_setup`; this process stops them), so it does not
print a traceback from each.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import logging
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional

from ..errors import ProblemError
from . import budget as budgets
from .basin import basins_from
from .cluster import start_engine
from .early_plans import EarlyPlans
from .ledger import Ledger, describe
from .progress import Progress
from .tasks import StartPlan, TaskRecord, file_limits, plan_start, run_task, run_way_in

RETRIES = 3
STALL_REPORT_S = 30.0  # a wait this long without a finished task is reported, and again every as long
NO_WORKERS_GIVE_UP_S = 300.0  # a cluster without any worker this long: the run stops, incomplete
POLL_S = 0.1
# tasks in flight per worker: one running and one waiting on it, so a worker does not idle
# for the round trip of each submission (one per worker: the paper's 64-start search took
# 74.7 s against 62.0 s before the budget, in one run); the budget a task gets is then the
# one of the tasks finished before the previous submission
IN_FLIGHT_PER_WORKER = 2


@dataclass
class EngineRun:
    plans: List[StartPlan]
    tasks: List[TaskRecord]
    engine: str
    workers: int
    wall_s: float
    notes: List[str] = field(default_factory=list)
    incomplete: Optional[str] = None  # why the engine stopped before every task finished
    # where the engine's wall went: cluster_start_s (LocalCluster and Client), tasks_s (from the
    # first submission to the last result), close_s (client and cluster closed)
    timing: dict = field(default_factory=dict)
    skipped: List[TaskRecord] = field(default_factory=list)  # tasks not run (search/mlsl.py), with why
    mlsl: str = ""  # the order and skip rule, in words (mlsl.Schedule.describe)


def stamped(tasks, epoch0: float) -> None:
    """Each task's ``timing.ran_s``: [start, end] in seconds since ``epoch0`` (time.time() at
    the engine's start; the workers' clocks are this machine's, or a cluster's hosts')."""
    for t in tasks:
        tm = t.timing or {}
        began = tm.pop("epoch_s", None)
        if began is not None:
            tm["ran_s"] = [round(began - epoch0, 3), round(began - epoch0 + t.wall_s, 3)]


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not Linux
        return max(1, os.cpu_count() or 1)


def default_workers() -> int:
    return available_cores()


def progress_printer(stream=None) -> Callable[[str], None]:
    stream = stream or sys.stderr

    def say(line: str) -> None:
        print(line, file=stream, flush=True)

    return say


def run_tasks(
    problem,
    designs,
    modes_per_start=None,
    workers=None,
    scheduler=None,
    max_iter=None,
    progress: Optional[Callable[[str], None]] = None,
    way_in: bool = False,
    mlsl: bool = True,
    tail=None,
    shared=None,
) -> EngineRun:
    """Plan every start design of ``designs`` and solve the (start, mode) tasks in the order
    and with the skip rule of :class:`~.mlsl.Schedule` (``mlsl`` False: every task, in
    (start, mode) order); with ``way_in``, a start without assembly gets one task from its
    least-squares configuration (:func:`~.tasks.run_way_in`, mode -1).  ``tail``: a
    :class:`~.tail.TailRerun` offered the tasks once a worker idles with nothing left to submit.
    ``shared``: a running :class:`~.cluster.Engine` to use (and leave open) instead of one
    started for these tasks."""
    say = progress or (lambda line: None)
    report = progress  # None: the progress lines go to stderr at most once per interval
    t0, epoch0 = time.perf_counter(), time.time()
    if scheduler is None and workers is not None and int(workers) < 1:
        raise ProblemError("search.workers", f"expected a positive integer, found {workers}")
    notes: List[str] = []
    workers = capped_workers(workers, scheduler, notes, say)
    if shared is None and scheduler is None and (workers or default_workers()) == 1:
        prog = Progress(len(designs), 1, report)
        plans, tasks, sched = _run_in_process(problem, designs, modes_per_start, max_iter, say, way_in, prog, mlsl)
        stamped(tasks.ran, epoch0)
        wall = time.perf_counter() - t0
        return EngineRun(
            plans,
            tasks.ran,
            "in-process (no Dask)",
            1,
            wall,
            notes,
            timing={"tasks_s": round(wall, 3)},
            skipped=tasks.skipped,
            mlsl=sched.describe() if sched else "",
        )
    cluster = client = None
    interrupted = False
    incomplete: Optional[str] = None
    timing: dict = {}
    early = EarlyPlans(problem, designs, modes_per_start)  # the first starts planned here meanwhile
    try:
        early.__enter__()
        if shared is None:
            cluster, client, engine = start_cluster(workers, scheduler)
        else:  # the caller's engine (a search on a box keeps it for the exchange): not closed here
            client, engine = shared.client, shared.description
        n_workers = len(client.scheduler_info().get("workers", {}))
        timing["cluster_start_s"] = round(time.perf_counter() - t0, 3)
        pre = early.stop()
        timing["planned_here"] = len(pre)
        prog = Progress(len(designs), n_workers, report)
        with _dask_tracebacks_dropped():
            plans, tasks, incomplete, sched = _run_dask(
                client, problem, designs, modes_per_start, max_iter, say, way_in, prog, mlsl, pre, tail
            )
        timing["tasks_s"] = round(time.perf_counter() - t0 - timing["cluster_start_s"], 3)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        early.__exit__(None, None, None)
        # an interrupted cluster's shutdown, or a client's whose scheduler is gone (said in
        # ``incomplete``: the cancelled futures often come before the client's status changes),
        # only logs errors about connections nobody needs to read
        lost = incomplete is not None or (client is not None and client.status != "running")
        closing = time.perf_counter()
        close_cluster(None if shared is not None else client, cluster, interrupted or lost)
        timing["close_s"] = round(time.perf_counter() - closing, 3)
    stamped(tasks.ran, epoch0)
    wall = time.perf_counter() - t0
    return EngineRun(
        plans,
        tasks.ran,
        engine,
        n_workers,
        wall,
        notes,
        incomplete,
        timing,
        skipped=tasks.skipped,
        mlsl=sched.describe() if sched else "",
    )


def capped_workers(workers, scheduler, notes: List[str], say, what: str = "search"):
    """``workers``, capped at this machine's cores for a LocalCluster (said in ``notes`` and by ``say``)."""
    if scheduler is None and workers is not None and int(workers) > available_cores():
        # more single-threaded processes than cores only share the cores (and memory): capped
        notes.append(f"{int(workers)} workers asked for, {available_cores()} started (the cores of this machine)")
        say(f"{what}: {notes[-1]}")
        return available_cores()
    return workers


def start_cluster(workers, scheduler, what: str = "the search"):
    """(cluster or None, client, engine description): a client of the Dask scheduler at
    ``scheduler``, else of a LocalCluster of ``workers`` single-threaded worker processes on
    127.0.0.1 (default one per core; search/cluster.py starts it).  Shared by the search and
    the Pareto front's runs (search/pareto_run.py); :func:`close_cluster` ends it."""
    started = start_engine(int(workers or default_workers()), scheduler, what)
    return started.cluster, started.client, started.description


def close_cluster(client, cluster, silenced: bool) -> None:
    """Close ``client`` and ``cluster`` (either may be None); ``silenced``: after an interrupt
    or a lost scheduler, Dask's shutdown logs only errors about connections nobody needs."""
    with _dask_logs_silenced(silenced):
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


class _NoTraceback(logging.Filter):
    """Keeps a log record's line, drops its traceback: while a scheduler is lost, Dask's
    client logs a traceback per reconnection attempt (20 s of them) before the engine can
    say "search incomplete" in one line."""

    def filter(self, record):
        record.exc_info, record.exc_text, record.stack_info = None, None, None
        return True


@contextlib.contextmanager
def _dask_tracebacks_dropped():
    handlers = {h for name in ("distributed", "tornado", "asyncio", "") for h in logging.getLogger(name).handlers}
    drop = _NoTraceback()
    for h in handlers:
        h.addFilter(drop)
    try:
        yield
    finally:
        for h in handlers:
            h.removeFilter(drop)


@contextlib.contextmanager
def _dask_logs_silenced(silenced: bool):
    # every logger of the hierarchy: distributed's configuration gives its children (e.g.
    # distributed.client) levels of their own, which the parent's level does not override
    names = [
        name
        for name in ["distributed", "tornado", "asyncio", *logging.root.manager.loggerDict]
        if name.split(".")[0] in ("distributed", "tornado", "asyncio")
    ]
    loggers = [logging.getLogger(name) for name in dict.fromkeys(names)] if silenced else []
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _run_in_process(problem, designs, modes_per_start, max_iter, say, way_in=False, prog=None, mlsl=True):
    """Every start planned first (the number of tasks is then known), then the tasks in the
    schedule's order, one at a time (so every decision sees the tasks ranked before it)."""
    prog = prog or Progress(len(designs), 1, None)
    plans = []
    for i, design in enumerate(designs):
        plan = plan_start(problem, i, design, modes_per_start)
        plans.append(plan)
        _say_plan(say, plan)
        prog.planned_start(len(plan.modes) + (1 if way_in and not plan.modes else 0))
    file_iter, file_wall = file_limits(problem, max_iter)
    done = Ledger(problem, designs, say, prog)
    done.plan(plans, mlsl)
    sched = done.schedule
    while True:
        batch = done.take(1)
        if not batch:
            break
        ((i, mode),) = batch
        tasks = done.ran
        budget = budgets.budget_from(tasks, file_iter, file_wall)
        rec = run_task(problem, i, designs[i], mode, max_iter, budget, basins_from(tasks))
        if rec.stopped and budgets.near_best(rec, tasks):
            say(f"search: {describe(rec)}; run again without budget: {_near_text(rec, tasks)}")
            first = rec
            rec = run_task(problem, i, designs[i], mode, max_iter, None)
            _rerun_record(rec, first, tasks)
        done.add(rec)
    if way_in:
        for plan in plans:
            if not plan.modes:
                rec = run_way_in(problem, plan.start, designs[plan.start], max_iter)
                done.ran.append(rec)
                say(f"task {len(done.ran)}: way in: {describe(rec)}")
                prog.finished(rec)
    done.ran = _sorted(done.ran)
    done.skipped = _sorted(done.skipped)
    return plans, done, sched


def _near_text(rec, tasks) -> str:
    best = min(t.objective for t in tasks if t.success and not t.way_in and t.objective is not None)
    return (
        f"its stopped iterate's objective {rec.objective:.7g} is within {budgets.NEAR_BEST_RTOL:g} "
        f"(relative) of the best converged {best:.7g}"
    )


def _rerun_record(rec, first, tasks) -> None:
    """The re-run's record: its wall time counts the stopped attempt's too."""
    rec.budget = {
        "wall_s": None,
        "iterations": None,
        "rerun_after": first.stopped,
        "why": _near_text(first, tasks),
        "first_attempt_s": round(first.wall_s, 3),
    }
    rec.wall_s += first.wall_s


def _say_plan(say, plan):
    if plan.reason is not None:
        say(f"start {plan.start}: no task: {plan.reason}")


def _sorted(tasks):
    return sorted(tasks, key=lambda r: (r.start, r.mode))


def _run_dask(
    client, problem, designs, modes_per_start, max_iter, say, way_in=False, prog=None, mlsl=True, planned=(), tail=None
):
    """(plans, finished tasks, incomplete, schedule): ``incomplete`` None, or why the engine
    stopped early.

    ``planned``: the plans of the first starts, made in this process while the cluster
    started (:mod:`.early_plans`); every other plan is submitted at once; once all are in,
    the tasks are taken from the schedule (:class:`~.mlsl.Schedule`: best start first, near
    starts skipped) and at most
    IN_FLIGHT_PER_WORKER per worker are in flight, so each is submitted with the budget
    and the basins of the tasks finished before it."""
    from distributed import as_completed

    prog = prog or Progress(len(designs), 1, None)
    kinds = {}
    pending = as_completed()
    queue: List[tuple] = []  # (fn, i, mode, key, args) not scheduled: re-runs first, ways in
    running = [0]  # tasks in flight
    file_iter, file_wall = file_limits(problem, max_iter)
    done = Ledger(problem, designs, say, prog)
    tasks = done.ran

    def submit(fn, kind, i, mode, key, *args):
        fut = client.submit(
            fn, problem, i, *args, pure=False, retries=RETRIES, key=f"{key}-{os.getpid()}-{time.monotonic_ns()}"
        )
        kinds[fut.key] = (kind, i, mode)
        pending.add(fut)

    def slots() -> int:
        try:
            return IN_FLIGHT_PER_WORKER * max(1, len(client.scheduler_info().get("workers", {})))
        except Exception:  # the watch says what is wrong with the scheduler
            return IN_FLIGHT_PER_WORKER

    def fill() -> None:
        free = slots() - running[0]
        while queue and free > 0:
            fn, i, mode, key, args = queue.pop(0)
            submit(fn, "task", i, mode, key, *args)
            running[0] += 1
            free -= 1
        for i, mode in done.take(free):
            budget = budgets.budget_from(tasks, file_iter, file_wall)
            args = (list(map(float, designs[i])), mode, max_iter, budget, basins_from(tasks))
            submit(run_task, "task", i, mode, f"task-{i}-{mode['mode']}", *args)
            running[0] += 1

    plans: list = []
    firsts: dict = {}

    def planned_start(value) -> None:
        plans.append(value)
        _say_plan(say, value)
        i = value.start
        if way_in and not value.modes:
            queue.append((run_way_in, i, {"mode": -1}, f"way-in-{i}", (list(map(float, designs[i])), max_iter)))
        prog.planned_start(len(value.modes) + (1 if way_in and not value.modes else 0))
        if not mlsl:  # every task in (start, mode) order of the plans as they come, as before the rule
            done.plan([value], mlsl)
        elif len(plans) == len(designs):  # every start's merit known: the order
            done.plan(plans, mlsl)

    for value in planned:
        planned_start(value)
    for i, design in enumerate(designs):
        if i >= len(planned):
            submit(plan_start, "plan", i, None, f"plan-start-{i}", list(map(float, design)), modes_per_start)
    watch = _Watch(client, say)
    incomplete = None
    while incomplete is None and not (pending.is_empty() and not queue and not done.waiting()):
        fill()
        last = tail is not None and done.schedule is not None and not queue and not done.waiting()
        if last and running[0] < slots() // IN_FLIGHT_PER_WORKER:  # a worker idles: its core re-runs the best so far
            tail.offer(tasks)
        batch = pending.next_batch(block=False)
        if not batch:
            incomplete = watch.idle(len(kinds) + len(queue))
            prog.tick()
            time.sleep(POLL_S)
            continue
        for fut in batch:
            kind, i, mode = kinds.pop(fut.key)
            try:
                value = _result(fut, watch, len(kinds) + len(queue) + 1)
            except Exception as exc:  # Dask gave up on it (its workers kept dying) or lost it (the scheduler)
                incomplete = _engine_failure(client, kind, i, mode, exc)
                break
            if isinstance(value, _Stopped):
                incomplete = value.reason
                break
            watch.progressed()
            if kind == "plan":
                planned_start(value)
            else:
                running[0] -= 1
                value.way_in = value.mode == -1
                if (i, value.mode) in firsts:
                    _rerun_record(value, firsts.pop((i, value.mode)), tasks)
                elif value.stopped and budgets.near_best(value, tasks):
                    say(f"search: {describe(value)}; run again without budget: {_near_text(value, tasks)}")
                    firsts[(i, value.mode)] = value
                    args = (list(map(float, designs[i])), mode, max_iter)
                    queue.insert(0, (run_task, i, mode, f"rerun-{i}-{mode['mode']}", args))
                    fut.release()
                    continue
                done.add(value)
            fut.release()
    if incomplete is not None:
        unscheduled = sum(len(p.modes) for p in plans)  # the tasks of the plans in, before the schedule
        left = len(kinds) + len(queue) + (len(done.schedule.pending) if done.schedule else unscheduled)
        incomplete += f"; {len(tasks)} tasks finished, {left} planned or submitted were not"
        say(f"search incomplete: {incomplete}")
    done.ran, done.skipped = _sorted(done.ran), _sorted(done.skipped)
    return sorted(plans, key=lambda p: p.start), done, incomplete, done.schedule


class _Stopped:
    def __init__(self, reason: str):
        self.reason = reason


def _result(fut, watch, waiting):
    """The value of a finished future, or _Stopped.  A finished task whose result lived only
    on a worker that died is finished no more: Dask recomputes it, and with no worker left
    ``fut.result()`` would wait forever, so the wait is watched like any other."""
    while True:
        try:
            return fut.result(timeout=1.0)
        except TimeoutError:  # distributed raises the builtin TimeoutError
            reason = watch.idle(waiting)
            if reason is not None:
                return _Stopped(reason)


def _engine_failure(client, kind, i, mode, exc) -> str:
    what = f"the plan of start {i}" if kind == "plan" else f"the task of start {i} mode {mode['mode']}"
    # a lost scheduler cancels every future, often before the client's status says so
    lost = (asyncio.CancelledError, concurrent.futures.CancelledError, OSError)  # CommClosedError is an OSError
    if client.status != "running" or isinstance(exc, lost):
        return f"the connection to the Dask scheduler was lost ({what} was cancelled)"
    return f"Dask gave up on {what}: {type(exc).__name__}: {str(exc)[:300]}"


class _Watch:
    """While no task finishes: a line every STALL_REPORT_S, the run stopped (the reason
    returned) when the scheduler is gone or has had no worker for NO_WORKERS_GIVE_UP_S."""

    def __init__(self, client, say):
        self.client, self.say = client, say
        self.last = self.reported = time.monotonic()
        self.no_workers_since: Optional[float] = None

    def progressed(self) -> None:
        self.last = self.reported = time.monotonic()
        self.no_workers_since = None

    def idle(self, waiting: int) -> Optional[str]:
        if self.client.status != "running":
            return f"the connection to the Dask scheduler was lost (client {self.client.status})"
        now = time.monotonic()
        if now - self.reported < STALL_REPORT_S:
            return None
        self.reported = now
        try:
            workers = len(self.client.scheduler_info().get("workers", {}))
        except Exception as exc:  # the scheduler stopped answering
            return f"the Dask scheduler does not answer ({type(exc).__name__}: {exc})"
        if workers == 0:
            self.no_workers_since = self.no_workers_since or now
            if now - self.no_workers_since >= NO_WORKERS_GIVE_UP_S:
                return f"the Dask scheduler has had no worker for {now - self.no_workers_since:.0f} s"
        else:
            self.no_workers_since = None
        self.say(
            f"search: no task finished for {now - self.last:.0f} s; {waiting} waiting, "
            f"the scheduler has {workers} worker{'s' if workers != 1 else ''}"
            + ("" if workers else " (start one with: dask worker ADDRESS)")
        )
        return None
