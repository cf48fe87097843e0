"""Shared spares: direct relief from the station out of one pool (``spares``).

After Arribas, Cholvi & Mancuso (IEEE T-RO 2023) and Hartuv, Agmon & Kraus
(AAMAS 2018). Every subarea j is covered in blocks of at most
D_j = floor((E - e_0j - e_j0) / c_j) slots; a relief UAV flies 0 -> j in slot
r, covers from r + 1, and the relieved one flies home in r + 1, charges, and
may leave again in r + Tc + 2. The UAVs beyond N that this needs are the
largest number of relief departures in any Tc + 2 consecutive slots, so the
first blocks are staggered to keep that peak low: subareas are placed one by
one (most frequent relief first), each at the offset that least raises the
peak. With equal D the peak is ceil(N (Tc + 2) / D), the optimal rotation's
N + ceil(N (c + 2g) / (f - 2g)) in slots.

The schedule is built explicitly (FIFO pool) and verified by the caller.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from ..discretize import as_slotted
from ..energy import slots_safe
from ..instance import SlottedInstance
from ..limits import run_slots
from ..result import SparesStats
from ..schedule import CHARGE, COVER, MOVE, Schedule
from .base import AnyInstance, HeuristicFailed, HeuristicRun
from .periodic import periodize
from .size import direct_dwells, relief_cells


@dataclass(frozen=True)
class SparesPlan:
    """Per subarea (index 0 unused): the first block's length (offset) and the
    repeating block lengths after it; the predicted UAVs beyond N."""

    dwell: tuple[int, ...]
    offset: tuple[int, ...]
    blocks: tuple[tuple[int, ...], ...]
    peak: int


def direct_dwell(instance: SlottedInstance) -> np.ndarray:
    """D_j of every subarea (index j-1): the cover slots a direct sortie
    0 -> j -> 0 surely holds, capped at the horizon (no sortie needs more)."""
    e, mv, c = instance.battery, instance.move, instance.cover
    d = np.array(
        [min(instance.horizon, slots_safe(e - mv[0, j] - mv[j, 0], c[j], e)) for j in range(1, instance.subareas + 1)],
        dtype=np.int64,
    )
    bad = np.nonzero(d < 1)[0]
    if bad.size:
        j = int(bad[0]) + 1
        raise HeuristicFailed(
            f"subarea {j} cannot be relieved directly: 0->{j}->0 plus one cover slot needs "
            f"{mv[0, j] + mv[j, 0] + c[j]:.6g} of the battery {e:.6g}"
        )
    return d


def relief_times(offset: int, blocks: tuple[int, ...] | int, last: int) -> np.ndarray:
    """Relief departures of one subarea: offset, then after each block, up to ``last``."""
    if isinstance(blocks, int):
        blocks = (blocks,)
    if offset > last:
        return np.zeros(0, dtype=np.int64)
    period = sum(blocks)
    reps = (last - offset) // period + 1
    steps = np.concatenate([[0], np.cumsum(np.tile(blocks, reps))])
    times = offset + steps
    return times[times <= last].astype(np.int64)


def period_blocks(period: int, dwell: int) -> tuple[int, ...]:
    """Blocks of at most ``dwell`` slots, as equal as possible, filling one period."""
    count = -(-period // dwell)
    base, extra = divmod(period, count)
    return tuple([base + 1] * extra + [base] * (count - extra))


def _load(times_per_subarea: list[np.ndarray], size: int, window: int) -> np.ndarray:
    add = np.zeros(size, dtype=np.int64)
    for times in times_per_subarea:
        np.add.at(add, times, 1)
        np.add.at(add, times + window, -1)
    return np.cumsum(add)


def plan(instance: SlottedInstance, horizon: int | None = None) -> SparesPlan:
    """Stagger the first blocks so that the relief peak stays low.

    Two staggerings are tried and the lower peak kept: an even spread (subarea
    k of N, by dwell, starts its rotation k*D/N slots early, the optimal
    rotation for equal D) and a greedy one that places subareas one by one at
    the offset that least raises the peak (for unequal D). In periodic mode the
    blocks fill the period P exactly, so the departures repeat every P slots,
    and the peak is measured over a long run.
    """
    n, window = instance.subareas, instance.charge_slots + 2
    d = direct_dwell(instance)
    periodic = instance.mode == "periodic"
    blocks = [period_blocks(instance.horizon, int(dj)) if periodic else (int(dj),) for dj in d]
    t_end = horizon if horizon is not None else (4 * instance.horizon if periodic else instance.horizon)
    last = t_end - 2  # a relief leaving in T-1 would cover nothing
    size = t_end + window + 1
    order = sorted(range(1, n + 1), key=lambda j: (d[j - 1], j))

    spread = np.zeros(n + 1, dtype=np.int64)
    for k, j in enumerate(order):
        first = blocks[j - 1][0]
        spread[j] = first - (k * first) // n
    spread_load = _load([relief_times(int(spread[j]), blocks[j - 1], last) for j in order], size, window)

    load = np.zeros(size, dtype=np.int64)
    greedy = np.zeros(n + 1, dtype=np.int64)
    if len(set(blocks)) > 1:  # unequal dwell: place subareas greedily
        cache: dict[tuple[int, ...], np.ndarray] = {}
        for j in order:
            b = blocks[j - 1]
            if b not in cache:
                # row o-1: the window load of a subarea whose first block is o slots
                cache[b] = np.stack([_load([relief_times(o, b, last)], size, window) for o in range(1, b[0] + 1)])
            rows = load[None, :] + cache[b]
            score = rows.max(axis=1) * (size * (n + 1) ** 2) + (rows * rows).sum(axis=1)
            o = int(np.argmin(score[::-1]))  # ties: the longest first block (fewer reliefs)
            o = b[0] - o
            greedy[j], load = o, rows[o - 1]
    # Equal dwell: the even spread is the optimal rotation; else keep the lower peak.
    if len(set(blocks)) == 1 or int(spread_load.max()) <= int(load.max()):
        greedy, load = spread, spread_load
    return SparesPlan(
        tuple([0, *d.tolist()]), tuple(greedy.tolist()), ((0,), *(tuple(b) for b in blocks)), int(load.max())
    )


def build(instance: SlottedInstance, p: SparesPlan) -> Schedule:
    """The explicit horizon-mode schedule of a plan: N first UAVs, then FIFO reliefs."""
    n, t_end, tc = instance.subareas, instance.horizon, instance.charge_slots
    s = t_end + 1
    last = t_end - 2
    kind = np.zeros((n + 2 * n + 8, s), dtype=np.int8)
    src = np.zeros_like(kind, dtype=np.int32)
    dst = np.zeros_like(kind, dtype=np.int32)
    rows = 0

    def new_row() -> int:
        nonlocal rows, kind, src, dst
        if rows == kind.shape[0]:
            kind = np.vstack([kind, np.zeros_like(kind)])
            src = np.vstack([src, np.zeros_like(src)])
            dst = np.vstack([dst, np.zeros_like(dst)])
        rows += 1
        return rows - 1

    events: list[tuple[int, int]] = []  # (departure slot, subarea)
    holder = np.zeros(n + 1, dtype=np.int64)
    for j in range(1, n + 1):
        m = new_row()
        holder[j] = m
        kind[m, 0], src[m, 0], dst[m, 0] = MOVE, 0, j
        events += [(int(r), j) for r in relief_times(p.offset[j], p.blocks[j], last)]
    events.sort()
    start_cover = np.ones(n + 1, dtype=np.int64)  # slot the holder started covering
    ready: list[tuple[int, int]] = []
    for r, j in events:
        m = heapq.heappop(ready)[1] if ready and ready[0][0] <= r else new_row()
        old = int(holder[j])
        kind[old, start_cover[j] : r + 1] = COVER
        src[old, start_cover[j] : r + 1] = j
        kind[old, r + 1], src[old, r + 1], dst[old, r + 1] = MOVE, j, 0
        kind[old, r + 2 : min(r + 2 + tc, s)] = CHARGE
        heapq.heappush(ready, (r + tc + 2, old))
        kind[m, r], src[m, r], dst[m, r] = MOVE, 0, j
        holder[j], start_cover[j] = m, r + 1
    for j in range(1, n + 1):
        m = int(holder[j])
        kind[m, start_cover[j] : t_end] = COVER
        src[m, start_cover[j] : t_end] = j
        kind[m, t_end], src[m, t_end], dst[m, t_end] = MOVE, j, 0
    return Schedule(kind[:rows], src[:rows], dst[:rows], instance.name)


def build_periodic(instance: SlottedInstance) -> tuple[SparesPlan, Schedule]:
    """A periodic schedule: the P-periodic plan run long, one period cut out."""
    p = plan(instance)
    return p, periodize(instance, lambda long: build(long, p))


class Spares:
    """Shared spares: direct relief out of one pool of spare UAVs."""

    name = "spares"
    summary = "shared spares: every subarea relieved directly from the station out of one staggered pool"
    warm_start_max_subareas: int | None = None

    def run(self, instance: AnyInstance, slotted: SlottedInstance | None = None) -> HeuristicRun:
        inst = as_slotted(instance) if slotted is None else slotted
        if inst.mode == "periodic":
            p, schedule = build_periodic(inst)
        else:
            p = plan(inst)
            schedule = build(inst, p)
        return HeuristicRun(schedule, SparesStats(inst.subareas + p.peak, max(p.dwell[1:])))

    def estimate_cells(self, instance: SlottedInstance) -> int:
        """SM's rows bound the pool's; with unequal dwells `plan` also tabulates, for each
        distinct first block B, B offsets over its timeline."""
        cells = relief_cells(instance, run_slots(instance.horizon, instance.mode))
        periodic = instance.mode == "periodic"
        dwells = direct_dwells(instance)
        distinct = {period_blocks(instance.horizon, d)[0] if periodic else d for d in dwells}
        if len(distinct) > 1:
            t_end = 4 * instance.horizon if periodic else instance.horizon
            cells += sum(distinct) * (t_end + instance.charge_slots + 3)
        return cells


def uniform_fleet(subareas: int, dwell: int, charge_slots: int) -> int:
    """Steady-state optimum with equal dwell: N + ceil(N (Tc + 2) / D)."""
    return subareas + math.ceil(subareas * (charge_slots + 2) / dwell)
