"""Theorem 2, the straightforward method (SM) and CLE (paper Algorithm 1).

Both are stated in continuous time on a physical instance and, with
T_hop = 1 slot, in slots on a slotted one (docs/heuristics.md). The core below
is written once over four callables, so the two settings share every line of
the algorithm. Their cycles then become an explicit slotted schedule
(:mod:`uavmilp.heuristics.builder`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..discretize import as_slotted
from ..instance import SlottedInstance
from ..limits import run_slots
from ..physical import PhysicalInstance
from ..result import CycleInfo, CycleStats
from ..schedule import Schedule
from .base import AnyInstance, HeuristicFailed, HeuristicRun
from .builder import BuiltSchedule, build_cycles
from .periodic import periodize
from .size import relief_cells

_EPS = 1e-9


@dataclass(frozen=True)
class Cycle:
    """A cycle station -> subareas -> station rotated by n + spares UAVs.

    ``coverage_per_subarea`` is T_cov / n of Theorem 2 in the setting's time
    unit (minutes on a physical instance, slots on a slotted one).
    """

    subareas: tuple[int, ...]
    spares: int
    coverage_per_subarea: float


@dataclass(frozen=True)
class CycleSolution:
    """Cycles from SM or CLE and the paper's own fleet count N + sum(k)."""

    method: str
    cycles: tuple[Cycle, ...]

    @property
    def paper_uavs(self) -> int:
        return sum(len(c.subareas) + c.spares for c in self.cycles)


def theorem2_spares(n: int, coverage_time: float, hop_time: float, charge_time: float) -> int:
    """Least k with k * T_cov / n >= (n + 1) * T_hop + T_charge (Theorem 2)."""
    if coverage_time <= 0:
        raise ValueError("coverage time must be > 0")
    need = (n + 1) * hop_time + charge_time
    return max(1, math.ceil(need * n / coverage_time - _EPS))


@dataclass(frozen=True)
class _Setting:
    """What CLE and SM need to know about an instance."""

    n: int
    battery: float
    hop_time: float
    charge_time: float
    metric_to: Callable[[int, np.ndarray], np.ndarray]  # metric from a location to candidate locations
    travel: Callable[[int, int], float]  # energy of flying i -> j
    hover: np.ndarray  # energy per time unit while covering, by location
    unit: str


def physical_setting(physical: PhysicalInstance) -> _Setting:
    """Continuous time, minutes; energy in Wh; flight energy only (paper)."""
    pts = physical.points_m
    wh_per_m = physical.flight_wh_per_m

    xs, ys = pts[:, 0].copy(), pts[:, 1].copy()

    def metric_to(i: int, cand: np.ndarray) -> np.ndarray:
        # squared distance: the same order as the distance, without a sqrt
        dx, dy = xs[cand] - xs[i], ys[cand] - ys[i]
        return dx * dx + dy * dy

    def travel(i: int, j: int) -> float:
        return float(math.hypot(*(pts[i] - pts[j])) * wh_per_m)

    hover = np.full(physical.subareas + 1, physical.cover_power_w / 60.0)
    return _Setting(
        physical.subareas,
        physical.battery_wh,
        physical.slot_min,
        physical.charge_min,
        metric_to,
        travel,
        hover,
        "min",
    )


def slotted_setting(instance: SlottedInstance) -> _Setting:
    """Slots; T_hop = 1, T_charge = Tc, nearest = least move energy (docs/heuristics.md)."""
    move = instance.move

    def metric_to(i: int, cand: np.ndarray) -> np.ndarray:
        return move[i, cand]

    def travel(i: int, j: int) -> float:
        return float(move[i, j])

    return _Setting(
        instance.subareas,
        instance.battery,
        1.0,
        float(instance.charge_slots),
        metric_to,
        travel,
        instance.cover,
        "slots",
    )


def _coverage_time(s: _Setting, path: list[int]) -> float:
    """T_cov of a cycle visiting ``path`` (E minus the flight out and back)."""
    e = s.travel(0, path[0]) + sum(s.travel(a, b) for a, b in itertools.pairwise(path)) + s.travel(path[-1], 0)
    return (s.battery - e) / float(max(s.hover[j] for j in path))


def _infeasible(s: _Setting, j: int) -> HeuristicFailed:
    return HeuristicFailed(
        f"subarea {j} gets no coverage time on its own cycle: the flight 0->{j}->0 alone needs "
        f"{s.travel(0, j) + s.travel(j, 0):.6g} of the battery {s.battery:.6g}"
    )


