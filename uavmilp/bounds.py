"""Cheap combinatorial lower bounds on the fleet (no solver).

Every bound here holds for every schedule the verifier accepts, so energy is
compared with the one tolerance ε = 1e-9·E of the energy rule of docs/formats.md, and slot counts
err upwards (:func:`uavmilp.energy.slots_upper`). Derivation (docs/bounds.md):

* A sortie leaves the station with at most E (a charge sets the battery to E,
  and a periodic row never starts with more than its predecessor left), and its
  battery may end at -ε. So it covers at most
  C = slots_upper(E - min_out - min_back, c_min) slots (cheapest flight out,
  cheapest flight back, cheapest cover); between two sorties a UAV spends at
  least G = Tc + 2 slots not covering (home, Tc charges, out).
* Horizon mode, L = T - 1 coverage slots. At slot 1 every subarea needs its own
  UAV, so F >= N. With F = N every UAV covers in every slot 1..T-1 and never
  moves, which needs L <= D_j (the bound-side direct sortie of j,
  ``direct_cover_slots(j, upper=True)``) for every j; otherwise F >= N + 1.
  One UAV covers at most cap(L) = max_s min(s*C, L-(s-1)*G) of the L slots, and
  N*L cover-slots are needed: F >= ceil(N*L / cap(L)).
* Periodic mode. A successor cycle that covers consumes energy, so by the drain
  rule it completes a charge: each of its UAVs spends at least G slots per lap
  not covering, so F >= N + 1, and covers at most a fraction C / (C + G) of the
  lap, so F >= ceil(N * (C + G) / C). Rows the fleet counts but that never cover
  only add to F.
"""

from __future__ import annotations

import math

from .discretize import distances_m
from .energy import REL_TOL, slots_upper
from .instance import SlottedInstance
from .physical import PhysicalInstance


def sortie_cover_cap(instance: SlottedInstance) -> int:
    """C: most covering slots any single sortie can hold within the tolerance
    (an upper bound on it; 0 when no sortie can cover a slot)."""
    mv = instance.move
    out = float(mv[0, 1:].min())
    back = float(mv[1:, 0].min())
    c_min = float(instance.cover[1:].min())
    return max(0, slots_upper(instance.battery - out - back, c_min, instance.battery))


def uav_cover_capacity(slots: float, per_sortie: float, gap: float) -> float:
    """cap(L): most of L consecutive slots (or minutes) one UAV can cover."""
    if per_sortie <= 0:
        return 0
    best: float = 0
    s = 1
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
    """A proven lower bound on the fleet of every schedule the verifier accepts.

    Parameters
    ----------
    instance
        A slotted instance, horizon or periodic mode.

    Returns
    -------
    int or None
        The bound; None when the instance is infeasible by this argument (no
        sortie can cover a single slot, even within the tolerance).
    """
    n, tc = instance.subareas, instance.charge_slots
    c_cap = sortie_cover_cap(instance)
    if c_cap < 1:
        return None
    gap = tc + 2
    if instance.mode == "periodic":
        return max(n + 1, -(-n * (c_cap + gap) // c_cap))  # integer ceil: no float on the edge
    length = instance.horizon - 1
    bound = n
    if any(length > instance.direct_cover_slots(j, upper=True) for j in range(1, n + 1)):
        bound = n + 1
    cap = int(uav_cover_capacity(length, c_cap, gap))  # whole slots in, whole slots out
    return max(bound, -(-n * length // cap))


def continuous_bound(physical: PhysicalInstance) -> int | None:
    """A lower bound for the paper's continuous-time problem on a physical instance.

    The capacity argument of :func:`combinatorial_bound` in minutes, with the
    paper's flight-only travel energy (distance x travel power / speed) and
    cover power: a sortie covers at most C = (E - cheapest flight out -
    cheapest flight back) / cover power minutes, and between two sorties a UAV
    is away at least G = 2 T_hop + T_charge. A slotted schedule of the
    discretized instance is a continuous one, so this bounds its fleet too;
    the difference to the slotted bound is what the slots cost.

    Parameters
    ----------
    physical
        A horizon-mode physical instance.

    Returns
    -------
    int or None
        The bound; None in periodic mode or when no sortie can cover at all.
    """
    if physical.mode != "horizon":
        return None
    dist = distances_m(physical)
    wh_per_m = physical.flight_wh_per_m
    cover_wh_per_min = physical.cover_power_w / 60.0
    e = physical.battery_wh * (1 + REL_TOL)  # a UAV may end a sortie at -eps
    direct = (e - 2 * dist[0, 1:] * wh_per_m) / cover_wh_per_min  # minutes of a direct sortie, per subarea
    c = (e - 2 * float(dist[0, 1:].min()) * wh_per_m) / cover_wh_per_min
    if c <= 0:
        return None
    n, length = physical.subareas, physical.duration_min
    gap = 2 * physical.slot_min + physical.charge_min
    bound = n + 1 if bool((direct < length).any()) else n
    cap = uav_cover_capacity(length, c, gap)
    return max(bound, math.ceil(n * length / cap * (1 - 1e-12)))


__all__ = ["combinatorial_bound", "continuous_bound", "sortie_cover_cap", "uav_cover_capacity"]
