"""The engine's ledger of a search's tasks: the ones run and the ones skipped, told to the
schedule (:class:`~.mlsl.Schedule`) as they finish, and the lines said about each."""

from __future__ import annotations

from typing import List, Optional

from .mlsl import Schedule
from .tasks import TaskRecord, skipped_record


def describe(rec: TaskRecord) -> str:
    """One line on a finished or skipped task."""
    if rec.skipped:
        return f"start {rec.start} mode {rec.mode}: {rec.skipped}"
    if rec.stopped:
        obj = "" if rec.objective is None else f", objective {rec.objective:.7g} where it stopped"
        return f"start {rec.start} mode {rec.mode}: {rec.stopped}{obj}"
    if rec.objective is not None:
        what = f"{rec.status}, objective {rec.objective:.7g}, {rec.iterations} it"
    else:
        what = f"{rec.status or 'failed'}: {rec.error or 'no objective'}"
    return f"start {rec.start} mode {rec.mode}: {what} ({rec.wall_s:.1f} s)"


class Ledger:
    """The tasks finished so far: those run (``ran``) and those skipped, told to the schedule."""

    def __init__(self, problem, designs, say, prog):
        self.problem, self.designs, self.say, self.prog = problem, designs, say, prog
        self.ran: List[TaskRecord] = []
        self.skipped: List[TaskRecord] = []
        self.schedule: Optional[Schedule] = None
        self.modes: dict = {}  # (start, mode) -> the plan's mode dict

    def plan(self, plans, enabled: bool) -> None:
        """Schedule the tasks of ``plans``: with the rule, every plan at once; without, as
        they come (the schedule then keeps their order)."""
        if self.schedule is None:
            self.schedule = Schedule(self.problem, len(self.designs), enabled)
        cands = []
        for plan in sorted(plans, key=lambda p: p.start):
            for m in plan.modes:
                self.modes[(plan.start, int(m["mode"]))] = m
                cands.append((plan.start, int(m["mode"]), self.designs[plan.start], m.get("merit")))
        self.schedule.add(cands)

    def take(self, limit: int) -> list:
        """Up to ``limit`` (start, mode dict) to run now; the skipped ones recorded and said."""
        if self.schedule is None or limit <= 0:
            return []
        keys, skipped = self.schedule.take(limit)
        for key, decision in skipped:
            rec = skipped_record(
                self.problem, key[0], self.designs[key[0]], self.modes[key], decision.reason, decision.near
            )
            self.skipped.append(rec)
            self.say(f"search: {describe(rec)}")
            self.prog.finished(rec)
        return [(key[0], self.modes[key]) for key in keys]

    def add(self, rec: TaskRecord) -> None:
        self.ran.append(rec)
        if self.schedule is not None and not rec.way_in:
            self.schedule.finished((rec.start, rec.mode), rec.success or rec.basin is not None)
        say_task(self.say, len(self.ran), rec)
        self.prog.finished(rec)

    def waiting(self) -> bool:
        """Scheduled tasks not yet run nor skipped."""
        return self.schedule is not None and bool(self.schedule.pending)


def say_task(say, k, rec):
    say(f"task {k}: {'way in: ' if rec.way_in else ''}{describe(rec)}")
