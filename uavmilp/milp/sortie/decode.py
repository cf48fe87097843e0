"""From sorties (with repetition) to a schedule: greedy assignment to identical UAVs."""

from __future__ import annotations

from ...instance import SlottedInstance
from ...schedule import COVER, MOVE, Schedule, ScheduleBuilder, UavState
from .flight import Flight


def decode(instance: SlottedInstance, flights: list[Flight]) -> Schedule:
    """Assign sorties (with repetition) to UAVs and write the schedule.

    Sorties in order of departure; each goes to a UAV that is ready (its last
    sortie's arrival plus Tc charge slots are over) or to a new one. Busy
    intervals [depart, arrive + Tc] of one UAV are disjoint, so this uses as
    many UAVs as the most sorties busy in one slot (interval graphs are
    perfect; UAVs are identical). Periodic mode: :func:`decode_periodic`.
    """
    if instance.mode == "periodic":
        return decode_periodic(instance, flights)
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


def decode_periodic(instance: SlottedInstance, flights: list[Flight]) -> Schedule:
    """Assign periodic sorties (one per period each, departing in 0..P-1) to rows, with the
    initial states and the successor permutation (docs/formulation.md, "Periodic mode").

    Unroll the cycle: sortie f flies in every period, its copy k periods earlier busy in
    [d - kP, e - kP] (d its departure, e its arrival plus Tc). The copies busy at slot 0 (k >= 1,
    e - kP >= 0) take one row each first; then the copies departing in 0..P-1, in order of
    departure, go first-fit to a row whose last copy's busy slots are over (or a new row). A
    row is free again exactly when its interval ends, so this uses as many rows as the most
    sorties busy in one slot of the cycle. A row that is busy after slot P-1 carries copy k of
    some f, which is copy k + 1 at slot 0 of the next period: its successor is that copy's row.
    The rows idle at the end of the period go to the rows idle at its start (both full at the
    station; there are as many, since the cycle is periodic).
    """
    period = instance.horizon
    builder = ScheduleBuilder(period)
    start_of: dict[tuple[int, int], int] = {}  # (flight index, copy k >= 1) -> its row at slot 0
    initial: list[UavState] = []
    ready: list[int] = []  # per row: the first slot it is free
    end_copy: list[tuple[int, int] | None] = []  # per row: the copy it carries past slot P-1, if any
    order = sorted(range(len(flights)), key=lambda i: (flights[i].depart, flights[i].arrive))

    def place(m: int, i: int, k: int) -> None:
        f = flights[i]
        d, e = f.depart - k * period, f.busy_until(instance) - k * period
        for t in range(max(0, d), min(e, period - 1) + 1):
            q = t - d  # the sortie's own slot
            if q < len(f.actions):
                kind, a, b = f.actions[q]
                if kind == MOVE:
                    builder.move(m, t, a, b)
                else:
                    builder.cover(m, t, t + 1, a)
            else:
                builder.charge(m, t, t + 1)
        ready[m] = e + 1
        end_copy[m] = (i, k) if e >= period else None

    def new_row(state: UavState) -> int:
        m = builder.new_row()
        initial.append(state)
        ready.append(0)
        end_copy.append(None)
        return m

    for i in order:  # the copies in progress at slot 0: their states there
        f = flights[i]
        e = f.busy_until(instance)
        for k in range(1, e // period + 1):
            m = new_row(_state_at(instance, f, k * period - f.depart))
            start_of[(i, k)] = m
            place(m, i, k)
    for i in order:
        f = flights[i]
        free = [m for m, r in enumerate(ready) if r <= f.depart]
        if free:
            m = max(free, key=lambda m: ready[m])  # the most recently freed keeps the others for later
        else:
            m = new_row(UavState(0, float(instance.battery), None))
        place(m, i, 0)
    rows = builder.rows
    successor: list[int | None] = [None] * rows
    for m, copy in enumerate(end_copy):
        if copy is not None:
            successor[m] = start_of[(copy[0], copy[1] + 1)]
    taken = {s for s in successor if s is not None}
    idle_start = [m for m in range(rows) if m not in start_of.values() and m not in taken]
    idle_end = [m for m in range(rows) if successor[m] is None]
    for m, s in zip(idle_end, idle_start, strict=True):
        successor[m] = s
    succ = tuple(int(s) for s in successor if s is not None)
    return builder.build(instance.name, "periodic", initial=tuple(initial), successor=succ)


def _state_at(instance: SlottedInstance, f: Flight, q: int) -> UavState:
    """The state of a UAV flying sortie ``f`` at the start of the sortie's own slot ``q`` (q >= 1):
    where it is, its battery in the verifier's arithmetic (from E, one action at a time), and the
    charge slots done when it is home."""
    b = float(instance.battery)
    here = 0
    for kind, a, c in f.actions[:q]:
        b = b - (float(instance.cover[a]) if kind == COVER else float(instance.move[a, c]))
        here = c if kind == MOVE else a
    done = None if q < len(f.actions) else q - len(f.actions)
    return UavState(int(here), b, done)


__all__ = ["decode", "decode_periodic"]
