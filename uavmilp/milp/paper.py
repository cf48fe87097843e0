"""The paper's per-UAV x/y/z formulation, in Pyomo (docs/formulation.md).

Variables (paper notation): ``x[m]`` UAV m is used; ``y[i, j, m, t]`` m moves
i -> j in slot t; ``z[j, m, t]`` m covers j in slot t. The state that the
paper's (8) and (10) need to be linear: ``idle[m, t]``, ``charge[m, t]``
(charge progress is implied by the arrival times) and ``b[m, t]``, the
battery after slot t.

Index sets are sparse: in slot 0 a UAV can only leave the station (rule 1),
in slot T only fly home (rule 4), and covering happens in 1..T-1.

Energies enter the model divided by E, so the battery rows are well scaled,
and a battery may dip to -ε as the verifier allows (uavmilp.energy). HiGHS
meets those rows within its own feasibility tolerance (1e-6), looser than ε:
so the model never cuts off a schedule the verifier accepts (its
infeasibility is a proof), and a solution that overdraws within that
tolerance is dropped by the solve steps. The model's proofs are also checked
against the state network before they are taken (:func:`network_check`),
and the network's LP, far stronger than this model's, bounds its fleet.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from ..energy import REL_TOL
from ..instance import SlottedInstance
from ..progress import Clock, Progress
from ..schedule import CHARGE, COVER, IDLE, MOVE, Schedule, ScheduleBuilder
from .compile import compile_model
from .formulation import BuildSpec, BuiltModel, Verdict
from .params import MilpParams

SECONDS_PER_COLUMN = 2e-4  # Pyomo build plus compile per column, measured at N = 6 and 9 (2 cores, loaded)


def _arcs(instance: SlottedInstance, t: int) -> Iterable[tuple[int, int]]:
    n, t_end = instance.subareas, instance.horizon
    for i in range(n + 1):
        if t == 0 and i != 0:
            continue  # rule 1: everyone starts at the station
        for j in range(n + 1):
            if i == j or (t == t_end and j != 0):
                continue  # rule 4: the last slot only flies home
            yield i, j


def estimated_columns(instance: SlottedInstance, uavs: int) -> int:
    """About how many variables the model has: x, y, z, idle, charge and b per UAV."""
    n, t = instance.subareas, instance.horizon
    return uavs * ((t + 1) * (n * (n + 1) + 3) + n * (t - 1))


#: The symmetry breakers between identical UAVs (docs/formulation.md, "Symmetry between identical UAVs"),
#: each the name of the constraint that states it.
BREAKERS = ("used_uavs_come_first", "first_departures_in_index_order", "first_departures_in_lexicographic_order")
DEFAULT_BREAKERS = ("used_uavs_come_first",)


def build_paper_model(
    instance: SlottedInstance,
    uavs: int,
    symmetry: bool = True,
    fleet_bound: int | None = None,
    breakers: Iterable[str] | None = None,
) -> Any:
    """The paper's MILP for ``uavs`` candidate UAVs (an upper bound on the fleet), a Pyomo ``ConcreteModel``.

    Parameters
    ----------
    instance
        A horizon-mode slotted instance.
    uavs
        The size of the UAV index set.
    symmetry
        Add the symmetry breakers ``breakers``; False adds none.
    fleet_bound
        A proven lower bound (docs/bounds.md): the valid cut
        ``fleet_at_least_bound``, so HiGHS can stop as soon as it meets it.
    breakers
        Names in :data:`BREAKERS` (default :data:`DEFAULT_BREAKERS`). Every
        schedule can be relabelled so that all of them hold at once
        (docs/formulation.md), so none cuts off an optimum.
    """
    import pyomo.environ as pyo

    if instance.mode != "horizon":
        raise ValueError("the paper formulation is a horizon-mode model")
    chosen = (tuple(DEFAULT_BREAKERS if breakers is None else breakers)) if symmetry else ()
    unknown = [b for b in chosen if b not in BREAKERS]
    if unknown:
        raise ValueError(f"unknown symmetry breakers {unknown}; known: {', '.join(BREAKERS)}")
    mdl = pyo.ConcreteModel(name=f"paper[{instance.name}]")
    _sets(mdl, instance, uavs)
    _variables(mdl)
    rows = _Rows(mdl, instance)
    mdl.fleet = pyo.Objective(expr=sum(mdl.x[m] for m in mdl.UAVS), sense=pyo.minimize, doc="the fleet")
    _uav_constraints(mdl, rows)
    _flow_constraints(mdl, rows, instance)
    _energy_constraints(mdl, rows, instance)
    mdl.fleet_at_least_bound = pyo.Constraint(
        expr=sum(mdl.x[m] for m in mdl.UAVS) >= (fleet_bound or 0),
        doc="a proven lower bound (the descent also caps this row at the fleet it tries)",
    )
    _symmetry_breakers(mdl, rows, instance, chosen)
    return mdl


def _departure_order(instance: SlottedInstance) -> list[tuple[int, int]]:
    """Every departure (slot t, subarea j) in lexicographic order: by slot, then by subarea."""
    return [(t, j) for t in range(instance.horizon) for j in range(1, instance.subareas + 1)]


def _symmetry_breakers(mdl: Any, rows: _Rows, instance: SlottedInstance, chosen: tuple[str, ...]) -> None:
    """Constraints that order identical UAVs (docs/formulation.md, "Symmetry between identical UAVs").

    A departure is a move out of the station, ``y[0, j, m, t]``; a UAV's first
    departure is its earliest. Each constraint below holds once the rows of
    any schedule are sorted by their first departure (slot, then subarea),
    rows that never leave last.
    """
    import pyomo.environ as pyo

    Skip = pyo.Constraint.Skip
    last = len(mdl.UAVS)

    def departs(m: int, t: int) -> Any:
        return sum(rows.out_of.get((0, m, t), []))

    if "used_uavs_come_first" in chosen:

        @mdl.Constraint(mdl.UAVS, doc="symmetry breaker: identical UAVs are used in index order")
        def used_uavs_come_first(mdl: Any, m: int) -> Any:
            return mdl.x[m] >= mdl.x[m + 1] if m < last else Skip

    if "first_departures_in_index_order" in chosen:
        # "m + 1 departs in slot t => m departed in some slot s <= t": applied to m + 1's first departure,
        # this is first(m) <= first(m + 1); at its later departures it follows from that.
        @mdl.Constraint(
            mdl.UAVS, mdl.SLOTS, doc="symmetry breaker: UAV m departs for the first time no later than UAV m+1"
        )
        def first_departures_in_index_order(mdl: Any, m: int, t: int) -> Any:
            if m == last or t == instance.horizon:
                return Skip  # no UAV after the last; nobody departs in slot T (rule 4)
            return departs(m + 1, t) <= sum(departs(m, s) for s in range(t + 1))

    if "first_departures_in_lexicographic_order" in chosen:
        order = _departure_order(instance)
        rank = {d: r for r, d in enumerate(order)}

        @mdl.Constraint(
            mdl.UAVS,
            mdl.SLOTS,
            mdl.SUBAREAS,
            doc="symmetry breaker: UAV m's first departure (slot, then subarea) comes no later than UAV m+1's",
        )
        def first_departures_in_lexicographic_order(mdl: Any, m: int, t: int, j: int) -> Any:
            if m == last or t == instance.horizon:
                return Skip
            earlier = order[: rank[t, j] + 1]
            return mdl.y[0, j, m + 1, t] <= sum(mdl.y[0, i, m, s] for s, i in earlier)


def first_departure(schedule: Schedule, row: int) -> tuple[int, int]:
    """The (slot, subarea) of a row's first move out of the station; rows that never leave sort last."""
    out = np.flatnonzero((schedule.kind[row] == MOVE) & (schedule.src[row] == 0))
    if len(out) == 0:
        return (schedule.slots, 0)
    t = int(out[0])
    return (t, int(schedule.dst[row, t]))


