"""Sorties: the columns of the sortie formulation, and schedules split into them."""

from __future__ import annotations

from dataclasses import dataclass

from ...instance import SlottedInstance
from ...schedule import COVER, MOVE, Schedule

Action = tuple[int, int, int]  # (kind, src, dst) as in Schedule


@dataclass(frozen=True)
class Flight:
    """One sortie: the move out in slot ``depart``, the move home in slot ``arrive``.

    ``actions`` are the (kind, src, dst) of slots ``depart..arrive``; ``covers``
    the (subarea, slot) pairs it covers.
    """

    depart: int
    arrive: int
    actions: tuple[Action, ...]

    @property
    def covers(self) -> tuple[tuple[int, int], ...]:
        return tuple((a[1], self.depart + k) for k, a in enumerate(self.actions) if a[0] == COVER)

    def busy_until(self, instance: SlottedInstance) -> int:
        """The last slot the sortie keeps its UAV busy: the arrival plus Tc charge slots, at most T."""
        return min(self.arrive + instance.charge_slots, instance.horizon)


def flights_of(schedule: Schedule) -> list[Flight]:
    """Split a horizon schedule's rows into sorties (from each move out to the next move home)."""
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


def flight_energy_left(instance: SlottedInstance, flight: Flight) -> float:
    """The battery after the flight's last action, in the verifier's arithmetic (from E, one action at a time)."""
    b = instance.battery
    for kind, a, c in flight.actions:
        b = b - (float(instance.cover[a]) if kind == COVER else float(instance.move[a, c]))
    return b


__all__ = ["Action", "Flight", "flight_energy_left", "flights_of"]
