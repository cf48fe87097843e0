"""From cycles to an explicit slotted schedule (SPEC §6).

A cycle s_1..s_n with dwell D slots runs as the paper's hand-off chain: at
slot 0 one UAV flies to each subarea; every D slots a UAV enters s_1 and each
UAV moves one subarea on, the last one flying home. A UAV covers each subarea
for D slots, so one sortie costs the path's moves plus D * sum(cover), and the
cycle needs n + ceil((n + 1 + Tc) / D) UAVs in steady state (Theorem 2 in
slots). Spares are drawn first-in first-out from the cycle's own UAVs that
have recharged, so the reported fleet is the number of rows actually used.

The builder's schedule always goes through the verifier. Where a cycle's
rows fail it (the first UAVs cover longer than a steady one, which can cost
more under non-uniform energies), that cycle's dwell is lowered and it is
rebuilt: more spares, never an unreached count.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .instance import SlottedInstance
from .schedule import CHARGE, COVER, MOVE, Schedule
from .verify import Report, verify


@dataclass(frozen=True)
class BuiltCycle:
    """One cycle as run in slots."""

    subareas: tuple[int, ...]
    dwell_slots: int
    rows: int  # UAVs this cycle's schedule uses

    @property
    def spares(self) -> int:
        return self.rows - len(self.subareas)


@dataclass(frozen=True)
class BuiltSchedule:
    schedule: Schedule
    report: Report
    cycles: tuple[BuiltCycle, ...]
    notes: tuple[str, ...]


def max_dwell(instance: SlottedInstance, path: Sequence[int]) -> int:
    """Largest D with moves(0, path, 0) + D * sum(cover over path) <= E."""
    mv = instance.move
    stops = [0, *path, 0]
    travel = sum(float(mv[a, b]) for a, b in itertools.pairwise(stops))
    spare = instance.battery - travel
    if spare < 0:
        return 0
    return math.floor(spare / float(sum(instance.cover[j] for j in path)) + 1e-9)


def cycle_rows(instance: SlottedInstance, path: Sequence[int], dwell: int) -> tuple[np.ndarray, ...]:
    """Rows (kind, src, dst) of one cycle's hand-off rotation, horizon mode."""
    n, t_end, tc = len(path), instance.horizon, instance.charge_slots
    s = t_end + 1
    d = dwell
    kinds: list[np.ndarray] = []
    srcs: list[np.ndarray] = []
    dsts: list[np.ndarray] = []
    ready: list[tuple[int, int]] = []  # (slot it may leave again, row)

    def new_row() -> int:
        kinds.append(np.zeros(s, dtype=np.int8))
        srcs.append(np.zeros(s, dtype=np.int32))
        dsts.append(np.zeros(s, dtype=np.int32))
        return len(kinds) - 1

    def sortie(m: int, level: int, shift: int, entry: int) -> None:
        """UAV m enters subarea path[level-1] at slot ``entry`` during ``shift``."""
        k, a, b = kinds[m], srcs[m], dsts[m]
        k[entry], a[entry], b[entry] = MOVE, 0, path[level - 1]
        arrive = entry
        for lv in range(level, n + 1):
            leave = (shift + (lv - level) + 1) * d + lv
            here = path[lv - 1]
            hi = min(leave, t_end)  # covers stop at T-1 at the latest
            if arrive + 1 < hi:
                k[arrive + 1 : hi] = COVER
                a[arrive + 1 : hi] = here
            if leave >= t_end:
                k[t_end], a[t_end], b[t_end] = MOVE, here, 0  # rule 4: home in slot T
                return
            nxt = path[lv] if lv < n else 0
            k[leave], a[leave], b[leave] = MOVE, here, nxt
            arrive = leave
        k[arrive + 1 : min(arrive + 1 + tc, s)] = CHARGE
        heapq.heappush(ready, (arrive + tc + 1, m))

    for level in range(1, n + 1):
        sortie(new_row(), level, 0, 0)
    shift = 1
    while shift * d <= t_end - 2:
        entry = shift * d
        if ready and ready[0][0] <= entry:
            m = heapq.heappop(ready)[1]
        else:
            m = new_row()
        sortie(m, 1, shift, entry)
        shift += 1
    return np.stack(kinds), np.stack(srcs), np.stack(dsts)


def build_cycles(instance: SlottedInstance, paths: Sequence[Sequence[int]], period: int | None = None) -> BuiltSchedule:
    """Schedule every cycle, verify, and lower the dwell of cycles that fail.

    With ``period`` every dwell divides it, so the rotation repeats every
    ``period`` slots (for periodic schedules, see uavmilp.periodic)."""
    if instance.mode != "horizon":
        raise InputError("mode", instance.mode, "cycle schedules are built in horizon mode")
    seen = sorted(j for p in paths for j in p)
    if seen != list(range(1, instance.subareas + 1)):
        raise InputError("cycles", [list(p) for p in paths], "must partition the subareas 1..N")
    notes: list[str] = []
    dwell = []
    for p in paths:
        d = max_dwell(instance, p)
        if d < 1:
            raise InputError(
                "cycles", list(p), "a UAV cannot fly this cycle and cover each subarea for one slot on one battery"
            )
        dwell.append(d if period is None else _dividing(period, d))
    parts: list[tuple[np.ndarray, ...]] = [cycle_rows(instance, p, d) for p, d in zip(paths, dwell)]
    while True:
        kind = np.concatenate([q[0] for q in parts])
        src = np.concatenate([q[1] for q in parts])
        dst = np.concatenate([q[2] for q in parts])
        schedule = Schedule(kind, src, dst, instance.name)
        report = verify(instance, schedule)
        if report.ok:
            break
        owner = np.repeat(np.arange(len(parts)), [q[0].shape[0] for q in parts])
        bad = sorted({int(owner[v.uav]) for v in report.violations if v.uav is not None})
        if not bad or any(v.uav is None for v in report.violations):
            raise RuntimeError(f"cycle builder produced an invalid schedule: {report.violations[:3]}")
        for c in bad:
            if dwell[c] <= 1:
                raise RuntimeError(f"cycle {list(paths[c])} fails even with dwell 1: {report.violations[:3]}")
            dwell[c] = dwell[c] - 1 if period is None else _dividing(period, dwell[c] - 1)
            notes.append(f"cycle {list(paths[c])}: dwell lowered to {dwell[c]} slots so that its schedule verifies")
            parts[c] = cycle_rows(instance, paths[c], dwell[c])
    built = tuple(BuiltCycle(tuple(p), d, q[0].shape[0]) for p, d, q in zip(paths, dwell, parts))
    return BuiltSchedule(schedule, report, built, tuple(notes))


def _dividing(period: int, dwell: int) -> int:
    """The largest D' <= dwell that divides the period (1 always does)."""
    return next(d for d in range(min(dwell, period), 0, -1) if period % d == 0)