def _sets(mdl: Any, instance: SlottedInstance, uavs: int) -> None:
    import pyomo.environ as pyo

    n, t_end, tc = instance.subareas, instance.horizon, instance.charge_slots
    mdl.UAVS = pyo.RangeSet(1, uavs, doc="candidate UAVs m")
    mdl.SLOTS = pyo.RangeSet(0, t_end, doc="slots t = 0..T")
    mdl.LOCATIONS = pyo.RangeSet(0, n, doc="the station 0 and the subareas 1..N")
    mdl.SUBAREAS = pyo.RangeSet(1, n, doc="subareas j")
    mdl.COVER_SLOTS = pyo.RangeSet(1, t_end - 1, doc="slots that need coverage, 1..T-1")
    moves = [(i, j, m, t) for m in mdl.UAVS for t in mdl.SLOTS for i, j in _arcs(instance, t)]
    mdl.MOVES = pyo.Set(dimen=4, initialize=moves, doc="(i, j, m, t): m may move i -> j in slot t")
    covers = [(j, m, t) for j in mdl.SUBAREAS for m in mdl.UAVS for t in mdl.COVER_SLOTS]
    mdl.COVERS = pyo.Set(dimen=3, initialize=covers, doc="(j, m, t): m may cover j in slot t")
    charging = [(m, t) for m in mdl.UAVS for t in range(2, t_end + 1)] if tc > 0 else []
    mdl.CHARGING = pyo.Set(dimen=2, initialize=charging, doc="(m, t): m may charge in slot t")


