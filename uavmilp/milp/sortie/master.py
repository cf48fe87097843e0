"""The restricted master LP in HiGHS, reduced costs, and the Lagrangian bound from any duals."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...instance import SlottedInstance
from ...progress import Clock
from ...result import Termination
from ..highs import _highspy, new_highs, run, run_here, set_options, termination_of
from .flight import Action, Flight, busy_slots, cover_slots, period_of

_NO_LIMIT = 2**31 - 1  # HiGHS's default simplex_iteration_limit


class Master:
    """The restricted master LP in HiGHS.

    Column 0 is the fleet F (cost 1, -1 in every busy row); every other column
    is one sortie (cost 0, +1 in the cover rows it covers and the busy rows of
    the slots it keeps a UAV busy). Rows: "subarea j is covered in slot t" (= 1)
    for j = 1..N, t = 1..T-1, then "busy UAVs in slot t <= F" for t = 0..T.
    Periodic mode: cover rows for t = 0..P-1 and busy rows for t = 0..P-1, a
    sortie's slots taken mod P (a sortie longer than P may have a coefficient
    above 1 in a row). Without a seed, one artificial column per cover row (cost
    ``artificial_cost``) makes it feasible.
    """

    def __init__(self, instance: SlottedInstance, threads: int | None = None, simplex_strategy: int = 4) -> None:
        self.inst = instance
        self.clock: Clock | None = None  # the run's clock, if any: the LP solves derive theirs from it
        self.direct_runs = False  # LPs in the calling thread, without interrupt callbacks (.branch)
        n = instance.subareas
        self.slots = cover_slots(instance)
        self.period = period_of(instance)
        self.n_busy = busy_slots(instance)
        self.n_cover = n * len(self.slots)
        self.busy0 = self.n_cover
        self.rows = self.n_cover + self.n_busy
        self.flights: list[Flight] = []
        self.keys: set[tuple[int, tuple[Action, ...]]] = set()
        self.artificial: list[int] = []  # column ids of artificial columns
        self.h = new_highs([] if threads is None else [("threads", threads)])
        h = self.h
        lower = np.concatenate([np.ones(self.n_cover), np.full(self.n_busy, -math.inf)])
        upper = np.concatenate([np.ones(self.n_cover), np.zeros(self.n_busy)])
        h.addRows(self.rows, lower, upper, 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0))
        busy = np.arange(self.busy0, self.rows, dtype=np.int32)
        h.addCol(1.0, 0.0, math.inf, len(busy), busy, -np.ones(len(busy)))
        # New columns leave the basis primal feasible: the primal simplex goes on from it.
        tight = [("dual_feasibility_tolerance", 1e-9), ("primal_feasibility_tolerance", 1e-9)]
        set_options(h, [*tight, ("simplex_strategy", simplex_strategy)])
        self.columns = 1  # HiGHS columns so far

    def cover_row(self, j: int, t: int) -> int:
        if self.period is not None:
            t %= self.period
        return (j - 1) * len(self.slots) + (t - self.slots.start)

    def add_artificial(self, cost: float) -> None:
        for r in range(self.n_cover):
            self.h.addCol(cost, 0.0, math.inf, 1, np.array([r], np.int32), np.ones(1))
            self.artificial.append(self.columns)
            self.columns += 1

    def column_of(self, f: Flight) -> tuple[np.ndarray, np.ndarray]:
        """The sortie's rows and coefficients (above 1 where it wraps onto a row more than once)."""
        if self.period is None:
            cov = [self.cover_row(j, t) for j, t in f.covers if 1 <= t <= self.inst.horizon - 1]
            busy = list(range(self.busy0 + f.depart, self.busy0 + f.busy_until(self.inst) + 1))
            return np.array(cov + busy, dtype=np.int32), np.ones(len(cov) + len(busy))
        cov = [self.cover_row(j, t) for j, t in f.covers]
        busy = [self.busy0 + t % self.period for t in range(f.depart, f.busy_until(self.inst) + 1)]
        rows, counts = np.unique(np.array(cov + busy, dtype=np.int32), return_counts=True)
        return rows.astype(np.int32), counts.astype(float)

    def columns_of(self, new: list[Flight]) -> list[tuple[np.ndarray, np.ndarray]]:
        """The columns of flights about to be added (:meth:`add`), in order."""
        return [self.column_of(f) for f in new]

    def add(self, flights: list[Flight] | tuple[Flight, ...]) -> int:
        """Add the flights not yet in the master; returns how many were new."""
        new = []
        for f in flights:
            key = (f.depart, f.actions)
            if key not in self.keys:
                self.keys.add(key)
                new.append(f)
        if not new:
            return 0
        cols = self.columns_of(new)
        starts = np.cumsum([0] + [len(i) for i, _ in cols[:-1]]).astype(np.int32)
        ind = np.concatenate([i for i, _ in cols]).astype(np.int32)
        val = np.concatenate([v for _, v in cols])
        k = len(new)
        self.h.addCols(k, np.zeros(k), np.zeros(k), np.full(k, math.inf), len(ind), starts, ind, val)
        self.flights.extend(new)
        self.columns += k
        return k

    def solve_lp(
        self, time_limit_s: float, central: bool = False, stopped: tuple[Termination, ...] = ()
    ) -> tuple[float, np.ndarray, np.ndarray] | None:
        """(objective, cover duals (N+1, T+1), busy prices w (T+1,)) or None if the LP did not finish
        (periodic mode: (N+1, P) and (P,)).

        ``central``: HiGHS's interior point method without crossover, whose duals lie inside the
        optimal dual face instead of at one of its vertices (the master is highly degenerate)."""
        h = self.h
        # HiGHS compares time_limit with its run time summed over every run of this instance.
        limit = h.getRunTime() + max(1e-3, float(time_limit_s)) if math.isfinite(time_limit_s) else math.inf
        set_options(h, [("solver", "ipm" if central else "simplex"), ("run_crossover", "off" if central else "on")])
        set_options(h, [("time_limit", limit)])
        limit_s = time_limit_s if math.isfinite(time_limit_s) else None
        clock = Clock(limit_s) if self.clock is None else self.clock.limited(limit_s)
        # In a thread of its own, so a Ctrl-C stops it (uavmilp.milp.highs.run); the search's short
        # node LPs run in place (run_here).
        finished = run_here(h, clock) if self.direct_runs else run(h, clock)
        if clock.interrupted:
            raise KeyboardInterrupt  # the column generation ends with what it has (uavmilp.milp.sortie)
        if not finished or termination_of(h.getModelStatus()) not in (Termination.OPTIMAL, *stopped):
            return None
        y = np.asarray(h.getSolution().row_dual, dtype=float)
        pi = dual_array(self.inst)
        pi[1:, self.slots.start : self.slots.stop] = y[: self.n_cover].reshape(self.inst.subareas, len(self.slots))
        # HiGHS: reduced cost = c - A^T y; a binding <= row of a minimisation has y <= 0.
        w = np.maximum(0.0, -y[self.busy0 : self.rows])  # rows past self.rows: branching rows (.branch)
        return float(h.getInfo().objective_function_value), pi, w

    def trial_lp(self, time_limit_s: float, iterations: int | None = None) -> float | None:
        """The restricted master LP's objective, after at most ``iterations`` simplex iterations
        (None: at its optimum), or None if it did not get that far: a value to rank branching
        candidates by.

        From a dual feasible basis the dual simplex raises the objective towards the optimum with
        every iteration, so a value stopped early is a cheaper, smaller version of the same ranking."""
        if iterations is None:
            got = self.solve_lp(time_limit_s)
            return None if got is None else got[0]
        set_options(self.h, [("simplex_iteration_limit", int(iterations))])
        try:
            got = self.solve_lp(time_limit_s, stopped=(Termination.ITERATION_LIMIT,))
        finally:
            set_options(self.h, [("simplex_iteration_limit", _NO_LIMIT)])
        return None if got is None else got[0]

    def save_basis(self) -> SavedBasis:
        """HiGHS's current basis (to warm-start a later solve with :meth:`restore_basis`)."""
        b = self.h.getBasis()
        return SavedBasis(tuple(b.col_status), tuple(b.row_status))

    def restore_basis(self, saved: SavedBasis) -> None:
        """Load a basis saved earlier. The master has only grown since: the columns added
        after it are nonbasic at their lower bound 0 and the rows added after it basic, so
        the basis keeps its rank and stays dual feasible wherever it was."""
        hs = _highspy()
        h = self.h
        b = hs.HighsBasis()
        b.col_status = [*saved.cols, *[hs.HighsBasisStatus.kLower] * (int(h.getNumCol()) - len(saved.cols))]
        b.row_status = [*saved.rows, *[hs.HighsBasisStatus.kBasic] * (int(h.getNumRow()) - len(saved.rows))]
        b.valid, b.alien = True, False
        h.setBasis(b)

    def artificial_in_use(self) -> bool:
        if not self.artificial:
            return False
        x = np.asarray(self.h.getSolution().col_value)
        return bool(x[self.artificial].max() > 1e-9)


