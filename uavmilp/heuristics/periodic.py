"""Periodic schedules from P-periodic horizon patterns (periodic mode, docs/formats.md).

A heuristic that repeats every P slots once it has warmed up (its departures
are P-periodic) is run on a long horizon-mode instance; one period k after the
warm-up is cut out. The rows of period k, each with its state at the period's
start, are a periodic schedule when period k+1 consists of the same rows
(up to which UAV does which): the successor of UAV u's row in period k is the
row of period k that equals u's row in period k+1.
"""

from __future__ import annotations

from collections.abc import Callable

from ..instance import SlottedInstance
from ..schedule import Schedule, UavState
from ..verify import boundary_states
from .base import HeuristicFailed


def periodize(
    instance: SlottedInstance,
    horizon_schedule: Callable[[SlottedInstance], Schedule],
    warmup_periods: int = 2,
    max_periods: int = 12,
) -> Schedule:
    """Cut a periodic schedule out of a long horizon run of a P-periodic pattern."""
    if instance.mode != "periodic":
        raise ValueError("periodize needs a periodic instance")
    p = instance.horizon
    long = instance.with_changes(mode="horizon", horizon=(max_periods + 2) * p + 1)
    sched = horizon_schedule(long)
    states = boundary_states(long, sched)
    tc = instance.charge_slots

    def rows_of(k: int) -> tuple[list[tuple], list[UavState]]:
        """Each row of period k as a matching key, and its exact state at the period's start.

        Keys round the battery relative to E (to 1e-9 E, within the tolerance), so that float
        noise does not hide the period; the stated states keep the exact batteries."""
        loc, bat, owed = states[k * p]
        keys, starts = [], []
        for m in range(sched.rows):
            acts = tuple(
                zip(
                    sched.kind[m, k * p : (k + 1) * p].tolist(),
                    sched.src[m, k * p : (k + 1) * p].tolist(),
                    sched.dst[m, k * p : (k + 1) * p].tolist(),
                )
            )
            keys.append((int(loc[m]), round(float(bat[m]) / e_full, 9), int(owed[m]), acts))
            starts.append(UavState(int(loc[m]), float(bat[m]), None if owed[m] == 0 else tc - int(owed[m])))
        return keys, starts

    e_full = instance.battery
    for k in range(warmup_periods, max_periods):
        (this, starts), (nxt, _) = rows_of(k), rows_of(k + 1)
        if sorted(this) != sorted(nxt):
            continue
        free: dict[tuple, list[int]] = {}
        for m, r in enumerate(this):
            free.setdefault(r, []).append(m)
        successor = tuple(free[nxt[m]].pop() for m in range(sched.rows))
        sl = slice(k * p, (k + 1) * p)
        whole = Schedule(
            sched.kind[:, sl], sched.src[:, sl], sched.dst[:, sl], instance.name, "periodic", tuple(starts), successor
        )
        return whole.without_unused_rows()  # successor cycles that never leave the station are no UAVs
    raise HeuristicFailed(f"the pattern did not become {p}-periodic within {max_periods} periods")
