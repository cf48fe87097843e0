"""The paper's per-UAV x/y/z formulation, in Pyomo (docs/formulation.md).

Variables (paper notation): ``x[m]`` UAV m is used; ``y[i, j, m, t]`` m moves
i -> j in slot t; ``z[j, m, t]`` m covers j in slot t. The state that the
paper's (8) and (10) need to be linear: ``idle[m, t]``, ``charge[m, t]``
(charge progress is implied by the arrival times) and ``b[m, t]``, the
battery after slot t.

Index sets are sparse: in slot 0 a UAV can only leave the station (rule 1),
in slot T only fly home (rule 4), and covering happens in 1..T-1.

Energies enter the model divided by E, so the battery rows are well scaled,
and a battery may dip to -ε as the verifier allows (uavmilp.energy).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
import pyomo.environ as pyo

from ..energy import REL_TOL
from ..instance import SlottedInstance
from ..progress import Clock, Progress
from ..schedule import CHARGE, COVER, IDLE, MOVE, Schedule, ScheduleBuilder
from .compile import compile_model
from .formulation import BuildSpec, BuiltModel
from .params import MilpParams


def _arcs(instance: SlottedInstance, t: int) -> Iterable[tuple[int, int]]:
    n, t_end = instance.subareas, instance.horizon
    for i in range(n + 1):
        if t == 0 and i != 0:
            continue  # rule 1: everyone starts at the station
        for j in range(n + 1):
            if i == j or (t == t_end and j != 0):
                continue  # rule 4: the last slot only flies home
            yield i, j


def build_paper_model(
    instance: SlottedInstance, uavs: int, symmetry: bool = True, fleet_bound: int | None = None
) -> pyo.ConcreteModel:
    """The paper's MILP for ``uavs`` candidate UAVs (an upper bound on the fleet).

    ``fleet_bound``, a proven lower bound (docs/bounds.md), becomes the valid
    cut ``fleet_at_least_bound``: HiGHS can then stop as soon as it meets it."""
    if instance.mode != "horizon":
        raise ValueError("the paper formulation is a horizon-mode model")
    n, t_end, tc = instance.subareas, instance.horizon, instance.charge_slots
    e_full = 1.0  # energies in units of the battery E
    move, cover = instance.move / instance.battery, instance.cover / instance.battery
    mdl = pyo.ConcreteModel(name=f"paper[{instance.name}]")
    mdl.M = pyo.RangeSet(1, uavs)
    mdl.T = pyo.RangeSet(0, t_end)
    mdl.L = pyo.RangeSet(0, n)
    mdl.J = pyo.RangeSet(1, n)
    mdl.COVER_T = pyo.RangeSet(1, t_end - 1)
    mdl.Y = pyo.Set(dimen=4, initialize=[(i, j, m, t) for m in mdl.M for t in mdl.T for i, j in _arcs(instance, t)])
    mdl.Z = pyo.Set(dimen=3, initialize=[(j, m, t) for j in mdl.J for m in mdl.M for t in mdl.COVER_T])
    charge_t = [(m, t) for m in mdl.M for t in range(2, t_end + 1)] if tc > 0 else []
    mdl.C = pyo.Set(dimen=2, initialize=charge_t)

    mdl.x = pyo.Var(mdl.M, domain=pyo.Binary)
    mdl.y = pyo.Var(mdl.Y, domain=pyo.Binary)
    mdl.z = pyo.Var(mdl.Z, domain=pyo.Binary)
    mdl.idle = pyo.Var(mdl.M, mdl.T, domain=pyo.Binary)
    mdl.charge = pyo.Var(mdl.C, domain=pyo.Binary)
    mdl.b = pyo.Var(mdl.M, mdl.T, bounds=(-REL_TOL, e_full), doc="battery after the slot, in units of E")

    out_of: dict[tuple[int, int, int], list[Any]] = {}
    into: dict[tuple[int, int, int], list[Any]] = {}
    for i, j, m, t in mdl.Y:
        out_of.setdefault((i, m, t), []).append(mdl.y[i, j, m, t])
        into.setdefault((j, m, t), []).append(mdl.y[i, j, m, t])

    def z_(j: int, m: int, t: int) -> Any:
        return mdl.z[j, m, t] if (j, m, t) in mdl.Z else 0

    def ch(m: int, t: int) -> Any:
        return mdl.charge[m, t] if (m, t) in mdl.C else 0

    def arrivals(m: int, t: int) -> Any:
        return sum(into.get((0, m, t), [])) if 0 <= t <= t_end else 0

    def starts_at(loc: int, m: int, t: int) -> Any:
        here = mdl.idle[m, t] + ch(m, t) if loc == 0 else z_(loc, m, t)
        return here + sum(out_of.get((loc, m, t), []))

    def ends_at(loc: int, m: int, t: int) -> Any:
        here = mdl.idle[m, t] + ch(m, t) if loc == 0 else z_(loc, m, t)
        return here + sum(into.get((loc, m, t), []))

    def energy_used(m: int, t: int) -> Any:
        return sum(move[i, j] * mdl.y[i, j, m, t] for i, j in _arcs(instance, t)) + sum(
            cover[j] * z_(j, m, t) for j in mdl.J
        )

    mdl.fleet = pyo.Objective(expr=sum(mdl.x[m] for m in mdl.M), sense=pyo.minimize)

    def one_action_per_slot(mdl: Any, m: int, t: int) -> Any:
        """Every UAV does exactly one thing per slot (docs/formats.md)."""
        return starts_at(0, m, t) + sum(starts_at(j, m, t) for j in mdl.J) == 1

    mdl.one_action_per_slot = pyo.Constraint(mdl.M, mdl.T, rule=one_action_per_slot)

    def used_if_it_leaves_station(mdl: Any, m: int, t: int, j: int) -> Any:
        """Paper (1): y <= x. Every flight starts with one out of the station,
        so bounding those moves bounds them all."""
        return mdl.y[0, j, m, t] <= mdl.x[m] if (0, j, m, t) in mdl.Y else pyo.Constraint.Skip

    mdl.used_if_it_leaves_station = pyo.Constraint(mdl.M, mdl.T, mdl.J, rule=used_if_it_leaves_station)

    def used_if_it_covers(mdl: Any, j: int, m: int, t: int) -> Any:
        """Paper (2): z <= x."""
        return mdl.z[j, m, t] <= mdl.x[m]

    mdl.used_if_it_covers = pyo.Constraint(mdl.Z, rule=used_if_it_covers)

    def every_subarea_reached_in_slot_0(mdl: Any, j: int) -> Any:
        """Paper (3), read as >= 1: coverage starts in slot 1, so some UAV flies
        0 -> j in slot 0 (two may; one then passes through)."""
        return sum(mdl.y[0, j, m, 0] for m in mdl.M) >= 1

    mdl.every_subarea_reached_in_slot_0 = pyo.Constraint(mdl.J, rule=every_subarea_reached_in_slot_0)

    def one_uav_covers_each_subarea(mdl: Any, j: int, t: int) -> Any:
        """Paper (4), and with the flow below also (6)-(7): exactly one UAV
        covers j in every slot 1..T-1, so a UAV leaves j only once relieved."""
        return sum(mdl.z[j, m, t] for m in mdl.M) == 1

    mdl.one_uav_covers_each_subarea = pyo.Constraint(mdl.J, mdl.COVER_T, rule=one_uav_covers_each_subarea)

    def stays_where_it_arrived(mdl: Any, loc: int, m: int, t: int) -> Any:
        """Paper (5)'s intent: a UAV at j covers j or moves on from j; where a
        slot ends, the next one starts (rule 2)."""
        if t == t_end:
            return pyo.Constraint.Skip
        return ends_at(loc, m, t) == starts_at(loc, m, t + 1)

    mdl.stays_where_it_arrived = pyo.Constraint(mdl.L, mdl.M, mdl.T, rule=stays_where_it_arrived)

    def charges_after_arrival(mdl: Any, m: int, t: int, tau: int) -> Any:
        """Paper (8): after arriving at the end of t, charge in t+1..t+Tc."""
        if t + tau > t_end:
            return pyo.Constraint.Skip
        return mdl.charge[m, t + tau] >= arrivals(m, t)

    def charges_only_after_arrival(mdl: Any, m: int, t: int) -> Any:
        """Paper (8): a charge slot lies within Tc slots after an arrival."""
        return mdl.charge[m, t] <= sum(arrivals(m, t - tau) for tau in range(1, tc + 1) if t - tau >= 1)

    if tc > 0:
        mdl.TAU = pyo.RangeSet(1, tc)
        mdl.charges_after_arrival = pyo.Constraint(
            mdl.M, pyo.RangeSet(1, t_end - 1), mdl.TAU, rule=charges_after_arrival
        )
        mdl.charges_only_after_arrival = pyo.Constraint(mdl.C, rule=charges_only_after_arrival)

    def battery_after_slot(mdl: Any, m: int, t: int) -> Any:
        """Paper (10), linearised: the battery drops by each action's energy and
        is full again when the Tc-th charge slot ends."""
        before = e_full if t == 0 else mdl.b[m, t - 1]
        used = energy_used(m, t)
        refill = arrivals(m, t - tc)
        return mdl.b[m, t] <= before - used + e_full * refill

    mdl.battery_after_slot = pyo.Constraint(mdl.M, mdl.T, rule=battery_after_slot)

    def battery_never_negative(mdl: Any, m: int, t: int) -> Any:
        """Paper (10): each action is paid from the battery before any refill
        (with Tc = 0 the flight home must still fit in what is left)."""
        before = e_full if t == 0 else mdl.b[m, t - 1]
        used = energy_used(m, t)
        return before - used >= -REL_TOL

    mdl.battery_never_negative = pyo.Constraint(mdl.M, mdl.T, rule=battery_never_negative)

    if fleet_bound is not None and fleet_bound <= uavs:
        mdl.fleet_at_least_bound = pyo.Constraint(expr=sum(mdl.x[m] for m in mdl.M) >= fleet_bound)

    if symmetry:

        def used_uavs_come_first(mdl: Any, m: int) -> Any:
            """Symmetry breaker: identical UAVs are used in index order."""
            return mdl.x[m] >= mdl.x[m + 1] if m < uavs else pyo.Constraint.Skip

        mdl.used_uavs_come_first = pyo.Constraint(mdl.M, rule=used_uavs_come_first)
    return mdl


def warm_start_values(instance: SlottedInstance, schedule: Schedule, uavs: int) -> dict[tuple[str, Any], float]:
    """Every variable's value for a verified schedule, zeros included.

    Rows are ordered used-first so that the symmetry breakers hold; rows past
    the schedule's are unused UAVs that idle.
    """
    used = [m for m in range(schedule.rows) if (schedule.kind[m] == MOVE).any()]
    if len(used) > uavs:
        raise ValueError(f"warm start has {len(used)} UAVs, the model {uavs}")
    n, t_end, tc = instance.subareas, instance.horizon, instance.charge_slots
    e_full = instance.battery
    vals: dict[tuple[str, Any], float] = {}
    for m in range(1, uavs + 1):
        row = used[m - 1] if m <= len(used) else None
        vals[("x", m)] = 1.0 if row is not None else 0.0
        bat = e_full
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
                    bat = e_full
            vals[("b", (m, t))] = bat / e_full
    return vals


def decode(instance: SlottedInstance, values: dict[tuple[str, Any], float], uavs: int) -> Schedule:
    """Turn a model solution back into a schedule (unused UAVs dropped)."""
    builder = ScheduleBuilder(instance.horizon + 1)
    rows: dict[int, int] = {}
    for (name, idx), v in values.items():
        if v < 0.5:
            continue
        if name == "y":
            i, j, m, t = idx
            r = rows.setdefault(m, builder.new_row())
            builder.move(r, t, i, j)
        elif name == "z":
            j, m, t = idx
            r = rows.setdefault(m, builder.new_row())
            builder.cover(r, t, t + 1, j)
        elif name == "charge":
            m, t = idx
            r = rows.setdefault(m, builder.new_row())
            builder.charge(r, t, t + 1)
    return builder.build(instance.name).without_unused_rows()


class Paper:
    """The paper's per-UAV x/y/z model (horizon mode)."""

    name = "paper"
    summary = "the paper's per-UAV x/y/z model with its constraints (1)-(10), linearised (horizon mode)"
    energy_grid = False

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

    def pyomo_model(self, instance: SlottedInstance, spec: BuildSpec) -> Any:
        uavs = self.uav_count(instance, spec)
        return build_paper_model(instance, uavs, symmetry=spec.symmetry, fleet_bound=spec.fleet_bound)

    def build(self, instance: SlottedInstance, spec: BuildSpec, progress: Progress, clock: Clock) -> BuiltModel:
        uavs = self.uav_count(instance, spec)
        model = self.pyomo_model(instance, spec)
        clock.check()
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
            # the battery rows are in units of E: keep HiGHS's slack below the verifier's ε
            highs_options=(("mip_feasibility_tolerance", REL_TOL / 10), ("primal_feasibility_tolerance", REL_TOL / 10)),
            search_cost=np.array([1.0 if name == "y" else 0.0 for name, _ in keys]),
        )
