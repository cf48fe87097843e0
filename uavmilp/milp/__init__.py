"""The exact side: MILP formulations solved by HiGHS.

``FORMULATIONS`` is the registry. A new formulation is one module
implementing :class:`~uavmilp.milp.formulation.Formulation` plus one entry
below; ``--formulation`` and sweep configs read the registry.
"""

from __future__ import annotations

from .aggregated import Aggregated
from .formulation import Formulation, OwnSearch
from .paper import Paper
from .params import MilpParams
from .sortie import Sortie

_ALL: tuple[Formulation | OwnSearch, ...] = (Aggregated(), Paper(), Sortie())
FORMULATIONS: dict[str, Formulation | OwnSearch] = {f.name: f for f in _ALL}

__all__ = ["FORMULATIONS", "Formulation", "MilpParams", "OwnSearch"]
