"""Pricing: resource-constrained shortest paths over (location, slot), exact, by labelling with dominance."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...bounds import sortie_cover_cap
from ...energy import slots_upper, tolerance
from ...instance import SlottedInstance
from ...schedule import COVER, MOVE
from .flight import Action, Flight, cheapest_moves, period_of

RC_TOL = 1e-9  # a column prices out below -RC_TOL (reduced costs are O(1): the objective is a UAV count)
_PRUNE_SLACK = 1e-9  # relative: a label is dropped only when even the cheapest way home misses by this much more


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


@dataclass(frozen=True)
class Chain:
    """The best timeline of one UAV over the horizon (:meth:`Pricer.chain`).

    ``value`` is min over chains of sorties of −Σ π over their covers (≤ 0:
    the empty chain); ``flights`` one chain attaining it; ``labels`` the labels
    kept; ``ready[t]`` (t = 0..T+1) the least cost of a chain whose UAV is
    ready to depart in slot t (nonincreasing, ``ready[T+1] = value``).
    """

    value: float
    flights: tuple[Flight, ...]
    labels: int
    seconds: float
    ready: np.ndarray


class OutOfTimeInPricing(Exception):
    """The deadline passed while pricing (the run has no valid answer for this iteration)."""


def sortie_length_bound(instance: SlottedInstance) -> int:
    """The most slots (move out to move home) a sortie needs in periodic mode (docs/formulation.md).

    Every action between the move out and the move home is a cover or a move between subareas. When
    both cost energy, the battery bounds their number. A move between subareas may cost 0, and then a
    UAV can wander as long as it likes; but a run of N P or more such moves visits one subarea twice
    a whole number of periods apart, and cutting the moves in between leaves a sortie with the same
    covers, mod P, busy in fewer slots, at least as much battery at every step: the longer one is
    dominated in the master and in every bound, and need not be priced. With at most C covers (the
    cover cap), an undominated sortie has at most C + (C + 1)(N P - 1) actions between.
    """
    n, e = instance.subareas, float(instance.battery)
    mv = np.asarray(instance.move, dtype=float)
    cap = sortie_cover_cap(instance)
    if cap < 1:
        return 2
    between = mv[1:, 1:][~np.eye(n, dtype=bool)]  # moves between subareas (none when N = 1)
    cheapest = min([float(np.min(instance.cover[1:]))] + ([float(between.min())] if between.size else []))
    if cheapest > 0:
        budget = e - float(mv[0, 1:].min()) - float(mv[1:, 0].min())
        return 2 + max(0, slots_upper(budget, cheapest, e))
    return 2 + cap + (cap + 1) * (n * instance.horizon - 1)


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
        self.inst = instance
        self.n, self.horizon, self.tc = instance.subareas, instance.horizon, instance.charge_slots
        self.period = period_of(instance)
        self.full = float(instance.battery)
        self.eps = tolerance(instance.battery)
        self.cover = np.asarray(instance.cover, dtype=float)
        self.move = np.asarray(instance.move, dtype=float)
        self.home = cheapest_moves(instance)[:, 0]  # least energy home from each location (a lower bound)
        self.floor = -self.eps
        self.prune = -self.eps - _PRUNE_SLACK * self.full
        # Energy of each (label location, destination 1..N) step: a move, the diagonal a cover.
        step = self.move[:, 1:].copy()
        for j in range(1, self.n + 1):
            step[j, j - 1] = self.cover[j]
        self.step = step
        self.depart_b = self.full - self.move[0, 1:]
        # The last slot a sortie can fly home in: T, or in periodic mode (departures in 0..P-1, time
        # unrolled) P - 1 + the longest sortie that needs pricing minus one.
        self.max_length = None if self.period is None else sortie_length_bound(instance)
        self.last = self.horizon if self.max_length is None else self.horizon + self.max_length - 2
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray | None, tuple[list[np.ndarray], ...]] | None = None

    def chain(self, cover_dual: np.ndarray, deadline: float = math.inf) -> Chain:
        """The best whole-horizon timeline of one UAV: min over chains of sorties of −Σ π covered.

        A chain is a sequence of sorties, each departing once the previous one's
        UAV is ready again (slot ``arrive + Tc + 1`` or later); the empty chain
        costs 0. One labelling pass over time: a departure in slot t starts at
        the best cost of a chain ready by slot t, and an arrival in slot a
        offers its cost to the chains ready from slot a + Tc + 1. Dominance is
        the same as in :meth:`run` (the start cost is part of the label's cost),
        so the value is exact.
        """
        if self.period is not None:
            raise ValueError("the timeline pricing is for horizon mode")
        t0 = time.perf_counter()
        ready = np.zeros(self.horizon + 2)  # ready[t]: best cost of a chain whose UAV can depart in slot t
        came = [(-1, -1, -1)] * (self.horizon + 2)  # how ready[t] was reached: (arrival slot, label, from slot)
        stores, labels = self._label(cover_dual, np.zeros(self.horizon + 1), deadline, ready, came)
        flights: list[Flight] = []
        t = self.horizon + 1
        while t >= 0:
            t_end, i, prev = came[t]
            if t_end < 0:
                t = prev  # idle from slot prev (or the empty chain when prev < 0)
                continue
            f = self._path(stores[0], stores[1], t_end, i)
            flights.append(f)
            t = f.depart
        flights.reverse()
        return Chain(float(ready[self.horizon + 1]), tuple(flights), labels, time.perf_counter() - t0, ready)

    def run(
        self,
        cover_dual: np.ndarray,
        busy_w: np.ndarray,
        limit: int,
        deadline: float = math.inf,
        per_key: int = 1,
        arc_cost: np.ndarray | None = None,
    ) -> Pricing:
        """Price every sortie.

        Parameters
        ----------
        cover_dual
            (N+1, T+1): the dual of "subarea j is covered in slot t" (0 where there is no row);
            periodic mode (N+1, P), looked up mod P.
        busy_w
            (T+1,): the price of one busy UAV in slot t (minus the busy row's dual, >= 0);
            periodic mode (P,), looked up mod P.
        limit
            Return at most this many negative reduced cost sorties, the most negative first,
            at most ``per_key`` of them per arrival slot and last subarea.
        deadline
            ``time.perf_counter()`` past which :class:`OutOfTimeInPricing` is raised.
        arc_cost
            (T+1, N+1, N+1) or None: an extra cost for the action from ``src`` to ``dst`` in slot t
            (``[t, 0, j]`` the departure to j, ``[t, j, 0]`` the flight home from j, ``[t, j, j]``
            a cover of j, else a move): the duals of branching rows (:mod:`.branch`). It depends on
            the slot, the location and the action only, so dominance stays exact. Periodic mode
            (P, N+1, N+1), looked up mod P (a sortie pays it at every pass).
        """
        t0 = time.perf_counter()
        ends: list[list[np.ndarray]] = [[], [], [], []]
        stores, labels = self._label(cover_dual, busy_w, deadline, None, None, ends, arc_cost)
        self._last = (cover_dual, busy_w, arc_cost, stores)  # arc_bounds at the same duals reuses them
        store_loc, store_par = stores[:2]
        end_t, end_i, end_rc, end_loc = ends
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

    @property
    def _departs(self) -> int:
        """Departure slots 0..departs-1: the horizon's, or the period's."""
        return self.horizon if self.period is None else self.period

    @property
    def _covers(self) -> range:
        """The (unrolled) slots whose covers have rows: 1..T-1, or every slot in periodic mode."""
        return range(1, self.horizon) if self.period is None else range(self.last + 1)

    def _unrolled(
        self, cover_dual: np.ndarray, busy_w: np.ndarray, arc_cost: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
        """The prices on the labelling's time axis, and ``tail[t]``: the busy price of the charge
        slots after a flight home in slot t."""
        last = self.last
        w = np.asarray(busy_w, dtype=float)
        if self.period is not None:
            # Periodic mode: one time axis unrolled from slot 0, departures in 0..P-1, every slot's
            # duals those of its slot mod P; labels at one (location, slot) node still share every
            # continuation, so dominance stays exact.
            ext = np.arange(last + self.tc + 2) % self.period
            w = w[ext]
            cover_dual = np.asarray(cover_dual, dtype=float)[:, ext]
            if arc_cost is not None:  # branching-row duals on the cycle's actions, slot s at s mod P
                arc_cost = np.asarray(arc_cost, dtype=float)[ext]
        csum = np.concatenate([[0.0], np.cumsum(w)])
        # Charging after an arrival in slot t keeps the UAV busy in t+1..min(t+Tc, T) (periodic: t+Tc).
        cap = self.horizon if self.period is None else last + self.tc
        tail = np.array([csum[min(t + self.tc, cap) + 1] - csum[t + 1] for t in range(last + 1)])
        return w, cover_dual, arc_cost, tail

    def _label(
        self,
        cover_dual: np.ndarray,
        busy_w: np.ndarray,
        deadline: float,
        ready: np.ndarray | None,
        came: list[tuple[int, int, int]] | None,
        ends: list[list[np.ndarray]] | None = None,
        arc_cost: np.ndarray | None = None,
    ) -> tuple[tuple[list[np.ndarray], ...], int]:
        """The labelling pass over time: per slot t, the labels at its start (location, parent
        label, battery, cost so far). ``ready`` None: every departure starts at cost w_t and the
        sorties ending in each slot go to ``ends``; else chain mode (:meth:`chain`, w = 0)."""
        n, horizon, last = self.n, self.horizon, self.last
        w, cover_dual, arc_cost, tail = self._unrolled(cover_dual, busy_w, arc_cost)
        departs, covers = self._departs, self._covers
        dests = np.arange(1, n + 1)
        store_b: list[np.ndarray] = []
        store_c: list[np.ndarray] = []
        store_loc: list[np.ndarray] = []
        store_par: list[np.ndarray] = []
        b = np.empty(0)
        c = np.empty(0)
        loc = np.empty(0, dtype=np.int64)
        store_b.append(b)
        store_c.append(c)
        store_loc.append(loc)
        store_par.append(loc)
        labels = 0
        for t in range(last + 1):
            if time.perf_counter() > deadline:
                raise OutOfTimeInPricing
            if ready is not None and came is not None and t > 0 and ready[t - 1] < ready[t]:
                ready[t], came[t] = ready[t - 1], (-1, -1, t - 1)  # idle: ready in t - 1, so in t too
            if len(b):
                ok = (b - self.move[loc, 0]) >= self.floor
                idx = np.nonzero(ok)[0]
                if ready is not None and came is not None:
                    if len(idx):
                        r = min(t + self.tc + 1, horizon + 1)  # the slot the UAV can depart again
                        k = int(idx[np.argmin(c[idx])])
                        if c[k] < ready[r]:
                            ready[r], came[r] = c[k], (t, k, -1)
                elif ends is not None:
                    ends[0].append(np.full(len(idx), t))
                    ends[1].append(idx)
                    home_c = c[idx] + w[t] + tail[t]
                    ends[2].append(home_c if arc_cost is None else home_c + arc_cost[t, loc[idx], 0])
                    ends[3].append(loc[idx])
            if t == last or (t >= departs and not len(b)):
                break
            # Candidates at the start of slot t + 1: departures, then every label's cover or move.
            cand_b: list[np.ndarray] = []
            cand_c: list[np.ndarray] = []
            cand_k: list[np.ndarray] = []
            cand_p: list[np.ndarray] = []
            if t < departs:
                start_c = np.full(n, w[t] if ready is None else ready[t])
                cand_b.append(self.depart_b)
                cand_c.append(start_c if arc_cost is None else start_c + arc_cost[t, 0, 1:])
                cand_k.append(dests)
                cand_p.append(np.full(n, -1, dtype=np.int64))
            if len(b):
                nb = b[:, None] - self.step[loc]
                nc = np.repeat((c + w[t])[:, None], n, axis=1)
                if arc_cost is not None:
                    nc += arc_cost[t][loc, 1:]
                rows = np.arange(len(b))
                if t in covers:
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
            if arc_cost is not None:
                keep &= ac < math.inf  # an action fixed out of the node (BranchMaster.hold)
            ab, ac, ak, ap = ab[keep], ac[keep], ak[keep], ap[keep]
            order = np.lexsort((ac, -ab, ak))
            ab, ac, ak, ap = ab[order], ac[order], ak[order], ap[order]
            # Pareto filter within each destination: keep a label only if it is cheaper than every
            # label with at least its battery (sorted by battery descending, cost ascending).
            good = _cheaper_than_before(ac, ak, n)
            b, c, loc, par = ab[good], ac[good], ak[good], ap[good]
            labels += len(b)
            store_b.append(b)
            store_c.append(c)
            store_loc.append(loc)
            store_par.append(par)
        if ready is not None and came is not None and ready[horizon] < ready[horizon + 1]:
            ready[horizon + 1], came[horizon + 1] = ready[horizon], (-1, -1, horizon)
        return (store_loc, store_par, store_b, store_c), labels

    def arc_bounds(
        self,
        cover_dual: np.ndarray,
        busy_w: np.ndarray,
        arc_cost: np.ndarray | None = None,
        deadline: float = math.inf,
    ) -> np.ndarray:
        """The least reduced cost of a sortie that takes each action, for reduced-cost fixing.

        A labelling pass forward (:meth:`run`'s labels) and one backward (per slot and location,
        the Pareto set of (battery needed, cost to the end)) meet at each action. Same arguments
        as :meth:`run`. Returns an array shaped like ``arc_cost``, (T+1, N+1, N+1) or in periodic
        mode the cycle's (P, N+1, N+1), the least over every unrolled slot of the cycle's; inf
        where no sortie takes the action. Batteries are compared with a tolerance above the
        verifier's, so a value is never above the true least (docs/formulation.md).
        """
        last_run = self._last
        if last_run is not None and all(a is b for a, b in zip(last_run[:3], (cover_dual, busy_w, arc_cost))):
            stores = last_run[3]  # the forward labels of the pricing run that closed the node's LP
        else:
            stores, _ = self._label(cover_dual, busy_w, deadline, None, None, None, arc_cost)
        store_loc, _, store_b, store_c = stores
        n, last = self.n, self.last
        w, pi, cost, tail = self._unrolled(cover_dual, busy_w, arc_cost)
        if cost is None:
            cost = np.zeros((last + self.tc + 2, n + 1, n + 1))
        slack = self.eps + 1e-7 * self.full  # looser than any float rounding: a bound stays a bound
        out = np.full((last + 1, n + 1, n + 1), math.inf)
        locs = np.arange(1, n + 1)
        # One searchsorted per slot over every destination's labels: key = destination * gap + need.
        gap = 4.0 * (self.full + float(np.max(self.step)) + 1.0)
        # The backward labels at the start of slot t + 1, grouped by destination 1..N: needs
        # ascending, costs strictly descending within each.
        need_n, cost_n, dst_n = np.empty(0), np.empty(0), np.empty(0, dtype=np.int64)
        for t in range(last, -1, -1):
            if time.perf_counter() > deadline:
                raise OutOfTimeInPricing
            home = w[t] + tail[t] + cost[t, 1:, 0]  # per location 1..N, flying home in slot t
            base = w[t] + cost[t, 1:, 1:].copy()  # base[i-1, j-1]: slot t's cost of the step i -> j
            base[locs - 1, locs - 1] = base[locs - 1, locs - 1] - pi[1:, t] if t in self._covers else math.inf
            b = store_b[t] if t < len(store_b) else np.empty(0)
            c = store_c[t] if t < len(store_c) else np.empty(0)
            loc = store_loc[t] if t < len(store_loc) else np.empty(0, dtype=np.int64)
            if len(b):
                fly = b - self.move[loc, 0] >= self.floor - slack
                np.minimum.at(out[t, :, 0], loc[fly], c[fly] + home[loc[fly] - 1])
            if t == last or not len(need_n):
                need_n, cost_n, dst_n = self.move[1:, 0], home, locs  # only the flight home from here
                continue
            keys = dst_n * gap + need_n
            if len(b):  # each label's best continuation through each destination j
                room = b[:, None] - self.step[loc]  # (labels, N)
                k = np.searchsorted(keys, locs[None, :] * gap + room + slack, side="right") - 1
                ok = (k >= 0) & (room >= self.floor - slack)
                ok[ok] = dst_n[k[ok]] == np.broadcast_to(locs, k.shape)[ok]
                li, jj = np.nonzero(ok)
                val = c[li] + base[loc[li] - 1, jj] + cost_n[k[li, jj]]
                np.minimum.at(out[t], (loc[li], jj + 1), val)
            if t < self._departs:
                k = np.searchsorted(keys, locs * gap + self.depart_b + slack, side="right") - 1
                ok = (k >= 0) & (dst_n[np.maximum(k, 0)] == locs)
                out[t, 0, locs[ok]] = w[t] + cost[t, 0, locs[ok]] + cost_n[k[ok]]
            # Slot t's backward labels: the flight home, or a step to j and a label of j's.
            need = np.concatenate([self.move[1:, 0], (self.step[:, dst_n - 1][1:] + need_n).ravel()])
            total = np.concatenate([home, (base[:, dst_n - 1] + cost_n).ravel()])
            at = np.concatenate([locs, np.repeat(locs, len(need_n))])
            need_n, cost_n, dst_n = _pareto_by_location(need, total, at, n, self.full + slack)
        if self.period is None:
            return out
        cycle = np.full((self.period, n + 1, n + 1), math.inf)
        np.minimum.at(cycle, np.arange(last + 1) % self.period, out)
        return cycle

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


def _pareto_by_location(
    need: np.ndarray, cost: np.ndarray, loc: np.ndarray, n: int, most: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The backward labels no other at the same location beats on both the battery needed and
    the cost (needing at most ``most``), grouped by location: needs ascending, costs strictly
    descending within a group, so the cheapest label needing at most x is the last with need <= x."""
    keep = (need <= most) & (cost < math.inf)
    need, cost, loc = need[keep], cost[keep], loc[keep]
    order = np.lexsort((cost, need, loc))
    need, cost, loc = need[order], cost[order], loc[order]
    good = _cheaper_than_before(cost, loc, n)
    return need[good], cost[good], loc[good]


def _cheaper_than_before(cost: np.ndarray, group: np.ndarray, n: int) -> np.ndarray:
    """Labels sorted by group (1..n), then best resource first, then cost: the mask of those
    cheaper than every label before them in their group (the Pareto front of each group)."""
    good = np.zeros(len(cost), dtype=bool)
    bounds = np.searchsorted(group, np.arange(1, n + 2))
    for k in range(n):
        lo, hi = bounds[k], bounds[k + 1]
        if lo == hi:
            continue
        seg = cost[lo:hi]
        good[lo] = True
        good[lo + 1 : hi] = seg[1:] < np.minimum.accumulate(seg)[:-1]
    return good


__all__ = ["RC_TOL", "Chain", "OutOfTimeInPricing", "Pricer", "Pricing", "sortie_length_bound"]
