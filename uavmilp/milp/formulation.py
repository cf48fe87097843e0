"""What a formulation is: the :class:`Formulation` protocol and the model it builds.

A formulation turns an instance into a :class:`BuiltModel`: the MILP in
matrix form for HiGHS, a map from a verified schedule to a MIP start, a map
from a solution back to a schedule, and what its bounds are worth. The solve
steps in :mod:`uavmilp.milp.solve` are the same for every formulation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from ..instance import SlottedInstance
from ..progress import Clock, Progress
from ..schedule import Schedule
from .highs import MatrixModel
from .network import Kind
from .params import MilpParams

Verdict = Literal["agrees", "disagrees", "undecided"]
CrossCheck = Callable[[int, Clock], tuple[Verdict, Schedule | None]]
"""Given k and a clock: does the state network agree that no schedule has at most k UAVs?
(the verdict, and a schedule with at most k UAVs when the network found one)"""


class NoCoverArc(Exception):
    """No UAV state can cover subarea j in slot t in this model."""

    def __init__(self, j: int, t: int) -> None:
        super().__init__(f"no UAV can cover subarea {j} in slot {t}")
        self.j, self.t = j, t


class ModelTooLarge(Exception):
    """The model would not fit the memory budget (the message says what it needs)."""


@dataclass(frozen=True)
class BuildSpec:
    """What the solve steps ask of a formulation.

    Attributes
    ----------
    fleet_bound
        A proven lower bound, stated as the cut ``F >= fleet_bound``.
    max_fleet
        An upper bound on the fleet (a verified schedule's, or ``max_uavs``):
        the model need not hold more UAVs. None: no bound.
    kind, resolution
        The energy arithmetic: ``exact``, or ``conservative`` / ``relaxed`` at
        a resolution (aggregated formulation only).
    memory_bytes
        The model may not need more memory than this (estimated).
    symmetry
        Add symmetry breakers where the formulation has any.
    """

    fleet_bound: int
    max_fleet: int | None
    kind: Kind = "exact"
    resolution: float | None = None
    memory_bytes: float = 4e9
    symmetry: bool = True


@dataclass(frozen=True)
class BuiltModel:
    """A model ready for HiGHS.

    Attributes
    ----------
    matrix
        The MILP in matrix form.
    start
        A verified schedule's MIP start, or None if it does not fit the model.
    decode
        A solution vector back to a schedule (which the verifier then checks).
    pyomo_model
        The same model as a Pyomo ``ConcreteModel``, built on demand (export).
    gives_bounds
        Its LP, dual and optimal values are lower bounds for the real instance
        (exact and relaxed models, not conservative ones).
    proves_infeasible
        Its infeasibility proves that the real instance has no schedule within
        ``max_fleet`` (exact models only).
    network_states, network_arcs
        Size facts for the statistics.
    highs_options
        HiGHS options the model needs (tolerances).
    search_cost
        The objective of the feasibility descent (with the fleet fixed): the
        number of moves, which makes the LP far less degenerate than the flat
        fleet objective. None: the model only supports the plain search.
    capped_columns
        Columns no larger than the fleet (arc flows): the descent bounds them
        by the fleet it tries, which HiGHS's propagation needs.
    energy_in_rows
        Batteries are continuous rows, met within HiGHS's feasibility tolerance
        (1e-6 of E, looser than the verifier's 1e-9): a solution may overdraw
        by that much, and is then dropped, never reported.
    relaxation
        A stronger LP relaxation of the same slotted instance (the state
        network), whose LP value bounds the fleet instead of this model's own
        LP; with ``relaxation_name`` for the statistics.
    cross_check
        Proofs of this model ("no schedule has at most k UAVs") are taken only
        when this check, on the state network, agrees (docs/bounds.md); None:
        the model's proofs stand on their own.
    """

    matrix: MatrixModel
    start: Callable[[Schedule], np.ndarray | None]
    decode: Callable[[np.ndarray], Schedule]
    gives_bounds: bool
    proves_infeasible: bool
    pyomo_model: Callable[[], Any] | None = None
    network_states: int | None = None
    network_arcs: int | None = None
    network_s: float | None = None
    highs_options: tuple[tuple[str, float], ...] = ()
    search_cost: np.ndarray | None = None
    capped_columns: np.ndarray | None = None
    energy_in_rows: bool = False
    relaxation: MatrixModel | None = None
    relaxation_name: str | None = None
    cross_check: CrossCheck | None = None


@runtime_checkable
class Formulation(Protocol):
    """A MILP formulation of the problem.

    Attributes
    ----------
    name
        Its name for ``--formulation``.
    summary
        One line for ``--help``.
    energy_grid
        Whether ``build`` takes ``kind="conservative"`` or ``"relaxed"`` with a
        resolution (two-sided discretisation).
    """

    name: str
    summary: str
    energy_grid: bool  # it can round energies to a grid (conservative and relaxed models)

    def unsupported(self, instance: SlottedInstance, params: MilpParams) -> str | None:
        """Why the formulation cannot take this instance or these
        parameters, or None."""
        ...

    def build(self, instance: SlottedInstance, spec: BuildSpec, progress: Progress, clock: Clock) -> BuiltModel:
        """The model in matrix form; raises NoCoverArc, ModelTooLarge or
        OutOfTime (from the clock)."""
        ...


@runtime_checkable
class OwnSearch(Protocol):
    """A formulation that runs its own search instead of handing one model to HiGHS
    (the sortie model's column generation). The solve steps take its bound and its
    schedule (uavmilp.milp.solve._own_search); the solve layer verifies the schedule.

    ``solve`` returns an object with at least: ``schedule`` (or None), ``bound``
    (a proven integer lower bound, or None), ``closed``, ``interrupted``,
    ``columns``, ``iterations``, ``pricing_s``, ``master_s``, ``mip_s`` and
    ``message``.
    """

    name: str
    summary: str
    energy_grid: bool

    def unsupported(self, instance: SlottedInstance, params: MilpParams) -> str | None: ...

    def solve(
        self,
        instance: SlottedInstance,
        *,
        fleet_bound: int,
        warm: Schedule | None,
        time_limit_s: float | None,
        progress: Progress,
        clock: Clock | None = None,
        workers: int = 1,
    ) -> Any: ...
