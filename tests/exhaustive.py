"""An independent exhaustive search for the optimal fleet (horizon mode).

It knows nothing of the MILP: it enumerates joint actions slot by slot over
the per-UAV states of the slot rules (docs/formats.md) (location, battery, charge slots owed), with
identical UAVs kept as a sorted tuple, and remembers dead states. Use it only
on tiny instances (N <= 3, T <= 10, a handful of UAVs).
"""

from __future__ import annotations

import itertools
from functools import cache

from uavmilp.instance import SlottedInstance

State = tuple[int, float, int]  # location, battery, charge slots owed


def _options(inst: SlottedInstance, s: State, t: int) -> list[tuple[State, int]]:
    """(next state, covered subarea or 0) for every legal action of one UAV."""
    loc, bat, owed = s
    n, e_full, tc = inst.subareas, inst.battery, inst.charge_slots
    tol = 1e-9 * e_full
    out: list[tuple[State, int]] = []

    def arrive(j: int, b: float) -> State:
        if j != 0:
            return (j, b, 0)
        return (0, e_full, 0) if tc == 0 else (0, b, tc)

    if owed > 0:
        left = owed - 1
        return [((0, e_full if left == 0 else bat, left), 0)]
    if loc == 0:
        out.append(((0, bat, 0), 0))  # idle
    elif 1 <= t <= inst.horizon - 1 and bat - inst.cover[loc] >= -tol:
        out.append(((loc, bat - float(inst.cover[loc]), 0), loc))
    for j in range(n + 1):
        if j != loc and bat - inst.move[loc, j] >= -tol:
            out.append((arrive(j, bat - float(inst.move[loc, j])), 0))
    return out


def feasible(inst: SlottedInstance, uavs: int) -> bool:
    """Is there a valid schedule with at most ``uavs`` UAVs?"""
    n, t_end = inst.subareas, inst.horizon

    @cache
    def go(t: int, states: tuple[State, ...]) -> bool:
        if t == t_end + 1:
            return all(s[0] == 0 for s in states)
        need = 1 <= t <= t_end - 1
        opts = [_options(inst, s, t) for s in states]
        seen: set[tuple[State, ...]] = set()
        for combo in itertools.product(*opts):
            covered = [c for _, c in combo if c]
            if need and (len(covered) != n or len(set(covered)) != n):
                continue
            nxt = tuple(sorted(s for s, _ in combo))
            if nxt in seen:
                continue
            seen.add(nxt)
            if go(t + 1, nxt):
                return True
        return False

    start = tuple((0, float(inst.battery), 0) for _ in range(uavs))
    return go(0, start)


def min_fleet(inst: SlottedInstance, limit: int = 6) -> int | None:
    """The optimal fleet by exhaustive search, or None if above ``limit``."""
    for f in range(inst.subareas, limit + 1):
        if feasible(inst, f):
            return f
    return None


def closed_form_single_subarea(inst: SlottedInstance) -> int | None:
    """Optimal fleet of a one-subarea instance (docs/formulation.md, §closed form).

    L = T-1 coverage slots, D = floor((E - e01 - e10) / c) slots per sortie,
    G = Tc + 2 slots away between two sorties of one UAV:
    F = 1 if L <= D, else 1 + ceil(min(G, L - D) / D). None if D < 1.
    """
    assert inst.subareas == 1
    d = inst.direct_cover_slots(1)
    if d < 1:
        return None
    length, gap = inst.horizon - 1, inst.charge_slots + 2
    if length <= d:
        return 1
    return 1 + -(-min(gap, length - d) // d)
