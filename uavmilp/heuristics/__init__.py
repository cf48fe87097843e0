"""The heuristic side: SM and CLE (the paper's), ``spares`` and ``cycles-opt``.

``HEURISTICS`` is the registry. A new heuristic is one module implementing
:class:`~uavmilp.heuristics.base.Heuristic` plus one entry below; the CLI,
sweeps and the MILP warm-start policy read the registry.
"""

from __future__ import annotations

from .base import Heuristic, HeuristicFailed, HeuristicRun
from .cycles import CLE, SM
from .cycles_opt import CyclesOpt
from .spares import Spares

HEURISTICS: dict[str, Heuristic] = {h.name: h for h in (SM(), CLE(), Spares(), CyclesOpt())}

__all__ = ["HEURISTICS", "Heuristic", "HeuristicFailed", "HeuristicRun"]
