"""Optimal cycle partitioning (``cycles-opt``) within the paper's cycle family.

Candidate cycles are every subset (N <= 16, with the cheapest visiting order
by Held-Karp) or, for larger N, the subsets of size <= 4 among each subarea's
nearest neighbours (cheapest order by enumeration), plus CLE's own cycles and
every single subarea. A cycle's cost is the number of UAVs its slotted
hand-off schedule uses (builder.cycle_rows) at the largest dwell its energy
allows. A set-partitioning integer program (scipy's ``milp``, which runs
HiGHS) picks the cheapest partition; this side needs nothing of the MILP
package.

Costs are checked lazily: the chosen cycles are built and verified; a cycle
whose dwell the builder had to lower gets its true (higher) cost and the
partition is solved again, until every chosen cost is the verified one. The
result is then optimal among the candidates' cycle schedules.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import numpy as np

from ..discretize import as_slotted
from ..energy import fits
from ..instance import SlottedInstance
from ..limits import run_slots
from ..result import CycleInfo, CycleStats
from ..schedule import Schedule
from ..verify import verify
from . import cycles as cyc
from .base import AnyInstance, HeuristicFailed, HeuristicRun
from .builder import BuiltSchedule, build_cycles, cycle_rows, dividing_dwell, max_dwell
from .periodic import periodize
from .size import relief_cells

EXHAUSTIVE_MAX_N = 16


@dataclass(frozen=True)
class CyclesOptResult:
    built: BuiltSchedule
    candidates: int
    exhaustive: bool
    rounds: int


def _travel(instance: SlottedInstance, path: tuple[int, ...]) -> float:
    stops = (0, *path, 0)
    return float(sum(instance.move[a, b] for a, b in itertools.pairwise(stops)))


def cheapest_orders(instance: SlottedInstance) -> dict[frozenset[int], tuple[int, ...]]:
    """Held-Karp over all subsets: the least-energy order station -> subset ->
    station, kept only for subsets a UAV can fly while covering each one slot."""
    n, mv = instance.subareas, instance.move
    full = 1 << n
    inner = mv[1:, 1:].copy()
    np.fill_diagonal(inner, np.inf)
    cost = np.full((full, n), np.inf)
    parent = np.full((full, n), -1, dtype=np.int64)
    idx = np.arange(n)
    bits = 1 << idx
    cost[bits, idx] = mv[0, 1:]
    for mask in range(1, full):
        c = cost[mask]
        if not np.isfinite(c).any():
            continue
        total = c[:, None] + inner
        arg = np.argmin(total, axis=0)
        val = total[arg, idx]
        free = (mask & bits) == 0
        nxt = idx[free]
        new = mask | bits[free]
        better = val[free] < cost[new, nxt]
        cost[new[better], nxt[better]] = val[free][better]
        parent[new[better], nxt[better]] = arg[free][better]
    back = mv[1:, 0]
    with_back = cost + back[None, :]
    best_last = np.argmin(with_back, axis=1)
    travel = with_back[np.arange(full), best_last]
    cover_sum = np.zeros(full)
    masks = np.arange(full)
    for j in range(n):
        cover_sum += np.where(masks & bits[j], instance.cover[j + 1], 0.0)
    feasible = np.nonzero(np.asarray(fits(instance.battery - travel - cover_sum, instance.battery)))[0]
    out: dict[frozenset[int], tuple[int, ...]] = {}
    for mask in feasible.tolist():
        if mask == 0:
            continue
        last, m, path = int(best_last[mask]), mask, []
        while last >= 0:
            path.append(last + 1)
            prev = int(parent[m, last])
            m &= ~(1 << last)
            last = prev
        out[frozenset(path)] = tuple(reversed(path))
    return out


def neighbourhood_orders(
    instance: SlottedInstance, size: int = 4, near: int = 7
) -> dict[frozenset[int], tuple[int, ...]]:
    """Subsets of size <= ``size`` among each subarea's ``near`` nearest, best order."""
    n, mv = instance.subareas, instance.move
    out: dict[frozenset[int], tuple[int, ...]] = {}
    for j in range(1, n + 1):
        others = [int(k) for k in np.argsort(mv[j, 1:], kind="stable") + 1 if k != j][: near - 1]
        for r in range(0, size):
            for rest in itertools.combinations(others, r):
                key = frozenset((j, *rest))
                if key in out:
                    continue
                out[key] = min(itertools.permutations(key), key=lambda p: (_travel(instance, p), p))
    return out


