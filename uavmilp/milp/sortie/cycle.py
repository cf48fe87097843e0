"""Rows every periodic schedule satisfies up to a rotation (docs/formulation.md, "Periodic rows").

Periodic mode's cover rows wrap round the cycle, and a cyclic cover by stays is not an interval
matrix: the LP covers a cycle of P slots with P / D_j stays of D_j slots, a fraction, where an
integer schedule needs a whole number of them. And every rotation of a periodic schedule in time
is one too, so the LP can spread each subarea's reliefs evenly over the cycle, and branching on one
slot's flow finds the same fraction one slot on. Two kinds of rows, both sums of moves, so their
duals are arc costs and the pricing stays exact (:mod:`.branch`):

* **cycle cuts**, valid for every schedule: a stay at subarea j (a run of covers of j) begins with
  a move into j, from the station or another subarea, and lasts at most D_j slots, the most a
  battery holds after the cheapest way there and before the cheapest way home. The stays cover all
  P slots of the cycle, so there are at least ceil(P / D_j) moves into j per cycle. A row is kept
  only where D_j does not divide P (elsewhere the LP meets it).
* **the rotation row**, valid for one rotation of every schedule: a subarea j* is covered, so some
  move into it happens, in some slot s; the schedule rotated by -s has one in slot 0. So "a move
  into j* in slot 0" loses no fleet, and it takes the rotations away from the search.

Each is a :class:`~.branch.BranchRow` at the root of the search, so every node keeps them.
"""

from __future__ import annotations

import numpy as np

from ...energy import slots_upper
from ...instance import SlottedInstance
from .branch import BranchRow
from .flight import cheapest_moves


def stay_slots(instance: SlottedInstance) -> np.ndarray:
    """D_j (index j = 1..N, 0 unused): at least as many slots as any stay at j can cover, or 0
    where cover costs no energy (no limit; such a subarea gets no row)."""
    n, e = instance.subareas, float(instance.battery)
    d = cheapest_moves(instance)
    out = np.zeros(n + 1, dtype=np.int64)
    for j in range(1, n + 1):
        c = float(instance.cover[j])
        if c > 0:
            out[j] = max(0, slots_upper(e - d[0, j] - d[j, 0], c, e))
    return out


def moves_into(instance: SlottedInstance, j: int, slots: range) -> frozenset[tuple[int, int, int]]:
    """The cycle's moves into subarea j in ``slots`` (from the station or another subarea)."""
    return frozenset((t, s, j) for t in slots for s in range(instance.subareas + 1) if s != j)


def cycle_cuts(instance: SlottedInstance) -> tuple[BranchRow, ...]:
    """At least ceil(P / D_j) moves into each subarea j per cycle, where D_j does not divide P."""
    p = instance.horizon
    d = stay_slots(instance)
    return tuple(
        BranchRow("cut", moves_into(instance, j, range(p)), ">=", -(-p // int(d[j])))
        for j in range(1, instance.subareas + 1)
        if d[j] >= 1 and p % int(d[j])
    )


def rotation_subarea(instance: SlottedInstance) -> int | None:
    """j* of the rotation row: the subarea with the shortest stays among those with a cycle cut
    (then among those with D_j >= 2, then any), the first such; None when no cover costs energy.

    A subarea with D_j = 1 needs a move in every slot, so its row would hold anyway; on line-8-P24
    such a j* took 559 nodes where the cut subarea with D_j = 5 took 85 (docs/formulation.md)."""
    d = stay_slots(instance)
    p = instance.horizon
    limited = [j for j in range(1, instance.subareas + 1) if d[j] >= 1]
    cut = [j for j in limited if p % int(d[j])]
    pool = cut or [j for j in limited if d[j] >= 2] or limited
    return min(pool, key=lambda j: (int(d[j]), j)) if pool else None


def rotation_row(instance: SlottedInstance) -> BranchRow | None:
    """A move into j* (:func:`rotation_subarea`) in slot 0, or None."""
    star = rotation_subarea(instance)
    return None if star is None else BranchRow("rotation", moves_into(instance, star, range(1)), ">=", 1)


def periodic_rows(instance: SlottedInstance, cuts: bool = True, rotation: bool = True) -> tuple[BranchRow, ...]:
    """The root rows of the periodic search (none in horizon mode)."""
    if instance.mode != "periodic":
        return ()
    rows = cycle_cuts(instance) if cuts else ()
    row = rotation_row(instance) if rotation else None
    return rows if row is None else (*rows, row)


__all__ = ["cycle_cuts", "moves_into", "periodic_rows", "rotation_row", "rotation_subarea", "stay_slots"]