def _variables(mdl: Any) -> None:
    import pyomo.environ as pyo

    mdl.x = pyo.Var(mdl.UAVS, domain=pyo.Binary, doc="x_m: UAV m is used")
    mdl.y = pyo.Var(mdl.MOVES, domain=pyo.Binary, doc="y_ij,m^t: m moves i -> j in slot t")
    mdl.z = pyo.Var(mdl.COVERS, domain=pyo.Binary, doc="z_j,m^t: m covers j in slot t")
    mdl.idle = pyo.Var(mdl.UAVS, mdl.SLOTS, domain=pyo.Binary, doc="m idles at the station in slot t")
    mdl.charge = pyo.Var(mdl.CHARGING, domain=pyo.Binary, doc="m charges in slot t")
    mdl.b = pyo.Var(mdl.UAVS, mdl.SLOTS, bounds=(-REL_TOL, 1.0), doc="battery after slot t, in units of E")


class _Rows:
    """The expressions the constraints share: where a UAV starts and ends a slot,
    its arrivals at the station and the energy it uses."""

    def __init__(self, mdl: Any, instance: SlottedInstance) -> None:
        self.mdl, self.instance = mdl, instance
        self.move, self.cover = instance.move / instance.battery, instance.cover / instance.battery
        self.out_of: dict[tuple[int, int, int], list[Any]] = {}
        self.into: dict[tuple[int, int, int], list[Any]] = {}
        for i, j, m, t in mdl.MOVES:
            self.out_of.setdefault((i, m, t), []).append(mdl.y[i, j, m, t])
            self.into.setdefault((j, m, t), []).append(mdl.y[i, j, m, t])

    def z(self, j: int, m: int, t: int) -> Any:
        return self.mdl.z[j, m, t] if (j, m, t) in self.mdl.COVERS else 0

    def charge(self, m: int, t: int) -> Any:
        return self.mdl.charge[m, t] if (m, t) in self.mdl.CHARGING else 0

    def arrivals(self, m: int, t: int) -> Any:
        return sum(self.into.get((0, m, t), [])) if 0 <= t <= self.instance.horizon else 0

    def stays(self, loc: int, m: int, t: int) -> Any:
        return self.mdl.idle[m, t] + self.charge(m, t) if loc == 0 else self.z(loc, m, t)

    def starts_at(self, loc: int, m: int, t: int) -> Any:
        return self.stays(loc, m, t) + sum(self.out_of.get((loc, m, t), []))

    def ends_at(self, loc: int, m: int, t: int) -> Any:
        return self.stays(loc, m, t) + sum(self.into.get((loc, m, t), []))

    def energy_used(self, m: int, t: int) -> Any:
        moves = sum(self.move[i, j] * self.mdl.y[i, j, m, t] for i, j in _arcs(self.instance, t))
        return moves + sum(self.cover[j] * self.z(j, m, t) for j in self.mdl.SUBAREAS)

    def battery_before(self, m: int, t: int) -> Any:
        return 1.0 if t == 0 else self.mdl.b[m, t - 1]