class _Costs:
    """A cycle's dwell and UAV count on one instance, as the partition prices it."""

    def __init__(self, instance: SlottedInstance) -> None:
        self.instance = instance
        self.period = instance.horizon if instance.mode == "periodic" else None
        self.rows_for = cache(self._rows_for)

    def dwell_of(self, path: tuple[int, ...]) -> int:
        """The largest dwell ``path`` allows (dividing the period in periodic mode); < 1: none."""
        d = max_dwell(self.instance, path)
        return d if self.period is None or d < 1 else dividing_dwell(self.period, d)

    def _rows_for(self, size: int, dwell: int) -> int:
        if self.period is not None:
            return size + -(-(size + 1 + self.instance.charge_slots) // dwell)
        # The hand-off rotation's row count depends on n and D only.
        return int(cycle_rows(self.instance, tuple(range(1, size + 1)), dwell)[0].shape[0])

    def cost(self, path: tuple[int, ...]) -> float:
        """UAVs of ``path`` at its largest dwell; inf when it cannot be flown."""
        d = self.dwell_of(path)
        return float(self.rows_for(len(path), d)) if d >= 1 else float("inf")


def _undominated(
    orders: dict[frozenset[int], tuple[int, ...]], costs: _Costs, n: int
) -> tuple[list[tuple[int, ...]], list[float]]:
    """The candidate cycles worth a column, and their costs."""
    columns: list[tuple[int, ...]] = []
    prices: list[float] = []
    single = {j: costs.cost((j,)) for j in range(1, n + 1)}
    # best[S]: cheapest known cover of S by candidate cycles. A cycle that costs
    # no less than best[S - j] + single[j] for some j is dominated and dropped.
    best: dict[frozenset[int], float] = {}
    for key, path in sorted(orders.items(), key=lambda kv: len(kv[0])):
        cost = costs.cost(path)
        split = min((best.get(key - {j}, float("inf")) + single[j] for j in key), default=float("inf"))
        best[key] = min(cost, split) if len(key) > 1 else cost
        if cost == float("inf") or (len(key) > 1 and cost >= split):
            continue
        columns.append(path)
        prices.append(cost)
    return columns, prices


def _cle_columns(instance: SlottedInstance, costs: _Costs) -> list[tuple[tuple[int, ...], float]]:
    """CLE's own cycles, at their verified cost (horizon) or steady-state cost (periodic)."""
    try:
        cle = cyc.find_cycles("cle", instance)
    except HeuristicFailed:
        return []
    if costs.period is None:
        built = build_cycles(instance, [c.subareas for c in cle.cycles])
        return [(b.subareas, float(b.rows)) for b in built.cycles]
    return [(c.subareas, costs.cost(c.subareas)) for c in cle.cycles if costs.dwell_of(c.subareas) >= 1]


def run(instance: SlottedInstance) -> CyclesOptResult:
    """Horizon mode: costs are the builder's row counts. Periodic mode: every
    dwell divides the period P and a cycle costs its steady-state rotation,
    n + ceil((n + 1 + Tc) / D); the chosen cycles are cut out of a long run
    (uavmilp.heuristics.periodic) and verified."""
    n = instance.subareas
    costs = _Costs(instance)
    exhaustive = n <= EXHAUSTIVE_MAX_N
    orders = cheapest_orders(instance) if exhaustive else neighbourhood_orders(instance)
    for j in range(1, n + 1):
        orders.setdefault(frozenset((j,)), (j,))
    columns, prices = _undominated(orders, costs, n)
    for path, price in _cle_columns(instance, costs):  # CLE's own cycles compete too
        columns.append(path)
        prices.append(price)
    rounds = 0
    while True:
        rounds += 1
        chosen = solve_partition(n, columns, prices)
        if costs.period is not None:
            predicted = int(sum(prices[c] for c in chosen))
            out = _periodic_result(instance, [columns[c] for c in chosen], predicted, len(columns), exhaustive, rounds)
            built = out.built
        else:
            built = build_cycles(instance, [columns[c] for c in chosen])
            out = CyclesOptResult(built, len(columns), exhaustive, rounds)
        if not _recost(prices, chosen, built, costs, n):
            return out


def _recost(prices: list[float], chosen: list[int], built: BuiltSchedule, costs: _Costs, n: int) -> bool:
    """Give the chosen columns their true costs; True when one changed (solve again).

    A chosen cycle that cannot run in slots at all is priced out. Otherwise
    each gets the cost of its built rotation: the verified rows (horizon), or
    the steady state at the dwell the builder settled on (periodic), which
    only ever raises a periodic cost."""
    if built.split:
        for k in built.split:
            prices[chosen[k]] = float(10 * n + 10)
        return True
    changed = False
    for col, b in zip(chosen, built.cycles):
        if costs.period is None:
            actual = float(b.rows)
            if actual != prices[col]:
                prices[col], changed = actual, True
        else:
            actual = float(costs.rows_for(len(b.subareas), b.dwell_slots))
            if actual > prices[col]:
                prices[col], changed = actual, True
    return changed


def _periodic_result(
    instance: SlottedInstance,
    paths: list[tuple[int, ...]],
    predicted: int,
    candidates: int,
    exhaustive: bool,
    rounds: int,
) -> CyclesOptResult:
    period = instance.horizon
    runs: list[BuiltSchedule] = []

    def long_run(long: SlottedInstance) -> Schedule:
        runs.append(build_cycles(long, paths, period=period))
        return runs[-1].schedule

    schedule = periodize(instance, long_run)
    report = verify(instance, schedule)
    notes = runs[-1].notes
    if report.fleet != predicted:
        notes = (
            *notes,
            f"the periodic schedule uses {report.fleet} UAVs, the steady-state costs predicted {predicted}",
        )
    built = BuiltSchedule(schedule, report, runs[-1].cycles, notes, runs[-1].split)
    return CyclesOptResult(built, candidates, exhaustive, rounds)


def solve_partition(items: int, columns: list[tuple[int, ...]], costs: list[float]) -> list[int]:
    """Indices of the columns (subsets of 1..items) that cover every item
    exactly once at least total cost; raises HeuristicFailed if none does."""
    # scipy loads here: the size guard imports the registry whenever an instance is read
    import scipy.sparse as sp
    from scipy.optimize import Bounds, LinearConstraint, milp

    if not columns:
        raise HeuristicFailed("no cycle can be flown while covering each of its subareas one slot")
    index = np.array([j - 1 for col in columns for j in col], dtype=np.int64)
    owner = np.repeat(np.arange(len(columns)), [len(col) for col in columns])
    a = sp.csr_array((np.ones(len(index)), (index, owner)), shape=(items, len(columns)))
    finite = np.isfinite(costs)
    out = milp(
        np.where(finite, costs, 0.0),
        constraints=LinearConstraint(a, 1.0, 1.0),
        integrality=np.ones(len(columns)),
        bounds=Bounds(0.0, np.where(finite, 1.0, 0.0)),
    )
    if out.status != 0 or out.x is None:
        raise HeuristicFailed(f"no partition into cycles that can be flown exists ({out.message})")
    return [c for c in range(len(columns)) if out.x[c] > 0.5]


class CyclesOpt:
    """The optimal partition into the paper's hand-off cycles."""

    name = "cycles-opt"
    summary = "the cheapest partition of the subareas into the paper's hand-off cycles (set partitioning)"
    warm_start_max_subareas: int | None = 12

    def run(self, instance: AnyInstance, slotted: SlottedInstance | None = None) -> HeuristicRun:
        inst = as_slotted(instance) if slotted is None else slotted
        out = run(inst)
        cycles = tuple(CycleInfo(b.subareas, b.spares, b.spares, b.dwell_slots) for b in out.built.cycles)
        among = "all cycle partitions" if out.exhaustive else "the generated candidate cycles"
        if inst.mode == "periodic":
            among += " (rotations whose dwell divides the period)"
        stats = CycleStats(cycles, None, "slotted", out.candidates, among, out.built.notes)
        return HeuristicRun(out.built.schedule, stats)

    def estimate_cells(self, instance: SlottedInstance) -> int:
        """SM's rows bound the chosen cycles' (SM's cycles are among the candidates)."""
        return relief_cells(instance, run_slots(instance.horizon, instance.mode))