@dataclass(frozen=True)
class SavedBasis:
    """The master's simplex basis at some point: HiGHS's status of each column and row."""

    cols: tuple[Any, ...]
    rows: tuple[Any, ...]

    def without(self, keep: np.ndarray) -> SavedBasis:
        """The same basis after the columns outside ``keep`` (a mask over the columns then,
        covering at least those saved) were deleted: they must be nonbasic here."""
        return SavedBasis(tuple(s for s, k in zip(self.cols, keep) if k), self.rows)


def time_left(deadline: float, clock: Clock | None) -> float:
    """Seconds to ``deadline``, or -1 once ``clock`` is cancelled or interrupted (stopped from
    outside: every step then ends as at its deadline)."""
    if clock is not None and (clock.cancelled or clock.interrupted):
        return -1.0
    return deadline - time.perf_counter()


def dual_array(instance: SlottedInstance) -> np.ndarray:
    """Zero cover duals: (N+1, T+1) in horizon mode, (N+1, P) in periodic mode (slots mod P)."""
    return np.zeros((instance.subareas + 1, busy_slots(instance)))


def reduced_cost(instance: SlottedInstance, flight: Flight, pi: np.ndarray, w: np.ndarray) -> float:
    """A sortie's reduced cost: the busy prices of the slots it keeps a UAV busy minus its cover duals
    (periodic mode: slots mod P, a slot counted as often as the sortie passes it)."""
    if instance.mode == "periodic":
        p = instance.horizon
        busy = float(sum(w[t % p] for t in range(flight.depart, flight.busy_until(instance) + 1)))
        return busy - float(sum(pi[j, t % p] for j, t in flight.covers))
    busy = float(np.sum(w[flight.depart : flight.busy_until(instance) + 1]))
    return busy - float(sum(pi[j, t] for j, t in flight.covers))


