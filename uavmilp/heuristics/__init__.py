"""The heuristic side: SM and CLE (the paper's), ``spares`` and ``cycles-opt``.

``HEURISTICS`` is the registry. A new heuristic is one module implementing
:class:`~uavmilp.heuristics.base.Heuristic` plus one entry below; the CLI,
sweeps, the MILP warm-start policy and the size guard (each heuristic's
``estimate_cells``) read the registry.
"""

from __future__ import annotations

from . import size
from .base import Heuristic, HeuristicFailed, HeuristicRun
from .cycles import CLE, SM
from .cycles_opt import CyclesOpt
from .spares import Spares

HEURISTICS: dict[str, Heuristic] = {h.name: h for h in (SM(), CLE(), Spares(), CyclesOpt())}
size.register(HEURISTICS)  # the size guard reads the registry itself, so an entry added later counts too

__all__ = ["HEURISTICS", "Heuristic", "HeuristicFailed", "HeuristicRun"]
