"""Pricing: resource-constrained shortest paths over (location, slot), exact, by labelling with dominance."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...energy import tolerance
from ...instance import SlottedInstance
from ...schedule import COVER, MOVE
from .flight import Action, Flight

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


__all__ = ["RC_TOL", "OutOfTimeInPricing", "Pricer", "Pricing"]
