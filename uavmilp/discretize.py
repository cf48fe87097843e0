"""The only bridge from physical to slotted instances (SPEC §1).

It is conservative: a schedule valid in the slotted instance never uses more
energy than the physical UAV has. Every rounding is listed in
docs/physical-model.md:

* a move costs the whole slot in the air: flight at travel power for d / v,
  then hovering at cover power until the slot ends;
* a covering slot costs cover power (hover + transmit) for the whole slot;
* energies are rounded *up* to 1e-6 Wh, the battery *down*;
* the charging time is rounded up to whole slots;
* the horizon is rounded up so that coverage slots 1..T-1 span the duration.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError
from .instance import SlottedInstance
from .physical import PhysicalInstance

ENERGY_STEP_WH = 1e-6


def distances_m(physical: PhysicalInstance) -> np.ndarray:
    """(N+1)x(N+1) Euclidean distances between station and subarea centres."""
    p = physical.points_m
    return np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])


def slots_for(minutes: float, slot_min: float) -> int:
    """Whole slots covering ``minutes`` (rounded up, with a float guard)."""
    return max(0, math.ceil(minutes / slot_min - 1e-9))


def discretize(physical: PhysicalInstance) -> SlottedInstance:
    """Turn a physical instance into a conservative slotted one."""
    slot_s = physical.slot_min * 60.0
    dist = distances_m(physical)
    fly_s = dist / physical.speed_m_s
    worst = np.unravel_index(int(np.argmax(fly_s)), fly_s.shape)
    if fly_s[worst] > slot_s * (1 + 1e-12):
        i, j = (int(x) for x in worst)
        raise InputError(
            "slot_min",
            physical.slot_min,
            f"the move {i}->{j} ({dist[i, j]:.1f} m at {physical.speed_m_s} m/s) takes "
            f"{fly_s[i, j] / 60:.2f} min, longer than one slot",
        )
    move_wh = (physical.travel_power_w * fly_s + physical.cover_power_w * (slot_s - fly_s)) / 3600.0
    np.fill_diagonal(move_wh, 0.0)
    cover_wh = physical.cover_power_w * slot_s / 3600.0
    coverage_slots = slots_for(physical.duration_min, physical.slot_min)
    horizon = coverage_slots + 1 if physical.mode == "horizon" else max(2, coverage_slots)
    n = physical.subareas
    return SlottedInstance(
        subareas=n,
        horizon=max(2, horizon),
        battery=_down(physical.battery_wh),
        cover_energy=np.full(n + 1, _up(cover_wh)),
        move_energy=np.round(np.ceil(move_wh / ENERGY_STEP_WH) * ENERGY_STEP_WH, 6),
        charge_slots=slots_for(physical.charge_min, physical.slot_min),
        mode="horizon" if physical.mode == "horizon" else "periodic",
        name=physical.name,
    )


def _up(wh: float) -> float:
    return round(math.ceil(wh / ENERGY_STEP_WH) * ENERGY_STEP_WH, 6)


def _down(wh: float) -> float:
    return round(math.floor(wh / ENERGY_STEP_WH) * ENERGY_STEP_WH, 6)


def as_slotted(instance: SlottedInstance | PhysicalInstance) -> SlottedInstance:
    """The slotted instance itself, or the discretization of a physical one.

    Parameters
    ----------
    instance
        A slotted or a physical instance.

    Returns
    -------
    SlottedInstance
        What the solvers and the verifier read.
    """
    return discretize(instance) if isinstance(instance, PhysicalInstance) else instance