def sm(s: _Setting) -> CycleSolution:
    """SM: every subarea its own cycle, with the least k of Theorem 2."""
    cycles = []
    for j in range(1, s.n + 1):
        t_cov = _coverage_time(s, [j])
        if t_cov <= _EPS:
            raise _infeasible(s, j)
        cycles.append(Cycle((j,), theorem2_spares(1, t_cov, s.hop_time, s.charge_time), t_cov))
    return CycleSolution("sm", tuple(cycles))


def cle(s: _Setting) -> CycleSolution:
    """CLE (Algorithm 1): nearest-neighbour cycles that need one spare each."""
    free = np.arange(1, s.n + 1)  # unassigned subareas, ascending
    cycles: list[Cycle] = []
    while free.size:
        path: list[int] = []
        last, out_e = 0, 0.0  # out_e: energy of the flight station -> ... -> last
        accepted_cov = 0.0
        while free.size:
            pos = int(np.argmin(s.metric_to(last, free)))  # first minimum: ties go to the lowest index
            cand = int(free[pos])
            n = len(path) + 1
            e_path = out_e + s.travel(last, cand)
            hover = max(float(s.hover[cand]), max((float(s.hover[j]) for j in path), default=0.0))
            t_cov = (s.battery - e_path - s.travel(cand, 0)) / hover
            if t_cov / n + _EPS >= (n + 1) * s.hop_time + s.charge_time:
                path.append(cand)
                free = np.delete(free, pos)
                last, out_e, accepted_cov = cand, e_path, t_cov
                continue
            if not path:
                # Not even one subarea meets k = 1: take it alone with the least k.
                if t_cov <= _EPS:
                    raise _infeasible(s, cand)
                free = np.delete(free, pos)
                k = theorem2_spares(1, t_cov, s.hop_time, s.charge_time)
                cycles.append(Cycle((cand,), k, t_cov))
            break
        if path:
            cycles.append(Cycle(tuple(path), 1, accepted_cov / len(path)))
    return CycleSolution("cle", tuple(cycles))


def find_cycles(method: str, instance: AnyInstance) -> CycleSolution:
    """The cycles of ``sm`` or ``cle``: continuous time on a physical instance,
    slots on a slotted one."""
    setting = physical_setting(instance) if isinstance(instance, PhysicalInstance) else slotted_setting(instance)
    return sm(setting) if method == "sm" else cle(setting)


def _cycle_run(method: str, instance: AnyInstance, slotted: SlottedInstance | None) -> HeuristicRun:
    """Cycles, then their verified slotted hand-off schedule."""
    solution = find_cycles(method, instance)
    slot_inst = as_slotted(instance) if slotted is None else slotted
    paths = [c.subareas for c in solution.cycles]
    built: BuiltSchedule
    if slot_inst.mode == "periodic":
        runs: list[BuiltSchedule] = []

        def long_run(long: SlottedInstance) -> Schedule:
            runs.append(build_cycles(long, paths, period=slot_inst.horizon))
            return runs[-1].schedule

        schedule = periodize(slot_inst, long_run)
        built = runs[-1]
    else:
        built = build_cycles(slot_inst, paths)
        schedule = built.schedule
    cycles = tuple(
        CycleInfo(c.subareas, c.spares, b.spares, b.dwell_slots, round(c.coverage_per_subarea, 6))
        for c, b in zip(solution.cycles, built.cycles)
    )
    setting = "continuous" if isinstance(instance, PhysicalInstance) else "slotted"
    return HeuristicRun(schedule, CycleStats(cycles, solution.paper_uavs, setting, notes=built.notes))


class SM:
    """The paper's straightforward method: every subarea its own cycle."""

    name = "sm"
    summary = "the paper's straightforward method: every subarea its own cycle with its own spare"
    warm_start_max_subareas: int | None = None

    def run(self, instance: AnyInstance, slotted: SlottedInstance | None = None) -> HeuristicRun:
        return _cycle_run("sm", instance, slotted)

    def estimate_cells(self, instance: SlottedInstance) -> int:
        """One row per relief of each subarea's own cycle (`~uavmilp.heuristics.size.relief_rows`)."""
        return relief_cells(instance, run_slots(instance.horizon, instance.mode))


class CLE:
    """The paper's cycles with limited energy (Algorithm 1)."""

    name = "cle"
    summary = "the paper's cycles with limited energy (Algorithm 1): nearest-neighbour cycles, one spare each"
    warm_start_max_subareas: int | None = None

    def run(self, instance: AnyInstance, slotted: SlottedInstance | None = None) -> HeuristicRun:
        return _cycle_run("cle", instance, slotted)

    def estimate_cells(self, instance: SlottedInstance) -> int:
        """SM's rows bound CLE's, whose cycles share spares."""
        return relief_cells(instance, run_slots(instance.horizon, instance.mode))
