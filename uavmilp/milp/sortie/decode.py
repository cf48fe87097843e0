"""From sorties (with repetition) to a schedule: greedy assignment to identical UAVs."""

from __future__ import annotations

from ...instance import SlottedInstance
from ...schedule import MOVE, Schedule, ScheduleBuilder
from .flight import Flight


def decode(instance: SlottedInstance, flights: list[Flight]) -> Schedule:
    """Assign sorties (with repetition) to UAVs and write the schedule.

    Sorties in order of departure; each goes to a UAV that is ready (its last
    sortie's arrival plus Tc charge slots are over) or to a new one. Busy
    intervals [depart, arrive + Tc] of one UAV are disjoint, so this uses as
    many UAVs as the most sorties busy in one slot (interval graphs are
    perfect; UAVs are identical).
    """
    horizon, tc = instance.horizon, instance.charge_slots
    builder = ScheduleBuilder(instance.slots)
    ready: list[int] = []  # per row: the first slot it may depart
    for f in sorted(flights, key=lambda f: (f.depart, f.arrive)):
        free = [m for m, r in enumerate(ready) if r <= f.depart]
        if free:
            m = max(free, key=lambda m: ready[m])  # the most recently freed keeps the others for later
        else:
            m = builder.new_row()
            ready.append(0)
        for k, (kind, a, b) in enumerate(f.actions):
            t = f.depart + k
            if kind == MOVE:
                builder.move(m, t, a, b)
            else:
                builder.cover(m, t, t + 1, a)
        builder.charge(m, f.arrive + 1, min(f.arrive + tc, horizon) + 1)
        ready[m] = f.arrive + tc + 1
    return builder.build(instance.name)


__all__ = ["decode"]
