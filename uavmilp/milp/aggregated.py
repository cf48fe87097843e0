"""The aggregated, symmetry-free formulation: an integer flow of identical UAVs
over the time-expanded state network (:mod:`uavmilp.milp.network`).

There is no UAV index, so no symmetry between UAVs. Horizon mode: the fleet F
is the flow out of the start node (0, E, 0) at slot 0, and every node in
between conserves flow. Periodic mode: slot P-1 wraps to slot 0, every node
conserves flow, and F is the flow across the cut at slot 0.

The model's matrix is a network incidence matrix plus coverage rows, so it is
built vectorised (:func:`matrix_from_network`) straight into HiGHS. The same
model as a Pyomo ``ConcreteModel`` (:func:`build_aggregated_model`) is kept
for inspection and export; a test checks that both give the same matrix.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..instance import SlottedInstance
from ..progress import Clock, Progress
from ..schedule import COVER, MOVE
from .formulation import BuildSpec, BuiltModel, ModelTooLarge, NoCoverArc
from .highs import MatrixModel
from .network import Network, NetworkTooLarge, build_network, decompose, schedule_flow
from .params import MilpParams

# Peak memory per arc of a whole run (enumeration, arrays, matrix, HiGHS's copies and search), measured on
# the 4x4 grid at T = 48 (110,375 arcs, about 1,460 bytes per arc); see docs/limits.md.
BYTES_PER_ARC = 1500


def _cover_groups(net: Network) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """The required (subarea, slot) pairs, and for every cover arc its pair's
    row index; raises NoCoverArc when a pair has no cover arc at all."""
    inst = net.instance
    required = range(inst.slots) if net.periodic else range(1, inst.horizon)
    pairs = [(j, t) for j in range(1, inst.subareas + 1) for t in required]
    row_of = {p: k for k, p in enumerate(pairs)}
    arcs = np.nonzero(net.arc_kind == COVER)[0]
    rows = np.array([row_of.get((int(net.arc_src[a]), int(net.arc_t[a])), -1) for a in arcs], dtype=np.int64)
    keep = rows >= 0
    seen = np.zeros(len(pairs), dtype=bool)
    seen[rows[keep]] = True
    if not seen.all():
        j, t = pairs[int(np.argmin(seen))]
        raise NoCoverArc(j, t)
    return pairs, arcs[keep], rows[keep]


def _conserving_nodes(net: Network) -> np.ndarray:
    """Nodes with a conservation row: all (periodic), else all but the source
    and the sinks after slot T."""
    keep = np.ones(net.nodes, dtype=bool)
    if not net.periodic:
        has_out = np.zeros(net.nodes, dtype=bool)
        has_out[net.arc_tail] = True
        keep &= has_out
        keep[net.start] = False
    return np.nonzero(keep)[0]


def _fleet_arcs(net: Network) -> np.ndarray:
    """Arcs whose flow is the fleet: out of the start, or across the slot-0 cut."""
    return np.nonzero(net.arc_t == 0 if net.periodic else net.arc_tail == net.start)[0]


def _constraint_matrix(net: Network) -> tuple[sp.csc_array, int, int]:
    """The rows of `matrix_from_network` and where its coverage rows and its cut row start."""
    n_arcs = net.arcs
    nodes = _conserving_nodes(net)
    row_of_node = np.full(net.nodes, -1, dtype=np.int64)
    row_of_node[nodes] = np.arange(len(nodes))
    arc_ids = np.arange(n_arcs)
    into, out = row_of_node[net.arc_head], row_of_node[net.arc_tail]
    fleet_row = len(nodes)
    pairs, cover_arcs, cover_rows = _cover_groups(net)
    first_cover = fleet_row + 1
    cut_row = first_cover + len(pairs)
    fleet = _fleet_arcs(net)
    rows = np.concatenate(
        [
            into[into >= 0],
            out[out >= 0],
            [fleet_row],
            np.full(len(fleet), fleet_row),
            first_cover + cover_rows,
            [cut_row],
        ]
    )
    cols = np.concatenate([arc_ids[into >= 0], arc_ids[out >= 0], [n_arcs], fleet, cover_arcs, [n_arcs]])
    vals = np.concatenate(
        [
            np.ones(int((into >= 0).sum())),
            -np.ones(int((out >= 0).sum())),
            [1.0],
            -np.ones(len(fleet)),
            np.ones(len(cover_arcs)),
            [1.0],
        ]
    )
    a = sp.csc_array((vals, (rows, cols)), shape=(cut_row + 1, n_arcs + 1))
    a.sum_duplicates()  # a self-loop arc (idle in periodic mode) adds +1 and -1 to one row
    a.eliminate_zeros()
    return a, first_cover, cut_row


def matrix_from_network(net: Network, fleet_bound: int, max_fleet: int | None) -> MatrixModel:
    """The aggregated MILP as sparse matrices, columns ``f[0..A-1], F``.

    Rows, in order: flow conservation (in - out = 0), the fleet definition
    (F - fleet arcs = 0), one coverage row per required (subarea, slot)
    (= 1), and the cut F >= ``fleet_bound``.
    """
    n_arcs = net.arcs
    a, first_cover, cut_row = _constraint_matrix(net)
    n_rows = cut_row + 1
    row_lower = np.zeros(n_rows)
    row_upper = np.zeros(n_rows)
    row_lower[first_cover:cut_row] = row_upper[first_cover:cut_row] = 1.0
    row_lower[cut_row], row_upper[cut_row] = float(fleet_bound), math.inf
    ub = math.inf if max_fleet is None else float(max_fleet)
    cost = np.zeros(n_arcs + 1)
    cost[n_arcs] = 1.0
    return MatrixModel(
        cost=cost,
        a=a,
        col_lower=np.zeros(n_arcs + 1),
        col_upper=np.full(n_arcs + 1, ub),
        row_lower=row_lower,
        row_upper=row_upper,
        integral=np.ones(n_arcs + 1, dtype=np.int32),
        fleet_cut_row=cut_row,
    )


def build_aggregated_model(net: Network, fleet_bound: int | None = None, max_fleet: int | None = None) -> Any:
    """The same model as a Pyomo ``ConcreteModel`` (for inspection and export)."""
    import pyomo.environ as pyo

    inst = net.instance
    mdl = pyo.ConcreteModel(name=f"aggregated[{inst.name}]")
    mdl.A = pyo.RangeSet(0, net.arcs - 1)
    mdl.V = pyo.Set(initialize=_conserving_nodes(net).tolist())
    mdl.f = pyo.Var(mdl.A, domain=pyo.NonNegativeIntegers, bounds=(0, max_fleet), doc="UAVs taking each arc")
    mdl.F = pyo.Var(domain=pyo.NonNegativeIntegers, bounds=(0, max_fleet), doc="the fleet")
    mdl.fleet = pyo.Objective(expr=mdl.F, sense=pyo.minimize)

    outs: list[list[int]] = [[] for _ in range(net.nodes)]
    ins: list[list[int]] = [[] for _ in range(net.nodes)]
    for a in range(net.arcs):
        outs[int(net.arc_tail[a])].append(a)
        ins[int(net.arc_head[a])].append(a)

    @mdl.Constraint(mdl.V)
    def flow_is_conserved(mdl: Any, v: int) -> Any:
        """A UAV that reaches a state leaves it by exactly one action (rules 2,
        5, 6 of docs/formats.md are built into which arcs exist)."""
        return sum(mdl.f[a] for a in ins[v]) - sum(mdl.f[a] for a in outs[v]) == 0

    @mdl.Constraint()
    def fleet_is_the_flow_out_of_the_start(mdl: Any) -> Any:
        """The fleet: flow out of the start (horizon) or across the slot-0 cut (periodic)."""
        return mdl.F - sum(mdl.f[a] for a in _fleet_arcs(net).tolist()) == 0

    pairs, cover_arcs, cover_rows = _cover_groups(net)
    covers: dict[tuple[int, int], list[int]] = {}
    for a, r in zip(cover_arcs.tolist(), cover_rows.tolist()):
        covers.setdefault(pairs[r], []).append(a)
    mdl.JT = pyo.Set(dimen=2, initialize=pairs)

    @mdl.Constraint(mdl.JT)
    def one_uav_covers_each_subarea(mdl: Any, j: int, t: int) -> Any:
        """Paper (4): exactly one unit of flow covers j in slot t."""
        return sum(mdl.f[a] for a in covers[j, t]) == 1

    if fleet_bound is not None:
        mdl.fleet_at_least_bound = pyo.Constraint(expr=mdl.F >= fleet_bound, doc="a proven lower bound")
    return mdl


class Aggregated:
    """The symmetry-free flow over the state network (the default)."""

    name = "aggregated"
    summary = "integer flow of identical UAVs over the time-expanded state network (symmetry-free, default)"
    energy_grid = True

    def unsupported(self, instance: SlottedInstance, params: MilpParams) -> str | None:
        return None

    def network(
        self, instance: SlottedInstance, spec: BuildSpec, progress: Progress, clock: Clock, max_arcs: int
    ) -> Network:
        def tick(text: str) -> None:
            progress.maybe(text, every_s=Progress.heartbeat_s)
            clock.check()

        return build_network(instance, spec.kind, spec.resolution, max_arcs=max_arcs, tick=tick)  # type: ignore[arg-type]

    def build(self, instance: SlottedInstance, spec: BuildSpec, progress: Progress, clock: Clock) -> BuiltModel:
        memory_bytes = spec.memory_bytes
        max_arcs = int(memory_bytes // BYTES_PER_ARC)
        t0 = time.perf_counter()
        try:
            net = self.network(instance, spec, progress, clock, max_arcs)
        except NetworkTooLarge as exc:
            need = max(exc.estimated_arcs, max_arcs + 1)
            raise ModelTooLarge(
                f"the {spec.kind} state network needs at least about {need:,} arcs, "
                f"{need * BYTES_PER_ARC / 1e9:.3g} GB at about {BYTES_PER_ARC} bytes per arc: more than the memory "
                f"limit of {memory_bytes / 1e9:.3g} GB (--memory-limit)"
            ) from None
        network_s = time.perf_counter() - t0
        matrix = matrix_from_network(net, spec.fleet_bound, spec.max_fleet)

        def start(schedule: Any) -> np.ndarray | None:
            schedule = schedule.without_unused_rows()
            flow = schedule_flow(net, schedule)
            if flow is None:
                return None
            x = np.append(flow, float(schedule.fleet))
            return x if matrix.is_feasible(x) else None

        def decode(x: np.ndarray) -> Any:
            return decompose(net, x[: net.arcs])

        return BuiltModel(
            matrix=matrix,
            start=start,
            decode=decode,
            pyomo_model=lambda: build_aggregated_model(net, spec.fleet_bound, spec.max_fleet),
            gives_bounds=spec.kind in ("exact", "relaxed"),
            proves_infeasible=spec.kind == "exact",
            network_states=len(net.states),
            network_arcs=net.arcs,
            network_s=round(network_s, 4),
            search_cost=np.append((net.arc_kind == MOVE).astype(float), 0.0),
            capped_columns=np.arange(net.arcs + 1),
        )
