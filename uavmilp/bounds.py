"""Cheap combinatorial lower bounds on the fleet (no solver).

Derivation (docs/bounds.md):

* Horizon mode, L = T - 1 coverage slots. At slot 1 every subarea needs its own
  UAV, so F >= N. With F = N every UAV covers in every slot 1..T-1 and never
  moves, which needs L <= D_j = floor((E - e_0j - e_j0) / c_j) for every j;
  otherwise F >= N + 1.
* A sortie covers at most C = floor((E - min_out - min_back) / c_min) slots in
  all (cheapest flight out, cheapest flight back, cheapest cover), and between
  two sorties a UAV spends at least G = Tc + 2 slots not covering (home, Tc
  charges, out). One UAV thus covers at most cap(L) = max_s min(s*C, L-(s-1)*G)
  of the L slots, and N*L cover-slots are needed: F >= ceil(N*L / cap(L)).
* Periodic mode: in the long run a UAV covers at most a fraction C / (C + G)
  of the time, so F >= ceil(N * (C + G) / C).
"""

from __future__ import annotations

import math

import numpy as np

from .instance import SlottedInstance


def sortie_cover_cap(instance: SlottedInstance) -> int:
    """C: most covering slots any single sortie can hold."""
    mv = instance.move
    out = float(mv[0, 1:].min())
    back = float(mv[1:, 0].min())
    c_min = float(instance.cover[1:].min())
    spare = instance.battery - out - back
    return max(0, math.floor(spare / c_min + 1e-9)) if spare >= 0 else 0


def uav_cover_capacity(slots: int, per_sortie: int, gap: int) -> int:
    """cap(L): most of L consecutive slots one UAV can cover."""
    if per_sortie <= 0:
        return 0
    best, s = 0, 1
    while True:
        value = min(s * per_sortie, slots - (s - 1) * gap)
        if value <= 0:
            break
        best = max(best, value)
        if s * per_sortie >= slots:
            break
        s += 1
    return best


def combinatorial_bound(instance: SlottedInstance) -> int | None:
    """A proven lower bound on the fleet; None when the instance is infeasible
    by this argument (no sortie can cover a slot)."""
    n, tc = instance.subareas, instance.charge_slots
    c_cap = sortie_cover_cap(instance)
    if c_cap < 1:
        return None
    gap = tc + 2
    if instance.mode == "periodic":
        return max(n + 1, math.ceil(n * (c_cap + gap) / c_cap - 1e-9))
    length = instance.horizon - 1
    bound = n
    direct = np.array([instance.direct_cover_slots(j) for j in range(1, n + 1)])
    if length > int(direct.min()):
        bound = n + 1
    cap = uav_cover_capacity(length, c_cap, gap)
    return max(bound, math.ceil(n * length / cap - 1e-9))