def _uav_constraints(mdl: Any, rows: _Rows) -> None:
    from pyomo.environ import Constraint

    Skip = Constraint.Skip

    @mdl.Constraint(mdl.UAVS, mdl.SLOTS, doc="every UAV does exactly one thing per slot (docs/formats.md)")
    def one_action_per_slot(mdl: Any, m: int, t: int) -> Any:
        return sum(rows.starts_at(loc, m, t) for loc in mdl.LOCATIONS) == 1

    @mdl.Constraint(mdl.MOVES, doc="paper (1): y <= x, for the moves out of the station (every flight starts so)")
    def used_if_it_leaves_station(mdl: Any, i: int, j: int, m: int, t: int) -> Any:
        return mdl.y[i, j, m, t] <= mdl.x[m] if i == 0 else Skip

    @mdl.Constraint(mdl.COVERS, doc="paper (2): z <= x")
    def used_if_it_covers(mdl: Any, j: int, m: int, t: int) -> Any:
        return mdl.z[j, m, t] <= mdl.x[m]


def _flow_constraints(mdl: Any, rows: _Rows, instance: SlottedInstance) -> None:
    from pyomo.environ import Constraint

    Skip = Constraint.Skip
    t_end = instance.horizon

    @mdl.Constraint(mdl.SUBAREAS, doc="paper (3), read as >= 1: some UAV flies 0 -> j in slot 0 (one may pass)")
    def every_subarea_reached_in_slot_0(mdl: Any, j: int) -> Any:
        return sum(mdl.y[0, j, m, 0] for m in mdl.UAVS) >= 1

    @mdl.Constraint(mdl.SUBAREAS, mdl.COVER_SLOTS, doc="paper (4), and with the flow (6)-(7): one UAV covers j")
    def one_uav_covers_each_subarea(mdl: Any, j: int, t: int) -> Any:
        return sum(mdl.z[j, m, t] for m in mdl.UAVS) == 1

    @mdl.Constraint(mdl.LOCATIONS, mdl.UAVS, mdl.SLOTS, doc="paper (5): where a slot ends, the next one starts")
    def stays_where_it_arrived(mdl: Any, loc: int, m: int, t: int) -> Any:
        if t == t_end:
            return Skip
        return rows.ends_at(loc, m, t) == rows.starts_at(loc, m, t + 1)


def _energy_constraints(mdl: Any, rows: _Rows, instance: SlottedInstance) -> None:
    import pyomo.environ as pyo

    t_end, tc = instance.horizon, instance.charge_slots
    if tc > 0:
        mdl.CHARGE_STEPS = pyo.RangeSet(1, tc, doc="the Tc charge slots after an arrival")

        @mdl.Constraint(mdl.UAVS, mdl.COVER_SLOTS, mdl.CHARGE_STEPS, doc="paper (8): charge in t+1..t+Tc")
        def charges_after_arrival(mdl: Any, m: int, t: int, tau: int) -> Any:
            if t + tau > t_end:
                return pyo.Constraint.Skip
            return mdl.charge[m, t + tau] >= rows.arrivals(m, t)

        @mdl.Constraint(mdl.CHARGING, doc="paper (8): a charge slot lies within Tc slots after an arrival")
        def charges_only_after_arrival(mdl: Any, m: int, t: int) -> Any:
            arrived = [rows.arrivals(m, t - tau) for tau in range(1, tc + 1) if t - tau >= 1]
            return mdl.charge[m, t] <= sum(arrived)

    @mdl.Constraint(mdl.UAVS, mdl.SLOTS, doc="paper (10): the battery drops by each action; full after charging")
    def battery_after_slot(mdl: Any, m: int, t: int) -> Any:
        refill = rows.arrivals(m, t - tc)
        return mdl.b[m, t] <= rows.battery_before(m, t) - rows.energy_used(m, t) + refill

    @mdl.Constraint(mdl.UAVS, mdl.SLOTS, doc="paper (10): each action is paid before any refill (to -ε)")
    def battery_never_negative(mdl: Any, m: int, t: int) -> Any:
        return rows.battery_before(m, t) - rows.energy_used(m, t) >= -REL_TOL


