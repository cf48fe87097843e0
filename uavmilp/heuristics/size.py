"""What the heuristics need in memory, for the size guard (`uavmilp.limits.check_size`).

The readers run the size guard, and every heuristic imports the readers, so
`uavmilp.limits` imports this module inside its functions and this module
imports nothing of the package: the import graph stays acyclic. The registry
(`uavmilp.heuristics.HEURISTICS`) registers itself here when the package is
imported, which Python does before it imports this module.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from ..instance import SlottedInstance
    from .base import Heuristic

_registry: Mapping[str, Heuristic] = {}


def register(registry: Mapping[str, Heuristic]) -> None:
    """Make ``registry`` the heuristics whose sizes the guard takes (read at every call)."""
    global _registry
    _registry = registry


def heaviest(instance: SlottedInstance) -> tuple[str, int]:
    """The registered heuristic with the largest `~Heuristic.estimate_cells` on ``instance``, and that estimate.

    Ties go to the first registered; an empty registry needs 0 cells.
    """
    best = ("", 0)
    for name, heuristic in _registry.items():
        estimate = getattr(heuristic, "estimate_cells", None)
        if estimate is None:  # a heuristic written before estimate_cells: it adds nothing to the guard
            continue
        cells = int(estimate(instance))
        if cells > best[1] or not best[0]:
            best = (name, cells)
    return best


def direct_dwells(instance: SlottedInstance) -> list[int]:
    """Slots a direct sortie 0 -> j -> 0 can cover subarea j, for each j (at least 1).

    An estimate: a sortie that cannot be flown counts as 1 slot.
    """
    spare = instance.battery - instance.move[0, 1:] - instance.move[1:, 0]
    # battery / cover <= MAX_COVER_SLOTS, so these counts are exact and fit int64
    return [max(1, math.floor(float(s) / float(c) + 1e-9)) if s >= 0 else 1 for s, c in zip(spare, instance.cover[1:])]


def relief_rows(instance: SlottedInstance, run_slots: int) -> int:
    """UAV rows that relieve every subarea directly over ``run_slots`` slots.

    A subarea j whose direct sortie covers D_j slots is relieved every D_j
    slots, and its relief UAVs are away for Tc + 2 slots between sorties, so
    it takes about 1 + ceil((Tc + 2) / D_j) rows (SM's count, the largest
    schedule of the heuristics), never more than one row per relief.
    """
    tc = instance.charge_slots
    return sum(1 + min(-(-(tc + 2) // d), -(-run_slots // d)) for d in direct_dwells(instance))


def relief_cells(instance: SlottedInstance, run_slots: int) -> int:
    """Schedule cells of `relief_rows` rows over ``run_slots`` slots."""
    return relief_rows(instance, run_slots) * run_slots


__all__ = ["direct_dwells", "heaviest", "register", "relief_cells", "relief_rows"]
