"""From cycles to an explicit slotted schedule.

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
rebuilt: more spares, never an unreached count. A cycle that fails even at
dwell 1, or cannot be flown at all in slots, runs its subareas alone.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..energy import slots_safe
from ..instance import SlottedInstance
from ..schedule import CHARGE, COVER, MOVE, Schedule
from ..verify import Report, verify
from .base import HeuristicFailed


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
    """A verified schedule of cycles. ``split`` lists the input cycles that
    could not run as hand-off chains in slots and were run subarea by subarea."""

    schedule: Schedule
    report: Report
    cycles: tuple[BuiltCycle, ...]
    notes: tuple[str, ...]
    split: tuple[int, ...] = ()


def max_dwell(instance: SlottedInstance, path: Sequence[int]) -> int:
    """Largest D with moves(0, path, 0) + D * sum(cover over path) <= E."""
    mv = instance.move
    stops = [0, *path, 0]
    travel = sum(float(mv[a, b]) for a, b in itertools.pairwise(stops))
    per_round = float(sum(instance.cover[j] for j in path))
    return max(0, slots_safe(instance.battery - travel, per_round, instance.battery))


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
    ``period`` slots (for periodic schedules, see uavmilp.heuristics.periodic)."""
    _check_partition(instance, paths)
    notes: list[str] = []
    work = [tuple(p) for p in paths]
    origin = list(range(len(work)))  # the input cycle each working cycle comes from
    split: set[int] = set()

    def first_dwell(p: tuple[int, ...]) -> int:
        d = max_dwell(instance, p)
        return d if period is None or d < 1 else dividing_dwell(period, d)

    def split_up(c: int, why: str) -> None:
        """Run the subareas of cycle c alone (direct relief) instead."""
        p = work[c]
        if len(p) == 1:
            j = p[0]
            raise HeuristicFailed(f"subarea {j} cannot be covered in slots: {why} even flying 0->{j}->0")
        notes.append(f"cycle {list(p)}: {why}, so its subareas run alone")
        split.add(origin[c])
        work[c : c + 1] = [(j,) for j in p]
        origin[c : c + 1] = [origin[c]] * len(p)
        dwell[c : c + 1] = [first_dwell((j,)) for j in p]
        parts[c : c + 1] = [None] * len(p)

    dwell = [first_dwell(p) for p in work]
    parts: list[tuple[np.ndarray, ...] | None] = [None] * len(work)
    while True:
        for c in range(len(work) - 1, -1, -1):
            if dwell[c] < 1:
                split_up(c, "one battery cannot fly it and cover each subarea one slot")
        for c in range(len(work)):
            if parts[c] is None:
                parts[c] = cycle_rows(instance, work[c], dwell[c])
        ready = [q for q in parts if q is not None]
        schedule = Schedule(
            np.concatenate([q[0] for q in ready]),
            np.concatenate([q[1] for q in ready]),
            np.concatenate([q[2] for q in ready]),
            instance.name,
        )
        report = verify(instance, schedule)
        if report.ok:
            break
        for c in _failing_cycles(report, [q[0].shape[0] for q in ready]):
            if dwell[c] <= 1:
                split_up(c, "its first UAVs run out of energy even with dwell 1")
                continue
            dwell[c] = dwell[c] - 1 if period is None else dividing_dwell(period, dwell[c] - 1)
            notes.append(f"cycle {list(work[c])}: dwell lowered to {dwell[c]} slots so that its schedule verifies")
            parts[c] = None
    built = tuple(BuiltCycle(p, d, q[0].shape[0]) for p, d, q in zip(work, dwell, parts) if q is not None)
    return BuiltSchedule(schedule, report, built, tuple(notes), tuple(sorted(split)))


def _check_partition(instance: SlottedInstance, paths: Sequence[Sequence[int]]) -> None:
    """Refuse a periodic instance (cycles run in horizon mode) or paths that do not partition 1..N."""
    if instance.mode != "horizon":
        raise ValueError("cycle schedules are built in horizon mode")
    seen = sorted(j for p in paths for j in p)
    if seen != list(range(1, instance.subareas + 1)):
        raise ValueError(f"cycles {[list(p) for p in paths]} must partition the subareas 1..N")


def _failing_cycles(report: Report, rows_per_cycle: list[int]) -> list[int]:
    """The cycles (indices, last first) whose rows the verifier faults.

    A violation of no particular UAV (coverage) cannot be blamed on a cycle,
    and the builder's dwell lowering cannot mend it: an error of the builder."""
    owner = np.repeat(np.arange(len(rows_per_cycle)), rows_per_cycle)
    bad = sorted({int(owner[v.uav]) for v in report.violations if v.uav is not None}, reverse=True)
    if not bad or any(v.uav is None for v in report.violations):
        raise RuntimeError(f"cycle builder produced an invalid schedule: {report.violations[:3]}")
    return bad


def dividing_dwell(period: int, dwell: int) -> int:
    """The largest D' <= dwell that divides the period (1 always does)."""
    return next(d for d in range(min(dwell, period), 0, -1) if period % d == 0)
