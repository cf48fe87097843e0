"""The aggregated, symmetry-free formulation: an integer flow of identical UAVs
over the time-expanded state network (:mod:`uavmilp.network`).

There is no UAV index, so no symmetry between UAVs. Horizon mode: the fleet F
is the flow out of the start node (0, E, 0) at slot 0, and every node in
between conserves flow. Periodic mode: slot P-1 wraps to slot 0, every node
conserves flow, and F is the flow across the cut at slot 0.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyomo.environ as pyo

from ..network import Network, _Energy
from ..schedule import COVER, Schedule


class NoCoverArc(Exception):
    """No reachable UAV state can cover subarea j in slot t: the instance is infeasible."""

    def __init__(self, j: int, t: int) -> None:
        super().__init__(f"no UAV can cover subarea {j} in slot {t}")
        self.j, self.t = j, t


def build_aggregated_model(
    net: Network, fleet_bound: int | None = None, max_fleet: int | None = None
) -> pyo.ConcreteModel:
    inst = net.instance
    mdl = pyo.ConcreteModel(name=f"aggregated[{inst.name}]")
    n_arcs, n_nodes = len(net.arc_t), len(net.node_t)
    mdl.A = pyo.RangeSet(0, n_arcs - 1)
    mdl.V = pyo.RangeSet(0, n_nodes - 1)
    mdl.f = pyo.Var(mdl.A, domain=pyo.NonNegativeIntegers, bounds=(0, max_fleet))
    mdl.F = pyo.Var(domain=pyo.NonNegativeIntegers, bounds=(0, max_fleet))
    mdl.fleet = pyo.Objective(expr=mdl.F, sense=pyo.minimize)

    outs: list[list[int]] = [[] for _ in range(n_nodes)]
    ins: list[list[int]] = [[] for _ in range(n_nodes)]
    for a in range(n_arcs):
        outs[int(net.arc_tail[a])].append(a)
        ins[int(net.arc_head[a])].append(a)

    def flow_is_conserved(mdl: Any, v: int) -> Any:
        """A UAV that reaches a state leaves it by exactly one action (SPEC §3
        rules 2, 5, 6 are built into which arcs exist)."""
        if not net.periodic and (v == net.start or not outs[v]):
            return pyo.Constraint.Skip  # the source, and the sinks after slot T
        return sum(mdl.f[a] for a in ins[v]) == sum(mdl.f[a] for a in outs[v])

    mdl.flow_is_conserved = pyo.Constraint(mdl.V, rule=flow_is_conserved)

    if net.periodic:
        cut = [a for a in range(n_arcs) if net.arc_t[a] == 0]
        mdl.fleet_is_flow_across_cut = pyo.Constraint(expr=mdl.F == sum(mdl.f[a] for a in cut))
    else:
        mdl.fleet_leaves_the_start = pyo.Constraint(expr=mdl.F == sum(mdl.f[a] for a in outs[net.start]))

    covers: dict[tuple[int, int], list[int]] = {}
    for arc in np.nonzero(net.arc_kind == COVER)[0].tolist():
        covers.setdefault((int(net.arc_src[arc]), int(net.arc_t[arc])), []).append(arc)
    required = range(inst.slots) if net.periodic else range(1, inst.horizon)
    for j in range(1, inst.subareas + 1):
        for t in required:
            if (j, t) not in covers:
                raise NoCoverArc(j, t)
    mdl.JT = pyo.Set(dimen=2, initialize=[(j, t) for j in range(1, inst.subareas + 1) for t in required])

    def one_uav_covers_each_subarea(mdl: Any, j: int, t: int) -> Any:
        """Paper (4): exactly one unit of flow covers j in slot t."""
        return sum(mdl.f[a] for a in covers[j, t]) == 1

    mdl.one_uav_covers_each_subarea = pyo.Constraint(mdl.JT, rule=one_uav_covers_each_subarea)
    if fleet_bound is not None:
        mdl.fleet_at_least_bound = pyo.Constraint(expr=mdl.F >= fleet_bound)
    return mdl


def warm_start_values(net: Network, schedule: Schedule) -> dict[tuple[str, Any], float] | None:
    """Arc flows of a verified schedule, or None if it leaves the network
    (it can, with a coarse ``resolution``)."""
    inst = net.instance
    en = _Energy(inst, net.resolution)
    lookup: dict[tuple[int, int, int, int], int] = {}
    for a in range(len(net.arc_t)):
        lookup[(int(net.arc_tail[a]), int(net.arc_kind[a]), int(net.arc_src[a]), int(net.arc_dst[a]))] = a
    node_at: dict[tuple[int, tuple[int, float, int]], int] = {}
    for node in range(len(net.node_t)):
        node_at[(int(net.node_t[node]), net.states[int(net.node_state[node])])] = node
    flow = np.zeros(len(net.arc_t))
    rows = range(schedule.rows)
    for m in rows:
        moves = bool((schedule.kind[m] == 3).any())
        if not net.periodic and not moves:
            continue
        v: int | None
        if net.periodic:
            s = schedule.initial[m]  # type: ignore[index]
            owed = 0 if s.charge_done is None else inst.charge_slots - s.charge_done
            v = node_at.get((0, (s.location, en.key(s.battery), owed)))
        else:
            v = net.start
        for t in range(schedule.slots):
            if v is None:
                return None
            arc = lookup.get((v, int(schedule.kind[m, t]), int(schedule.src[m, t]), int(schedule.dst[m, t])))
            if arc is None:
                return None
            flow[arc] += 1
            v = int(net.arc_head[arc])
    values: dict[tuple[str, Any], float] = {("f", a): float(flow[a]) for a in range(len(flow))}
    values[("F", None)] = float(schedule.rows if net.periodic else schedule.fleet)
    return values


def flows_from_values(net: Network, values: dict[tuple[str, Any], float]) -> np.ndarray:
    return np.array([values.get(("f", a), 0.0) for a in range(len(net.arc_t))])
