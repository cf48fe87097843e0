"""Rows every periodic schedule satisfies up to a rotation (docs/formulation.md, "Periodic rows").

Periodic mode's cover rows wrap round the cycle, and a cyclic cover by stays is not an interval
matrix: the LP covers a cycle of P slots with P / D_j stays of D_j slots, a fraction, where an
integer schedule needs a whole number of them. And every rotation of a periodic schedule in time
is one too, so the LP can spread each subarea's reliefs evenly over the cycle, and branching on one
slot's flow finds the same fraction one slot on. Three kinds of rows, all sums of moves, so their
duals are arc costs and the pricing stays exact (:mod:`.branch`):

* **cycle cuts**, valid for every schedule: a stay at subarea j (a run of covers of j) begins with
  a move into j, from the station or another subarea, and lasts at most D_j slots, the most a
  battery holds after the cheapest way there and before the cheapest way home. The stays cover all
  P slots of the cycle, so there are at least ceil(P / D_j) moves into j per cycle. A row is kept
  only where D_j does not divide P (elsewhere the LP meets it).
* **the rotation row**, valid for one rotation of every schedule: a subarea j* is covered, so some
  move into it happens, in some slot s; the schedule rotated by -s has one in slot 0. So "a move
  into j* in slot 0" loses no fleet, and it takes the rotations away from the search.
* **the shortest stay first**, valid for one rotation of every schedule too, and taking away most
  of the rotations the rotation row leaves: the stays at j* partition the cycle, at least
  k = ceil(P / D_j*) of them, so the shortest lasts at most m = floor(P / k) slots. Rotating the
  schedule so that this stay begins after the move in slot 0 puts the next move into j* in one of
  slots 1..m. The row "a move into j* in slots 1..m" is kept where m < D_j* (where D_j* does not
  divide P) and m < P (where at least two stays are needed); elsewhere every schedule meets it in
  every rotation.

Each is a :class:`~.branch.BranchRow` at the root of the search, so every node keeps them.

Where the move energies are symmetric, a schedule reversed in time is one too, with the same fleet.
The root then splits by the shortest gap between moves into j* (:func:`mirror_split`, in place of
the shortest-stay row), and each child keeps one of every schedule and its reversal with a
**mirror row** (:func:`mirror_row`; docs/formulation.md, "Time reversal (0.14)").
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ...energy import slots_upper
from ...instance import SlottedInstance
from .branch import Arc, BranchRow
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


def moves_into(instance: SlottedInstance, j: int, slots: Iterable[int]) -> frozenset[tuple[int, int, int]]:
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


def shortest_stay_slots(instance: SlottedInstance, j: int) -> int | None:
    """m = floor(P / ceil(P / D_j)): the most slots the shortest stay at j lasts in any periodic
    schedule; None where that is no less than D_j (D_j divides P), where it is P (D_j >= P: one stay
    may cover the whole cycle, and the next move into j is in slot 0 again), or where j's cover costs
    no energy."""
    d, p = int(stay_slots(instance)[j]), instance.horizon
    if d < 1:
        return None
    m = p // -(-p // d)
    return m if m < min(d, p) else None


def shortest_stay_row(instance: SlottedInstance) -> BranchRow | None:
    """A move into j* in slots 1..m (:func:`shortest_stay_slots`), or None: with the rotation row,
    the stay that begins after slot 0 is a shortest one."""
    star = rotation_subarea(instance)
    m = None if star is None else shortest_stay_slots(instance, star)
    if star is None or m is None:
        return None
    return BranchRow("stay", moves_into(instance, star, range(1, m + 1)), ">=", 1)


def mirrored(arc: Arc, s: int, period: int) -> Arc:
    """The action ``arc`` of a schedule, in that schedule reversed in time about the stay in slots
    1..s: slot t becomes slot s + 1 - t (mod P) and a move from a to b one from b to a."""
    t, a, b = arc
    return (s + 1 - t) % period, b, a


def is_mirror_symmetric(instance: SlottedInstance) -> bool:
    """Periodic mode with a symmetric move-energy matrix: a schedule reversed in time is one too,
    with the same fleet (docs/formulation.md, "Time reversal (0.14)")."""
    move = np.asarray(instance.move_energy, dtype=float)
    return instance.mode == "periodic" and bool(np.array_equal(move, move.T))


def mirror_row(instance: SlottedInstance, s: int) -> BranchRow:
    """With the stay at j* in slots 1..s: the departures and the flights home in the half cycle
    after slot s, the u-th slot after it weighing h + 1 - u (h = P // 2 - 1), less the same
    actions reversed (:func:`mirrored`), is at least 0.

    Reversing a schedule about that stay keeps every row of the root's child that fixes it
    (:func:`mirror_split`) and negates this sum, so one of the two schedules meets the row: the one
    whose sorties begin and end sooner after the stay than before it. It is an ordering between a
    schedule and its reversal, not a property of either; the weights only decide which of the two
    is kept (docs/formulation.md, "Time reversal (0.14)")."""
    p, n = instance.horizon, instance.subareas
    h = p // 2 - 1
    terms: dict[Arc, int] = {}
    for u in range(1, h + 1):
        t = (s + u) % p
        for j in range(1, n + 1):
            for arc in ((t, 0, j), (t, j, 0)):
                for a, c in ((arc, h + 1 - u), (mirrored(arc, s, p), u - h - 1)):
                    terms[a] = terms.get(a, 0) + c
    return BranchRow("mirror", frozenset(), ">=", 0, frozenset((a, c) for a, c in terms.items() if c))


def gap_rows(instance: SlottedInstance, s: int) -> tuple[BranchRow, ...]:
    """Child s >= 1 of :func:`mirror_split`: no move into j* in slots 1..s-1 and one in slot s,
    every s slots in a row (from each slot on) hold at most one move into j*, and the cycle at most
    floor(P / s). Child 0: two moves into j* or more in slot 0."""
    star = rotation_subarea(instance)
    assert star is not None
    p = instance.horizon
    if s == 0:
        return (BranchRow("gap", moves_into(instance, star, range(1)), ">=", 2),)
    rows = [BranchRow("gap", moves_into(instance, star, range(s, s + 1)), ">=", 1)]
    if s > 1:
        rows.append(BranchRow("gap", moves_into(instance, star, range(1, s)), "<=", 0))
    windows = {moves_into(instance, star, [(t + k) % p for k in range(s)]) for t in range(p)}
    rows += [BranchRow("gap", q, "<=", 1) for q in sorted(windows, key=lambda q: min(q))]
    if s > 1:
        rows.append(BranchRow("gap", moves_into(instance, star, range(p)), "<=", p // s))
    return tuple(rows)


def mirror_split(instance: SlottedInstance) -> tuple[tuple[tuple[BranchRow, ...], int], ...]:
    """The root's children in periodic mode where schedules reversed in time are schedules
    (:func:`is_mirror_symmetric`) and the shortest-stay row would be kept (it is left out of the
    root's rows then, :func:`periodic_rows`, and these rows take its place).

    Rotate a schedule so that a move into j* is in slot 0 and the next one as soon after it as
    anywhere in the cycle, g slots later (g = 0 where two moves into j* share a slot). Then g <= m
    (:func:`shortest_stay_slots`), and the schedule lies in child g (:func:`gap_rows`). Child s is
    the same set of schedules reversed about slots 1..s (:func:`mirrored`), so it takes
    :func:`mirror_row` too. The children come with the depths a chain of two-way branchings would
    give them (1, 2, ..., m, m), so the shares of the tree sum to 1. None where the instance has
    no shortest-stay row or is not :func:`is_mirror_symmetric`."""
    at = _split_at(instance)
    if at is None:
        return ()
    m = at[1]
    return tuple(((*gap_rows(instance, s), mirror_row(instance, s)), min(s + 1, m)) for s in range(m + 1))


def _split_at(instance: SlottedInstance) -> tuple[int, int] | None:
    """(j*, m) where the root splits (:func:`mirror_split`), else None."""
    star = rotation_subarea(instance)
    m = None if star is None else shortest_stay_slots(instance, star)
    if star is None or m is None or not is_mirror_symmetric(instance):
        return None
    return star, m


def periodic_rows(
    instance: SlottedInstance,
    cuts: bool = True,
    rotation: bool = True,
    shortest_stay: bool = True,
    mirror: bool = True,
) -> tuple[BranchRow, ...]:
    """The root rows of the periodic search (none in horizon mode); ``shortest_stay`` only with
    ``rotation``, since both rows pick the same rotation. With ``mirror`` and a
    :func:`mirror_split`, the shortest-stay row is left to the split's children, and the root
    keeps "two moves into j* in slots 0..m", which every child's schedules meet."""
    if instance.mode != "periodic":
        return ()
    rows = list(cycle_cuts(instance) if cuts else ())
    if not rotation:
        return tuple(rows)
    stay = shortest_stay_row(instance) if shortest_stay else None
    at = _split_at(instance) if mirror else None
    if stay is not None and at is not None:
        # Every child's schedules have two moves into j* in slots 0..m (in slot 0 and in slot g <= m,
        # or two in slot 0): a row for the root LP that they all meet.
        star, m = at
        stay = BranchRow("stay", moves_into(instance, star, range(m + 1)), ">=", 2)
    return (*rows, *(row for row in (rotation_row(instance), stay) if row is not None))


def periodic_root(
    instance: SlottedInstance,
    cuts: bool = True,
    rotation: bool = True,
    shortest_stay: bool = True,
    mirror: bool = True,
) -> tuple[tuple[BranchRow, ...], tuple[tuple[tuple[BranchRow, ...], int], ...]]:
    """The periodic search's root: its rows (:func:`periodic_rows`) and its children
    (:func:`mirror_split`, or none). The split comes exactly where the rows leave the shortest-stay
    row to it, so the two are decided here together."""
    rows = periodic_rows(instance, cuts, rotation, shortest_stay, mirror)
    return rows, mirror_split(instance) if rotation and shortest_stay and mirror else ()


__all__ = [
    "cycle_cuts",
    "gap_rows",
    "is_mirror_symmetric",
    "mirror_row",
    "mirror_split",
    "mirrored",
    "moves_into",
    "periodic_root",
    "periodic_rows",
    "rotation_row",
    "rotation_subarea",
    "shortest_stay_row",
    "shortest_stay_slots",
    "stay_slots",
]
