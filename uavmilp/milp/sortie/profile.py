"""Time-profile duals: cover duals that depend on the slot only, from a one-dimensional LP.

The timeline bound (:func:`~uavmilp.milp.sortie.master.chain_bound`) holds for
any cover duals π; this module picks good ones cheaply. Forget which subarea a
UAV covers and keep only when: a UAV departs in slot t, covers slots t+1..t+k
(k ≤ C, the cover cap of a sortie), flies home in t+k+1 and may depart again
from t+k+Tc+2. The least fleet that covers every slot N times with such
timelines is a small LP (a flow over the ready slots 0..T+1, one arc per
(departure, length)); the duals p_t ≥ 0 of its "slot t is covered N times"
rows price every one-dimensional timeline at most 1. Setting π_jt = p_t and
pricing the real timelines at exact energies (:meth:`Pricer.chain`) then gives
the bound Σ π / (−h(π)): valid whatever the profile, and equal to the profile
LP's value when one UAV can fly the profile's best timelines on some subarea.

It sees what uniform duals miss: slots that every long timeline covers (the
first ones, before any UAV can have come home) are cheap, and the slots a
timeline must leave out to recharge are dear.
"""

from __future__ import annotations

import math

import numpy as np

from ...bounds import sortie_cover_cap
from ...instance import SlottedInstance
from ...progress import Clock
from ...result import Termination
from ..highs import new_highs, run, set_options, termination_of


def time_profile_duals(instance: SlottedInstance, time_limit_s: float | None = None) -> np.ndarray | None:
    """Cover duals (N+1, T+1) with π_jt = p_t from the one-dimensional profile LP, or None.

    None when no sortie can cover a slot or the LP did not finish within ``time_limit_s``.
    """
    n, horizon, tc = instance.subareas, instance.horizon, instance.charge_slots
    cap = sortie_cover_cap(instance)
    if cap < 1 or horizon < 2:
        return None
    tails: list[int] = []
    heads: list[int] = []
    first: list[int] = []
    last: list[int] = []
    for t in range(horizon + 1):
        tails.append(t)
        heads.append(t + 1)  # idle: ready in t, so in t + 1
        first.append(0)
        last.append(-1)
        for k in range(1, cap + 1):
            if t + k > horizon - 1:  # covers in slots 1..T-1, home by slot T
                break
            tails.append(t)
            heads.append(min(t + k + tc + 2, horizon + 1))
            first.append(t + 1)
            last.append(t + k)
    arcs = len(tails)
    nodes = horizon + 2
    slots = horizon - 1
    # Rows: flow balance at the ready slots 1..T (0 is the source, T+1 the sink), then coverage.
    rows_i: list[np.ndarray] = []
    rows_j: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    col = np.arange(arcs)
    tail_a, head_a = np.array(tails), np.array(heads)
    rows_i += [tail_a, head_a]
    rows_j += [col, col]
    vals += [-np.ones(arcs), np.ones(arcs)]
    for a in range(arcs):
        if last[a] >= first[a]:
            span = np.arange(first[a], last[a] + 1)
            rows_i.append(nodes + span - 1)
            rows_j.append(np.full(len(span), a))
            vals.append(np.ones(len(span)))
    ri, rj, rv = np.concatenate(rows_i), np.concatenate(rows_j), np.concatenate(vals)
    order = np.lexsort((ri, rj))  # column-wise for HiGHS
    ri, rj, rv = ri[order], rj[order], rv[order]
    starts = np.searchsorted(rj, np.arange(arcs)).astype(np.int32)
    h = new_highs([("threads", 1)])
    lower = np.concatenate([np.full(nodes, 0.0), np.full(slots, float(n))])
    upper = np.concatenate([np.full(nodes, 0.0), np.full(slots, math.inf)])
    lower[0] = upper[0] = -math.inf  # the source and the sink are free
    upper[0] = math.inf
    lower[horizon + 1], upper[horizon + 1] = -math.inf, math.inf
    h.addRows(nodes + slots, lower, upper, 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0))
    cost = (tail_a == 0).astype(float)  # the fleet: what leaves the source
    h.addCols(arcs, cost, np.zeros(arcs), np.full(arcs, math.inf), len(ri), starts, ri.astype(np.int32), rv)
    if time_limit_s is not None:
        set_options(h, [("time_limit", max(1e-3, float(time_limit_s)))])
    if not run(h, Clock(time_limit_s)) or termination_of(h.getModelStatus()) != Termination.OPTIMAL:
        return None
    y = np.asarray(h.getSolution().row_dual, dtype=float)[nodes:]
    pi = np.zeros((n + 1, horizon + 1))
    pi[1:, 1:horizon] = np.maximum(0.0, y)[None, :]  # a >= row of a minimisation: y >= 0
    return pi


__all__ = ["time_profile_duals"]
