"""What a heuristic is: the :class:`Heuristic` protocol and what it returns.

A heuristic turns an instance into a slotted schedule and its statistics. It
does not verify, bound or judge its own schedule: :mod:`uavmilp.solving` does
that for every method alike, so a heuristic needs no solver and knows nothing
of the MILP side.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from ..instance import SlottedInstance
from ..physical import PhysicalInstance
from ..result import Stats
from ..schedule import Schedule

AnyInstance = SlottedInstance | PhysicalInstance


class HeuristicFailed(Exception):
    """The heuristic cannot build a schedule for this instance (its own
    restriction, such as direct relief only). It proves nothing about the
    instance: the solve layer decides between ``infeasible`` and ``no_solution``."""


@dataclass(frozen=True)
class HeuristicRun:
    """A heuristic's output: the schedule and the method's statistics."""

    schedule: Schedule
    stats: Stats


@runtime_checkable
class Heuristic(Protocol):
    """A heuristic method.

    Attributes
    ----------
    name
        The method name on the command line (``--method NAME``).
    summary
        One line for ``--help``.
    warm_start_max_subareas
        Instances up to this many subareas use the method as a MILP warm
        start candidate; None means always, 0 never.
    """

    name: str
    summary: str
    warm_start_max_subareas: int | None

    def run(self, instance: AnyInstance, slotted: SlottedInstance | None = None) -> HeuristicRun:
        """Schedule ``instance``; raise :class:`HeuristicFailed` if it cannot.

        ``slotted`` is ``instance`` discretised (the solve layer does it once
        per run); None: the heuristic discretises it itself."""
        ...

    def estimate_cells(self, instance: SlottedInstance) -> int:
        """Cells the method allocates on ``instance``, estimated before it runs.

        Its schedule's cells (UAV rows x simulated slots,
        `uavmilp.limits.run_slots`) plus any table it builds. The size guard
        (`uavmilp.limits.check_size`) refuses an instance when the largest
        estimate of the registered heuristics exceeds ``Limits.max_cells``,
        so the estimate must be cheap: no schedule, nothing of size T x N."""
        ...