def warm_start_values(instance: SlottedInstance, schedule: Schedule, uavs: int) -> dict[tuple[str, Any], float]:
    """Every variable's value for a verified schedule, zeros included.

    Used rows come first, by their first departure (slot, then subarea), so
    that every symmetry breaker holds; rows past the schedule's are unused
    UAVs that idle.
    """
    used = sorted(
        (m for m in range(schedule.rows) if (schedule.kind[m] == MOVE).any()),
        key=lambda m: first_departure(schedule, m),
    )
    if len(used) > uavs:
        raise ValueError(f"warm start has {len(used)} UAVs, the model {uavs}")
    vals: dict[tuple[str, Any], float] = {}
    for m in range(1, uavs + 1):
        row = used[m - 1] if m <= len(used) else None
        vals[("x", m)] = 1.0 if row is not None else 0.0
        _row_values(instance, schedule, row, m, vals)
    return vals


def _row_values(
    instance: SlottedInstance, schedule: Schedule, row: int | None, m: int, vals: dict[tuple[str, Any], float]
) -> None:
    n, t_end, tc = instance.subareas, instance.horizon, instance.charge_slots
    bat = instance.battery
    for t in range(t_end + 1):
        for i, j in _arcs(instance, t):
            vals[("y", (i, j, m, t))] = 0.0
        if 1 <= t <= t_end - 1:
            for j in range(1, n + 1):
                vals[("z", (j, m, t))] = 0.0
        if tc > 0 and t >= 2:
            vals[("charge", (m, t))] = 0.0
        kind = IDLE if row is None else int(schedule.kind[row, t])
        a = 0 if row is None else int(schedule.src[row, t])
        b = 0 if row is None else int(schedule.dst[row, t])
        vals[("idle", (m, t))] = 1.0 if kind == IDLE else 0.0
        if kind == CHARGE:
            vals[("charge", (m, t))] = 1.0
        elif kind == COVER:
            vals[("z", (a, m, t))] = 1.0
            bat -= float(instance.cover[a])
        elif kind == MOVE:
            vals[("y", (a, b, m, t))] = 1.0
            bat -= float(instance.move[a, b])
        if row is not None:
            arrived_at = t - tc
            if arrived_at >= 0 and schedule.kind[row, arrived_at] == MOVE and schedule.dst[row, arrived_at] == 0:
                bat = instance.battery
        vals[("b", (m, t))] = bat / instance.battery


def decode(instance: SlottedInstance, values: dict[tuple[str, Any], float], uavs: int) -> Schedule:
    """Turn a model solution back into a schedule (unused UAVs dropped)."""
    builder = ScheduleBuilder(instance.horizon + 1)
    rows: dict[int, int] = {}
    for (name, idx), v in values.items():
        if v < 0.5:
            continue
        if name == "y":
            i, j, m, t = idx
            builder.move(rows.setdefault(m, builder.new_row()), t, i, j)
        elif name == "z":
            j, m, t = idx
            builder.cover(rows.setdefault(m, builder.new_row()), t, t + 1, j)
        elif name == "charge":
            m, t = idx
            builder.charge(rows.setdefault(m, builder.new_row()), t, t + 1)
    return builder.build(instance.name).without_unused_rows()


