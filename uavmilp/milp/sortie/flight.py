"""Sorties: the columns of the sortie formulation, and schedules split into them.

Horizon mode: a sortie departs in slot 0..T-1 and its slots are the horizon's.
Periodic mode (period P): a sortie is one class of a periodic schedule's
flights, the one that departs in slot 0..P-1 of a period; its slots are counted
on the unrolled time axis (``arrive`` may be P or more) and taken mod P in the
master's rows (docs/formulation.md, "Periodic mode").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...instance import SlottedInstance
from ...schedule import COVER, MOVE, Schedule

Action = tuple[int, int, int]  # (kind, src, dst) as in Schedule


@dataclass(frozen=True)
class Flight:
    """One sortie: the move out in slot ``depart``, the move home in slot ``arrive``.

    ``actions`` are the (kind, src, dst) of slots ``depart..arrive``; ``covers``
    the (subarea, slot) pairs it covers (unrolled slots in periodic mode).
    """

    depart: int
    arrive: int
    actions: tuple[Action, ...]

    @property
    def covers(self) -> tuple[tuple[int, int], ...]:
        return tuple((a[1], self.depart + k) for k, a in enumerate(self.actions) if a[0] == COVER)

    def busy_until(self, instance: SlottedInstance) -> int:
        """The last slot the sortie keeps its UAV busy: the arrival plus Tc charge slots, at most T
        in horizon mode (unrolled, uncapped in periodic mode)."""
        if instance.mode == "periodic":
            return self.arrive + instance.charge_slots
        return min(self.arrive + instance.charge_slots, instance.horizon)


def period_of(instance: SlottedInstance) -> int | None:
    """P in periodic mode (rows and branching arcs are the cycle's, slots taken mod P), else None."""
    return instance.horizon if instance.mode == "periodic" else None


def cheapest_moves(instance: SlottedInstance) -> np.ndarray:
    """(N+1, N+1): the least energy from each location to each other, through any others (station
    included): a lower bound on every way between them."""
    d = np.asarray(instance.move, dtype=float).copy()
    for k in range(instance.subareas + 1):
        d = np.minimum(d, d[:, k : k + 1] + d[k : k + 1, :])
    return d


def cover_slots(instance: SlottedInstance) -> range:
    """The slots with cover rows: 1..T-1 in horizon mode, 0..P-1 in periodic mode."""
    if instance.mode == "periodic":
        return range(instance.horizon)
    return range(1, instance.horizon)


def busy_slots(instance: SlottedInstance) -> int:
    """How many busy rows (slots 0..T, or the period's 0..P-1) the master has."""
    return instance.horizon if instance.mode == "periodic" else instance.horizon + 1


def flights_of(schedule: Schedule) -> list[Flight]:
    """Split a schedule's rows into sorties (from each move out to the next move home).

    Periodic mode: each successor cycle of rows is one UAV timeline that repeats
    (its rows one after the other); every sortie departing in it is one sortie,
    with its departure slot taken mod P and its actions followed round the
    cycle, past slot P-1 where it wraps. A timeline that never comes home
    covers nothing (a cover uses energy, and the drain rule) and gives none.
    """
    if schedule.mode == "periodic" and schedule.successor is not None:
        return _periodic_flights(schedule)
    out: list[Flight] = []
    for m in range(schedule.rows):
        kind, src, dst = schedule.kind[m], schedule.src[m], schedule.dst[m]
        start: int | None = None
        for t in range(schedule.slots):
            if kind[t] != MOVE:
                continue
            if src[t] == 0:
                start = t
            elif dst[t] == 0 and start is not None:
                acts = tuple((int(kind[u]), int(src[u]), int(dst[u])) for u in range(start, t + 1))
                out.append(Flight(start, t, acts))
                start = None
    return out


def _periodic_flights(schedule: Schedule) -> list[Flight]:
    period = schedule.slots
    out: list[Flight] = []
    for cycle in schedule.successor_cycles():
        line = [
            (int(schedule.kind[m][t]), int(schedule.src[m][t]), int(schedule.dst[m][t]))
            for m in cycle
            for t in range(period)
        ]
        length = len(line)
        for d, (kind, src, _) in enumerate(line):
            if kind != MOVE or src != 0:
                continue
            acts: list[Action] = [line[d]]
            for k in range(1, length):
                a = line[(d + k) % length]
                acts.append(a)
                if a[0] == MOVE and a[2] == 0:
                    break
            else:
                continue  # never home within one round of the cycle: it covers nothing
            start = d % period
            out.append(Flight(start, start + len(acts) - 1, tuple(acts)))
    return out


def flight_energy_left(instance: SlottedInstance, flight: Flight) -> float:
    """The battery after the flight's last action, in the verifier's arithmetic (from E, one action at a time)."""
    b = instance.battery
    for kind, a, c in flight.actions:
        b = b - (float(instance.cover[a]) if kind == COVER else float(instance.move[a, c]))
    return b


__all__ = ["Action", "Flight", "busy_slots", "cheapest_moves", "cover_slots", "flight_energy_left", "flights_of"]
