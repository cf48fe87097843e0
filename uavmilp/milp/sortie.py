"""The sortie formulation: column generation over sorties (docs/formulation.md, "The sortie formulation").

A UAV always leaves the station full, so its battery is a property of one
*sortie*, the flight from a departure to the next arrival at the station. The
master LP chooses sorties (columns) so that every (subarea, slot) is covered
exactly once and at most F UAVs are busy (away or charging) in any slot; the
pricing problem is a resource-constrained shortest path over (location, slot)
with the battery as the resource, solved exactly by labelling with dominance
at the instance's exact energies (the verifier's own float arithmetic and
tolerance ε = 1e-9·E, :mod:`uavmilp.energy`).

What it proves: the LP value when pricing finds no negative reduced cost
column, and at every iteration a Lagrangian (Farley-style) bound computed from
the duals; both rounded up are lower bounds on the fleet. What it builds: an
integer solution of the restricted master (HiGHS MIP over the generated
columns), decoded to a :class:`~uavmilp.schedule.Schedule` by assigning
sorties to UAVs greedily by their station times. A restricted master gives
schedules, never bounds.

Horizon mode only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import highspy
import numpy as np

from ..bounds import sortie_cover_cap
from ..energy import tolerance
from ..instance import SlottedInstance
from ..progress import Progress
from ..schedule import COVER, MOVE, Schedule, ScheduleBuilder
from .highs import ceil_bound, new_highs, set_start, solve_mip

Action = tuple[int, int, int]  # (kind, src, dst) as in Schedule

RC_TOL = 1e-9  # a column prices out below -RC_TOL (reduced costs are O(1): the objective is a UAV count)
_PRUNE_SLACK = 1e-9  # relative: a label is dropped only when even the cheapest way home misses by this much more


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


# --------------------------------------------------------------------------- pricing


@dataclass(frozen=True)
class Pricing:
    """What one pricing run found.

    ``min_rc`` is the least reduced cost over *all* sorties (exact: labelling
    with dominance drops no label that could lead to a better sortie);
    ``flights`` some sorties with negative reduced cost, their reduced costs in
    ``rcs``; ``labels`` the labels kept over all (location, slot) nodes.
    """

    min_rc: float
    flights: tuple[Flight, ...]
    rcs: tuple[float, ...]
    labels: int
    seconds: float


class OutOfTimeInPricing(Exception):
    """The deadline passed while pricing (the run has no valid answer for this iteration)."""


class Pricer:
    """Resource-constrained shortest paths over (location, slot) for one instance.

    A label at the start of slot t at subarea j holds the battery left (the
    verifier's float arithmetic: each action's energy subtracted in turn from
    E) and the reduced cost so far. Label (b1, c1) dominates (b2, c2) at the same
    node when b1 >= b2 and c1 <= c2: every continuation of the second is one of
    the first, as feasible (float subtraction is monotone) and with the same
    cost change. All departure slots are priced in one pass over time, since
    the cost of a slot does not depend on when the sortie left.
    """

    def __init__(self, instance: SlottedInstance) -> None:
        if instance.mode != "horizon":
            raise ValueError("the sortie pricing is for horizon mode")
        self.inst = instance
        self.n, self.horizon, self.tc = instance.subareas, instance.horizon, instance.charge_slots
        self.full = float(instance.battery)
        self.eps = tolerance(instance.battery)
        self.cover = np.asarray(instance.cover, dtype=float)
        self.move = np.asarray(instance.move, dtype=float)
        # Least energy home from each location (a lower bound: paths through the station included).
        d = self.move.copy()
        for k in range(self.n + 1):
            d = np.minimum(d, d[:, k : k + 1] + d[k : k + 1, :])
        self.home = d[:, 0]
        self.floor = -self.eps
        self.prune = -self.eps - _PRUNE_SLACK * self.full
        # Energy of each (label location, destination 1..N) step: a move, the diagonal a cover.
        step = self.move[:, 1:].copy()
        for j in range(1, self.n + 1):
            step[j, j - 1] = self.cover[j]
        self.step = step
        self.depart_b = self.full - self.move[0, 1:]

    def run(
        self, cover_dual: np.ndarray, busy_w: np.ndarray, limit: int, deadline: float = math.inf, per_key: int = 1
    ) -> Pricing:
        """Price every sortie.

        Parameters
        ----------
        cover_dual
            (N+1, T+1): the dual of "subarea j is covered in slot t" (0 where there is no row).
        busy_w
            (T+1,): the price of one busy UAV in slot t (minus the busy row's dual, >= 0).
        limit
            Return at most this many negative reduced cost sorties, the most negative first,
            at most ``per_key`` of them per arrival slot and last subarea.
        deadline
            ``time.perf_counter()`` past which :class:`OutOfTimeInPricing` is raised.
        """
        t0 = time.perf_counter()
        n, horizon = self.n, self.horizon
        w = np.asarray(busy_w, dtype=float)
        csum = np.concatenate([[0.0], np.cumsum(w)])
        # Charging after an arrival in slot t keeps the UAV busy in t+1..min(t+Tc, T).
        tail = np.array([csum[min(t + self.tc, horizon) + 1] - csum[t + 1] for t in range(horizon + 1)])
        dests = np.arange(1, n + 1)
        store_b: list[np.ndarray] = []
        store_loc: list[np.ndarray] = []
        store_par: list[np.ndarray] = []
        b = np.empty(0)
        c = np.empty(0)
        loc = np.empty(0, dtype=np.int64)
        store_b.append(b)
        store_loc.append(loc)
        store_par.append(loc)
        end_t: list[np.ndarray] = []
        end_i: list[np.ndarray] = []
        end_rc: list[np.ndarray] = []
        end_loc: list[np.ndarray] = []
        labels = 0
        for t in range(horizon + 1):
            if time.perf_counter() > deadline:
                raise OutOfTimeInPricing
            if len(b):
                ok = (b - self.move[loc, 0]) >= self.floor
                idx = np.nonzero(ok)[0]
                end_t.append(np.full(len(idx), t))
                end_i.append(idx)
                end_rc.append(c[idx] + w[t] + tail[t])
                end_loc.append(loc[idx])
            if t == horizon:
                break
            # Candidates at the start of slot t + 1: departures, then every label's cover or move.
            cand_b = [self.depart_b]
            cand_c = [np.full(n, w[t])]
            cand_k = [dests]
            cand_p = [np.full(n, -1, dtype=np.int64)]
            if len(b):
                nb = b[:, None] - self.step[loc]
                nc = np.repeat((c + w[t])[:, None], n, axis=1)
                rows = np.arange(len(b))
                if 1 <= t <= horizon - 1:
                    nc[rows, loc - 1] -= cover_dual[loc, t]
                else:
                    nb[rows, loc - 1] = -math.inf
                cand_b.append(nb.ravel())
                cand_c.append(nc.ravel())
                cand_k.append(np.tile(dests, len(b)))
                cand_p.append(np.repeat(rows, n))
            ab = np.concatenate(cand_b)
            ac = np.concatenate(cand_c)
            ak = np.concatenate(cand_k)
            ap = np.concatenate(cand_p)
            keep = (ab >= self.floor) & (ab - self.home[ak] >= self.prune)
            ab, ac, ak, ap = ab[keep], ac[keep], ak[keep], ap[keep]
            order = np.lexsort((ac, -ab, ak))
            ab, ac, ak, ap = ab[order], ac[order], ak[order], ap[order]
            # Pareto filter within each destination: keep a label only if it is cheaper than every
            # label with at least its battery (sorted by battery descending, cost ascending).
            good = np.zeros(len(ab), dtype=bool)
            bounds = np.searchsorted(ak, np.arange(1, n + 2))
            for k in range(n):
                lo, hi = bounds[k], bounds[k + 1]
                if lo == hi:
                    continue
                seg = ac[lo:hi]
                run_min = np.minimum.accumulate(seg)
                good[lo] = True
                good[lo + 1 : hi] = seg[1:] < run_min[:-1]
            b, c, loc, par = ab[good], ac[good], ak[good], ap[good]
            labels += len(b)
            store_b.append(b)
            store_loc.append(loc)
            store_par.append(par)
        if not end_rc:
            return Pricing(math.inf, (), (), labels, time.perf_counter() - t0)
        et, ei, erc, el = (np.concatenate(x) for x in (end_t, end_i, end_rc, end_loc))
        min_rc = float(erc.min()) if len(erc) else math.inf
        neg = np.nonzero(erc < -RC_TOL)[0]
        neg = neg[np.argsort(erc[neg], kind="stable")]
        chosen: list[int] = []
        seen: dict[tuple[int, int], int] = {}
        for i in neg:
            key = (int(et[i]), int(el[i]))
            if seen.get(key, 0) >= per_key:
                continue
            seen[key] = seen.get(key, 0) + 1
            chosen.append(int(i))
            if len(chosen) >= limit:
                break
        flights = tuple(self._path(store_loc, store_par, int(et[i]), int(ei[i])) for i in chosen)
        rcs = tuple(float(erc[i]) for i in chosen)
        return Pricing(min_rc, flights, rcs, labels, time.perf_counter() - t0)

    @staticmethod
    def _path(store_loc: list[np.ndarray], store_par: list[np.ndarray], t_end: int, i: int) -> Flight:
        """The sortie of label i at the start of slot t_end, flying home in slot t_end."""
        here = int(store_loc[t_end][i])
        acts: list[Action] = [(MOVE, here, 0)]
        t = t_end
        while True:
            p = int(store_par[t][i])
            if p < 0:
                acts.append((MOVE, 0, here))
                break
            prev = int(store_loc[t - 1][p])
            acts.append((COVER, here, 0) if prev == here else (MOVE, prev, here))
            here, i, t = prev, p, t - 1
        acts.reverse()
        return Flight(t - 1, t_end, tuple(acts))


# --------------------------------------------------------------------------- master


class Master:
    """The restricted master LP in HiGHS.

    Column 0 is the fleet F (cost 1, -1 in every busy row); every other column
    is one sortie (cost 0, +1 in the cover rows it covers and the busy rows of
    the slots it keeps a UAV busy). Rows: "subarea j is covered in slot t" (= 1)
    for j = 1..N, t = 1..T-1, then "busy UAVs in slot t <= F" for t = 0..T.
    Without a seed, one artificial column per cover row (cost ``artificial_cost``)
    makes it feasible.
    """

    def __init__(self, instance: SlottedInstance, threads: int | None = None, simplex_strategy: int = 4) -> None:
        self.inst = instance
        n, horizon = instance.subareas, instance.horizon
        self.n_cover = n * (horizon - 1)
        self.busy0 = self.n_cover
        self.rows = self.n_cover + horizon + 1
        self.flights: list[Flight] = []
        self.keys: set[tuple[int, tuple[Action, ...]]] = set()
        self.artificial: list[int] = []  # column ids of artificial columns
        self.h = new_highs(threads)
        h = self.h
        lower = np.concatenate([np.ones(self.n_cover), np.full(horizon + 1, -math.inf)])
        upper = np.concatenate([np.ones(self.n_cover), np.zeros(horizon + 1)])
        h.addRows(self.rows, lower, upper, 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0))
        busy = np.arange(self.busy0, self.rows, dtype=np.int32)
        h.addCol(1.0, 0.0, math.inf, len(busy), busy, -np.ones(len(busy)))
        h.setOptionValue("dual_feasibility_tolerance", 1e-9)
        h.setOptionValue("primal_feasibility_tolerance", 1e-9)
        # New columns leave the basis primal feasible: the primal simplex goes on from it.
        h.setOptionValue("simplex_strategy", simplex_strategy)
        self.columns = 1  # HiGHS columns so far

    def cover_row(self, j: int, t: int) -> int:
        return (j - 1) * (self.inst.horizon - 1) + (t - 1)

    def add_artificial(self, cost: float) -> None:
        for r in range(self.n_cover):
            self.h.addCol(cost, 0.0, math.inf, 1, np.array([r], np.int32), np.ones(1))
            self.artificial.append(self.columns)
            self.columns += 1

    def column_of(self, f: Flight) -> np.ndarray:
        cov = [self.cover_row(j, t) for j, t in f.covers if 1 <= t <= self.inst.horizon - 1]
        busy = list(range(self.busy0 + f.depart, self.busy0 + f.busy_until(self.inst) + 1))
        return np.array(cov + busy, dtype=np.int32)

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
        idx = [self.column_of(f) for f in new]
        starts = np.cumsum([0] + [len(i) for i in idx[:-1]]).astype(np.int32)
        ind = np.concatenate(idx).astype(np.int32)
        k = len(new)
        self.h.addCols(k, np.zeros(k), np.zeros(k), np.full(k, math.inf), len(ind), starts, ind, np.ones(len(ind)))
        self.flights.extend(new)
        self.columns += k
        return k

    def solve_lp(self, time_limit_s: float, central: bool = False) -> tuple[float, np.ndarray, np.ndarray] | None:
        """(objective, cover duals (N+1, T+1), busy prices w (T+1,)) or None if the LP did not finish.

        ``central``: HiGHS's interior point method without crossover, whose duals lie inside the
        optimal dual face instead of at one of its vertices (the master is highly degenerate)."""
        h = self.h
        h.setOptionValue("solver", "ipm" if central else "simplex")
        h.setOptionValue("run_crossover", "off" if central else "on")
        # HiGHS compares time_limit with its run time summed over every run of this instance.
        limit = h.getRunTime() + max(1e-3, float(time_limit_s)) if math.isfinite(time_limit_s) else math.inf
        h.setOptionValue("time_limit", limit)
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        y = np.asarray(h.getSolution().row_dual, dtype=float)
        n, horizon = self.inst.subareas, self.inst.horizon
        pi = np.zeros((n + 1, horizon + 1))
        pi[1:, 1:horizon] = y[: self.n_cover].reshape(n, horizon - 1)
        # HiGHS: reduced cost = c - A^T y; a binding <= row of a minimisation has y <= 0.
        w = np.maximum(0.0, -y[self.busy0 :])
        return float(h.getInfo().objective_function_value), pi, w

    def artificial_in_use(self) -> bool:
        if not self.artificial:
            return False
        x = np.asarray(self.h.getSolution().col_value)
        return bool(x[self.artificial].max() > 1e-9)


def reduced_cost(instance: SlottedInstance, flight: Flight, pi: np.ndarray, w: np.ndarray) -> float:
    """A sortie's reduced cost: the busy prices of the slots it keeps a UAV busy minus its cover duals."""
    busy = float(np.sum(w[flight.depart : flight.busy_until(instance) + 1]))
    return busy - float(sum(pi[j, t] for j, t in flight.covers))


def lagrangian_bound(
    instance: SlottedInstance, pi: np.ndarray, w: np.ndarray, rho: float, lower: float, upper: float
) -> float:
    """A lower bound on the optimal fleet from any duals (derivation: docs/formulation.md).

    For cover duals ``pi`` (any sign), busy prices ``w >= 0`` and ``rho`` no more
    than rc_s / |covers(s)| for every covering sortie s: F* >= sum(pi) +
    N (T-1) rho + (1 - sum(w)) F*, where the last term is bounded with
    ``lower <= F* <= upper``.
    """
    n, horizon = instance.subareas, instance.horizon
    total_w = float(np.sum(w))
    slack = 1.0 - total_w
    f_ref = lower if slack >= 0 else upper
    if slack < 0 and not math.isfinite(upper):
        return -math.inf
    return float(np.sum(pi[1:, 1:horizon])) + n * (horizon - 1) * min(rho, 0.0) + slack * f_ref


# --------------------------------------------------------------------------- decode


def decode(instance: SlottedInstance, flights: list[Flight]) -> Schedule:
    """Assign sorties (with repetition) to UAVs and write the schedule.

    Sorties in order of departure; each goes to a UAV that is ready (its last
    sortie's arrival plus Tc charge slots are over) or to a new one. Busy
    intervals [depart, arrive + Tc] of one UAV are disjoint, so this uses as
    many UAVs as the most sorties busy in one slot (interval graphs are
    perfect; UAVs are identical).
    """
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


# --------------------------------------------------------------------------- the formulation


@dataclass(frozen=True)
class SortieOutcome:
    """What the column generation found.

    Attributes
    ----------
    schedule
        The restricted master's integer solution decoded (not yet verified), or None.
    lp_value
        The master LP value when pricing closed (proved that no column prices out), else None.
    lagrangian_bound
        The best Lagrangian bound found (valid at every iteration), or None.
    bound
        The best proven integer bound: ceil of ``lp_value`` and ``lagrangian_bound``
        (1e-6 tolerance); None without either, or when it is below 1.
    columns, iterations
        Sorties in the master at the end; column generation iterations.
    pricing_s, master_s, mip_s
        Seconds in pricing, in the master LP, in the restricted master MIP.
    closed
        Pricing proved that the LP is optimal over all sorties.
    interrupted
        The run was stopped by KeyboardInterrupt.
    message
        What happened, one sentence.
    labels
        Labels kept by the last complete pricing run (a size measure).
    """

    schedule: Schedule | None
    lp_value: float | None
    lagrangian_bound: float | None
    bound: int | None
    columns: int
    iterations: int
    pricing_s: float
    master_s: float
    mip_s: float
    closed: bool
    message: str
    interrupted: bool = False
    labels: int = 0
    mip_fleet: int | None = None


class Sortie:
    """Column generation over sorties (exact energies, no energy grid)."""

    name = "sortie"
    summary = "column generation over sorties: exact-energy LP bound, restricted-master MIP schedules (horizon mode)"
    energy_grid = False

    def __init__(
        self,
        columns_per_iteration: int = 200,
        farley_every: int = 5,
        mip_share: float = 0.2,
        smoothing: float = 0.5,
        uniform_center: bool = True,
        central: bool = False,
        per_key: int = 1,
        mip: bool = True,
        simplex_strategy: int = 4,
        threads: int | None = None,
    ) -> None:
        self.columns_per_iteration = columns_per_iteration
        self.farley_every = farley_every
        self.mip_share = mip_share
        self.smoothing = smoothing
        self.uniform_center = uniform_center
        self.central = central
        self.per_key = per_key
        self.mip = mip
        self.simplex_strategy = simplex_strategy
        self.threads = threads

    def unsupported(self, instance: SlottedInstance) -> str | None:
        """Why the formulation cannot take this instance, or None."""
        if instance.mode != "horizon":
            return "the sortie formulation supports horizon mode only"
        return None

    def solve(
        self,
        instance: SlottedInstance,
        *,
        fleet_bound: int,
        warm: Schedule | None,
        time_limit_s: float | None,
        progress: Progress,
    ) -> SortieOutcome:
        """Generate columns until pricing closes or time runs out, then solve the restricted master as a MIP.

        Parameters
        ----------
        instance
            A horizon-mode slotted instance.
        fleet_bound
            A proven lower bound on the fleet (the combinatorial bound); the
            MIP starts from it and the Lagrangian bound uses it.
        warm
            A verified schedule: its sorties seed the master (feasible from the
            start) and it is the MIP's start. None: artificial columns.
        time_limit_s
            Seconds for the whole call, or None.
        progress
            Progress lines.
        """
        run = _Run(self, instance, fleet_bound, warm, time_limit_s, progress)
        return run.go()


class _Run:
    """One column generation run (its state, so an interrupt can return what it has)."""

    def __init__(
        self,
        form: Sortie,
        instance: SlottedInstance,
        fleet_bound: int,
        warm: Schedule | None,
        time_limit_s: float | None,
        progress: Progress,
    ) -> None:
        self.form, self.inst, self.fleet_bound, self.warm, self.progress = form, instance, fleet_bound, warm, progress
        self.t0 = time.perf_counter()
        self.deadline = math.inf if time_limit_s is None else self.t0 + float(time_limit_s)
        self.cg_deadline = math.inf if time_limit_s is None else self.t0 + float(time_limit_s) * (1.0 - form.mip_share)
        self.upper = math.inf if warm is None else float(warm.fleet)
        self.lp_value: float | None = None
        self.lagr: float | None = None
        self.closed = False
        self.iterations = 0
        self.pricing_s = self.master_s = self.mip_s = 0.0
        self.labels = 0
        self.master: Master | None = None
        self.schedule: Schedule | None = None
        self.mip_fleet: int | None = None
        self.message = ""
        self.warm_flights: list[Flight] = [] if warm is None else flights_of(warm)

    def left(self, deadline: float | None = None) -> float:
        return (self.deadline if deadline is None else deadline) - time.perf_counter()

    def go(self) -> SortieOutcome:
        if self.inst.mode != "horizon":
            return self.outcome("the sortie formulation supports horizon mode only")
        try:
            self.generate()
            if self.left() > 0 and self.form.mip:
                self.integer()
            else:
                self.message = self.message or "time limit"
        except KeyboardInterrupt:
            return self.outcome(f"interrupted after {self.iterations} iterations", interrupted=True)
        return self.outcome(self.message)

    def generate(self) -> None:
        inst, form, progress = self.inst, self.form, self.progress
        self.master = master = Master(inst, form.threads, form.simplex_strategy)
        if self.warm_flights:
            master.add(self.warm_flights)
        else:
            master.add_artificial(float(inst.subareas * (inst.horizon - 1) + 1))
        pricer = Pricer(inst)
        progress.say(f"sortie: master with {master.rows} rows, {len(master.flights)} seed sorties")
        alpha = form.smoothing
        center: tuple[np.ndarray, np.ndarray] | None = None  # the duals of the best Lagrangian bound so far
        center_value = -math.inf
        if form.uniform_center:
            try:
                center, center_value = self.uniform_center(pricer)
            except OutOfTimeInPricing:
                self.message = "time limit during pricing"
                return
        while True:
            if self.left(self.cg_deadline) <= 0:
                self.message = "time limit during column generation"
                return
            t = time.perf_counter()
            lp = master.solve_lp(self.left(self.cg_deadline), central=form.central)
            self.master_s += time.perf_counter() - t
            if lp is None:
                status = master.h.modelStatusToString(master.h.getModelStatus())
                self.message = f"the master LP did not finish ({status})"
                return
            value, pi, w = lp
            self.iterations += 1
            # Wentges smoothing: price at a convex combination of the best-bound duals and the
            # master's; when that finds nothing that prices out at the master's duals (a mispricing),
            # move towards the master's duals until, at weight 0, pricing is exact for them.
            step = 0
            while True:
                a_k = 0.0 if center is None else max(0.0, 1.0 - (step + 1) * (1.0 - alpha))
                if a_k > 0 and center is not None:
                    p_sep, w_sep = a_k * center[0] + (1 - a_k) * pi, a_k * center[1] + (1 - a_k) * w
                else:
                    p_sep, w_sep = pi, w
                t = time.perf_counter()
                try:
                    pr = pricer.run(p_sep, w_sep, form.columns_per_iteration, self.cg_deadline, form.per_key)
                except OutOfTimeInPricing:
                    self.pricing_s += time.perf_counter() - t
                    self.message = "time limit during pricing"
                    return
                self.pricing_s += time.perf_counter() - t
                self.labels = pr.labels
                bound_here = self.note_bound(p_sep, w_sep, pr.min_rc)
                if bound_here > center_value:
                    center, center_value = (p_sep, w_sep), bound_here
                good = [f for f in pr.flights if reduced_cost(inst, f, pi, w) < -RC_TOL]
                added = master.add(good)
                if added or a_k == 0.0:
                    break
                step += 1
            if a_k == 0.0 and (pr.min_rc >= -RC_TOL or added == 0):
                if form.central:  # the value at a vertex, by the simplex method from the interior point
                    final = master.solve_lp(self.left(self.cg_deadline))
                    if final is None:
                        self.message = "pricing closed, but the final simplex solve did not finish"
                        return
                    value = final[0]
                if master.artificial_in_use():
                    self.message = "pricing closed with artificial columns in use: the instance may be infeasible"
                else:
                    self.closed = True
                    self.lp_value = value
                    self.message = "pricing closed: the LP is optimal over all sorties"
                progress.say(f"sortie: LP {value:.6f} closed after {self.iterations} iterations")
                return
            if form.farley_every and self.iterations % form.farley_every == 0:
                self.farley(pricer, p_sep, w_sep, pr, pi, w)
            progress.maybe(
                f"sortie: iteration {self.iterations}: LP {value:.4f}, least reduced cost {pr.min_rc:.3g}, "
                f"bound {self.lagr if self.lagr is not None else float('nan'):.4f} (centre {center_value:.4f}), "
                f"{len(master.flights)} columns, "
                f"{pr.labels} labels",
                every_s=2.0,
            )

    def uniform_center(self, pricer: Pricer) -> tuple[tuple[np.ndarray, np.ndarray] | None, float]:
        """The duals of the capacity argument of docs/bounds.md: every slot's busy UAV priced
        1 / (T+1), every cover C... priced so that a full sortie breaks even; and their bound."""
        inst = self.inst
        cap = sortie_cover_cap(inst)
        if cap < 1:
            return None, -math.inf
        horizon = inst.horizon
        w = np.full(horizon + 1, 1.0 / (horizon + 1))
        pi = np.zeros((inst.subareas + 1, horizon + 1))
        pi[1:, 1:horizon] = (cap + inst.charge_slots + 2) / (cap * (horizon + 1))
        t = time.perf_counter()
        pr = pricer.run(pi, w, 1, self.cg_deadline)
        self.pricing_s += time.perf_counter() - t
        ratios = [rc / len(f.covers) for f, rc in zip(pr.flights, pr.rcs) if f.covers]
        theta = min(ratios) if ratios else 0.0
        value = self.note_bound(pi, w, pr.min_rc)
        if theta < 0:
            pi[1:, 1:horizon] += theta  # the least cover price at which no sortie prices out, if the best is exact
            value = max(value, self.dinkelbach(pricer, pi, w))
        return (pi, w), value

    def dinkelbach(self, pricer: Pricer, pi: np.ndarray, w: np.ndarray) -> float:
        t = time.perf_counter()
        pr = pricer.run(pi, w, 1, self.cg_deadline)
        self.pricing_s += time.perf_counter() - t
        return self.note_bound(pi, w, pr.min_rc)

    def note_bound(self, pi: np.ndarray, w: np.ndarray, rho: float) -> float:
        """Record the Lagrangian bound for these duals and a valid rho; returns it."""
        if not math.isfinite(rho):
            return -math.inf
        value = lagrangian_bound(self.inst, pi, w, rho, float(self.fleet_bound), self.upper)
        if math.isfinite(value) and (self.lagr is None or value > self.lagr):
            self.lagr = value
        return value

    def farley(
        self, pricer: Pricer, pi: np.ndarray, w: np.ndarray, pr: Pricing, pi_out: np.ndarray, w_out: np.ndarray
    ) -> None:
        """One Dinkelbach step for min rc_s / |covers(s)|: price at theta = the best ratio found.

        g(theta) = min_s rc_s - theta |covers(s)| (pricing with every cover dual
        raised by theta); then rho = theta + min(g, 0) <= rc_s / |covers(s)| for every
        covering sortie."""
        ratios = [rc / len(f.covers) for f, rc in zip(pr.flights, pr.rcs) if f.covers]
        if not ratios:
            return
        theta = min(ratios)
        shifted = pi.copy()
        shifted[1:, 1 : self.inst.horizon] += theta
        t = time.perf_counter()
        try:
            g = pricer.run(shifted, w, self.form.columns_per_iteration, self.cg_deadline)
        except OutOfTimeInPricing:
            self.pricing_s += time.perf_counter() - t
            return
        self.pricing_s += time.perf_counter() - t
        self.note_bound(pi, w, theta + min(g.min_rc, 0.0))
        assert self.master is not None
        self.master.add([f for f in g.flights if reduced_cost(self.inst, f, pi_out, w_out) < -RC_TOL])

    def integer(self) -> None:
        """The restricted master as a MIP (columns integral), started from the warm schedule."""
        master = self.master
        if master is None or not master.flights:
            return
        h = master.h
        cols = master.columns
        h.changeColsIntegrality(cols, np.arange(cols, dtype=np.int32), np.ones(cols, dtype=np.uint8))
        if master.artificial:
            art = np.array(master.artificial, dtype=np.int32)
            h.changeColsBounds(len(art), art, np.zeros(len(art)), np.zeros(len(art)))
        low = max(self.fleet_bound, self.bound() or 0)
        h.changeColBounds(0, float(low), math.inf)
        if self.warm is not None and self.warm_flights:
            x = np.zeros(cols)
            index = {(f.depart, f.actions): k + 1 + len(master.artificial) for k, f in enumerate(master.flights)}
            for f in self.warm_flights:
                x[index[(f.depart, f.actions)]] += 1
            x[0] = max(float(self.warm.fleet), float(low))
            set_start(h, x)
        t = time.perf_counter()
        with self.progress.phase("sortie MIP", f"restricted master over {len(master.flights)} sorties"):
            # solve_mip sets HiGHS's time_limit, which counts the master's earlier runs too.
            mip = solve_mip(h, h.getRunTime() + max(1e-3, self.left()), None, self.progress)
        self.mip_s += time.perf_counter() - t
        if mip.x is None:
            self.message += f"; the restricted master MIP found no solution ({mip.highs_status})"
            return
        x = np.rint(mip.x)
        chosen: list[Flight] = []
        offset = 1 + len(master.artificial)
        for k, f in enumerate(master.flights):
            chosen.extend([f] * int(x[offset + k]))
        self.schedule = decode(self.inst, chosen)
        self.mip_fleet = round(mip.objective) if mip.objective is not None else None
        self.message += f"; restricted master MIP: {self.schedule.fleet} UAVs ({mip.highs_status})"

    def bound(self) -> int | None:
        cands = [ceil_bound(v) for v in (self.lp_value, self.lagr) if v is not None]
        got = [c for c in cands if c is not None]
        best = max(got) if got else None
        return best if best is not None and best >= 1 else None  # a bound below one UAV says nothing

    def outcome(self, message: str, interrupted: bool = False) -> SortieOutcome:
        return SortieOutcome(
            schedule=self.schedule,
            lp_value=self.lp_value,
            lagrangian_bound=self.lagr,
            bound=self.bound(),
            columns=0 if self.master is None else len(self.master.flights),
            iterations=self.iterations,
            pricing_s=round(self.pricing_s, 4),
            master_s=round(self.master_s, 4),
            mip_s=round(self.mip_s, 4),
            closed=self.closed,
            message=message,
            interrupted=interrupted,
            labels=self.labels,
            mip_fleet=self.mip_fleet,
        )


__all__ = ["Flight", "Master", "Pricer", "Pricing", "Sortie", "SortieOutcome", "decode", "flights_of"]
