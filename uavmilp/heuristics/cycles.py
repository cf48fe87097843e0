"""Theorem 2, the straightforward method (SM) and CLE (paper Algorithm 1).

Both are stated in SPEC §5 in continuous time on a physical instance and, with
T_hop = 1 slot, in slots on a slotted one. The core below is written once over
four callables, so the two settings share every line of the algorithm.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..instance import SlottedInstance
from ..physical import PhysicalInstance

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
    wh_per_m = physical.travel_power_w / physical.speed_m_s / 3600.0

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
    """Slots; T_hop = 1, T_charge = Tc, nearest = least move energy (SPEC §5)."""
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


def _infeasible(s: _Setting, j: int) -> InputError:
    return InputError(
        "battery",
        s.battery,
        f"subarea {j} cannot be covered at all: the flight 0->{j}->0 alone needs "
        f"{s.travel(0, j) + s.travel(j, 0):.6g} of the battery",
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


def run(method: str, instance: SlottedInstance | PhysicalInstance) -> CycleSolution:
    """Run ``sm`` or ``cle`` on a physical (continuous) or slotted instance."""
    setting = physical_setting(instance) if isinstance(instance, PhysicalInstance) else slotted_setting(instance)
    if method == "sm":
        return sm(setting)
    if method == "cle":
        return cle(setting)
    raise InputError("method", method, 'must be "sm" or "cle"')
