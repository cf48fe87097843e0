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
from ..schedule import MOVE, Schedule, UavState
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

    def rows_of(k: int) -> list[tuple]:
        loc, bat, owed = states[k * p]
        out = []
        for m in range(sched.rows):
            acts = tuple(
                zip(
                    sched.kind[m, k * p : (k + 1) * p].tolist(),
                    sched.src[m, k * p : (k + 1) * p].tolist(),
                    sched.dst[m, k * p : (k + 1) * p].tolist(),
                )
            )
            out.append((int(loc[m]), round(float(bat[m]), 9), int(owed[m]), acts))
        return out

    for k in range(warmup_periods, max_periods):
        this, nxt = rows_of(k), rows_of(k + 1)
        if sorted(this) != sorted(nxt):
            continue
        free: dict[tuple, list[int]] = {}
        for m, r in enumerate(this):
            free.setdefault(r, []).append(m)
        successor = tuple(free[nxt[m]].pop() for m in range(sched.rows))
        keep = [m for m in range(sched.rows) if this[m][3] and any(a[0] == MOVE for a in this[m][3])]
        # Rows that idle at the station in both periods are unused UAVs: drop them.
        used = set(keep)
        for m in range(sched.rows):
            if m in used:
                continue
            chain, row = [m], successor[m]
            while row != m:
                chain.append(row)
                row = successor[row]
            if any(c in used for c in chain):
                used.add(m)
        order = sorted(used)
        index = {m: i for i, m in enumerate(order)}
        initial = []
        for m in order:
            loc, bat, owed = this[m][:3]
            initial.append(UavState(loc, bat, None if owed == 0 else tc - owed))
        sl = slice(k * p, (k + 1) * p)
        return Schedule(
            sched.kind[order, sl],
            sched.src[order, sl],
            sched.dst[order, sl],
            instance.name,
            "periodic",
            tuple(initial),
            tuple(index[successor[m]] for m in order),
        )
    raise HeuristicFailed(f"the pattern did not become {p}-periodic within {max_periods} periods")