def state_network(instance: SlottedInstance, memory_bytes: float) -> Any:
    """The exact state network of ``instance``, or None when it does not fit ``memory_bytes``."""
    from .aggregated import BYTES_PER_ARC
    from .network import NetworkTooLarge, build_network

    try:
        return build_network(instance, max_arcs=int(memory_bytes // BYTES_PER_ARC))
    except NetworkTooLarge:
        return None


def network_check(net: Any, progress: Progress) -> Any:
    """The cross-check of the paper model's proofs, on the exact state network ``net``.

    ``check(k, clock)`` asks the network whether some schedule has at most k
    UAVs: "agrees" when HiGHS proves that none exists, "disagrees" (with the
    schedule) when it finds one, "undecided" when it runs out of time or there
    is no network (it did not fit).
    """
    from .aggregated import matrix_from_network
    from .highs import load, solve_mip
    from .network import decompose

    def check(k: int, clock: Clock) -> tuple[Verdict, Schedule | None]:
        if net is None:
            return "undecided", None
        h = load(matrix_from_network(net, 0, k))
        cost = np.append((net.arc_kind == MOVE).astype(float), 0.0)
        h.changeColsCost(len(cost), np.arange(len(cost), dtype=np.int32), cost)
        with progress.phase("network check", f"does the state network agree that {k} UAVs are not enough?"):
            mip = solve_mip(h, clock, None, progress, "moves", options=[("mip_max_improving_sols", 1)])
        if mip.x is not None:
            return "disagrees", decompose(net, mip.x[: net.arcs])
        return ("agrees" if str(mip.termination) == "infeasible" else "undecided"), None

    return check


class Paper:
    """The paper's per-UAV x/y/z model (horizon mode)."""

    name = "paper"
    summary = "the paper's per-UAV x/y/z model with its constraints (1)-(10), linearised (horizon mode)"
    energy_grid = False

    def __init__(self, breakers: tuple[str, ...] = DEFAULT_BREAKERS) -> None:
        self.breakers = breakers  # the symmetry breakers of every model it builds (symmetry on)

    def unsupported(self, instance: SlottedInstance, params: MilpParams) -> str | None:
        if instance.mode != "horizon":
            return "the paper formulation solves horizon-mode instances only"
        if params.resolution is not None:
            return "--resolution applies to the aggregated formulation only"
        return None

    def uav_count(self, instance: SlottedInstance, spec: BuildSpec) -> int:
        """The UAV index set's size: an upper bound on the optimal fleet
        (a verified schedule's or max_uavs), else N (T-1) (docs/formulation.md)."""
        if spec.max_fleet is not None:
            return spec.max_fleet
        return instance.subareas * (instance.horizon - 1)

    def build(self, instance: SlottedInstance, spec: BuildSpec, progress: Progress, clock: Clock) -> BuiltModel:
        from ..progress import OutOfTime
        from .aggregated import matrix_from_network

        uavs = self.uav_count(instance, spec)
        need_s = estimated_columns(instance, uavs) * SECONDS_PER_COLUMN
        if need_s > clock.left():
            raise OutOfTime(f"the paper model ({uavs} candidate UAVs) would take about {need_s:.0f} s to build")
        model = build_paper_model(
            instance, uavs, symmetry=spec.symmetry, fleet_bound=spec.fleet_bound, breakers=self.breakers
        )
        clock.check()
        net = state_network(instance, spec.memory_bytes)
        matrix, keys, _ = compile_model(model)
        position = {k: i for i, k in enumerate(keys)}

        def start(schedule: Schedule) -> np.ndarray | None:
            if schedule.fleet > uavs:
                return None
            x = np.zeros(len(keys))
            for key, value in warm_start_values(instance, schedule, uavs).items():
                if key in position:
                    x[position[key]] = value
            return x if matrix.is_feasible(x) else None

        def decode_x(x: np.ndarray) -> Schedule:
            return decode(instance, dict(zip(keys, x.tolist())), uavs)

        return BuiltModel(
            matrix=matrix,
            start=start,
            decode=decode_x,
            pyomo_model=lambda: model,
            gives_bounds=True,
            proves_infeasible=True,
            search_cost=np.array([1.0 if name == "y" else 0.0 for name, _ in keys]),
            energy_in_rows=True,
            relaxation=None if net is None else matrix_from_network(net, 0, None),
            relaxation_name=None if net is None else "the state network",
            cross_check=network_check(net, progress),
        )