def lagrangian_bound(
    instance: SlottedInstance, pi: np.ndarray, w: np.ndarray, rho: float, lower: float, upper: float
) -> float:
    """A lower bound on the optimal fleet from any duals (derivation: docs/formulation.md).

    For cover duals ``pi`` (any sign), busy prices ``w >= 0`` and ``rho`` no more
    than rc_s / |covers(s)| for every covering sortie s: F* >= sum(pi) +
    N (T-1) rho + (1 - sum(w)) F*, where the last term is bounded with
    ``lower <= F* <= upper``. Periodic mode: N P cover rows, and a sortie's
    covers counted with multiplicity (the master's coefficients), so the same holds.
    """
    n, slots = instance.subareas, cover_slots(instance)
    total_w = float(np.sum(w))
    slack = 1.0 - total_w
    f_ref = lower if slack >= 0 else upper
    if slack < 0 and not math.isfinite(upper):
        return -math.inf
    return float(np.sum(pi[1:, slots.start : slots.stop])) + n * len(slots) * min(rho, 0.0) + slack * f_ref


def chain_bound(instance: SlottedInstance, pi: np.ndarray, chain_value: float, lower: float, upper: float) -> float:
    """The UAV-timeline Lagrangian bound from cover duals alone (derivation: docs/formulation.md).

    Relax only the cover rows with ``pi``; the station rows stay, and a solution
    with fleet F is then F timelines of one UAV each (the decode argument), each
    worth at least ``chain_value`` = min over timelines of −Σ π covered (≤ 0,
    :meth:`Pricer.chain`). So F* ≥ Σ π + F* (1 + chain_value), hence both
    F* ≥ Σ π / (−chain_value) (when chain_value < 0) and F* ≥ Σ π + F_ref (1 +
    chain_value) with ``lower ≤ F_ref ≤ upper``; the larger is returned.
    """
    total = float(np.sum(pi[1:, 1 : instance.horizon]))
    slack = 1.0 + chain_value
    best = -math.inf
    if chain_value < 0:
        best = total / -chain_value
    f_ref = lower if slack >= 0 else upper
    if math.isfinite(f_ref):
        best = max(best, total + slack * f_ref)
    return best


def chain_duals(pi: np.ndarray, ready: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """A dual feasible point of the whole sortie LP from a timeline pricing run (docs/formulation.md).

    With ``ready`` the chain costs of :class:`Chain` (h = ``ready[-1]`` < 0),
    scale π by 1/(−h) and set w_t = (ready[t] − ready[t+1]) / (−h) ≥ 0: then
    Σ w = 1 (the fleet column prices at 0) and every sortie's reduced cost
    w(busy(s)) − π(s) = (ready[d] − ready[e+1] − π(s)) / (−h) ≥ 0, since
    departing in d after the best chain ready by d and flying s makes a chain
    ready from e + 1. Its value Σ π / (−h) is the timeline bound. None when h ≥ 0.
    """
    h = float(ready[-1])
    if not h < 0:
        return None
    w = np.maximum(0.0, (ready[:-1] - ready[1:]) / -h)
    return pi / -h, w


__all__ = ["Master", "chain_bound", "chain_duals", "dual_array", "lagrangian_bound", "reduced_cost"]
