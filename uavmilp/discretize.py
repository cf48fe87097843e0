"""The only bridge from physical to slotted instances (docs/formats.md).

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
from .limits import Limits, SizeEstimate, check_limits, check_shape, check_size
from .physical import PhysicalInstance, slots_for, slotted_horizon, slotted_renames

ENERGY_STEP_WH = 1e-6

__all__ = ["ENERGY_STEP_WH", "check_physical_size", "discretize", "distances_m", "slots_for"]


def distances_m(physical: PhysicalInstance) -> np.ndarray:
    """(N+1)x(N+1) Euclidean distances between station and subarea centres."""
    p = physical.points_m
    return np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])


def discretize(physical: PhysicalInstance, limits: Limits | None = None) -> SlottedInstance:
    """Turn a physical instance into a conservative slotted one.

    Parameters
    ----------
    physical
        A validated physical instance.
    limits
        When given, the size guard runs with these policy limits: its shape
        part before the (N+1)x(N+1) matrices are built, the whole guard on the
        result. Without it only the hard limits apply (for callers that build
        large instances on purpose, such as the benchmarks).

    Returns
    -------
    SlottedInstance
        The slotted instance.

    Raises
    ------
    InputError
        When a move takes longer than a slot, a derived energy is out of range,
        or the instance exceeds ``limits``; fields are named as the physical
        file names them. Field ``physical`` when it is no `PhysicalInstance`
        (a slotted instance needs no discretizing), ``limits`` when that is no
        `Limits`.
    """
    if not isinstance(physical, PhysicalInstance):
        why = "is a slotted instance already" if isinstance(physical, SlottedInstance) else "must be a PhysicalInstance"
        raise InputError("physical", physical, why)
    if limits is not None:
        check_limits(limits)
    renames = slotted_renames(physical)
    horizon = slotted_horizon(physical.duration_min, physical.slot_min, physical.mode)
    charge_slots = slots_for(physical.charge_min, physical.slot_min)
    if limits is not None:
        check_shape(physical.subareas, horizon, charge_slots, physical.mode, limits, renames)
    slot_s = physical.slot_min * 60.0
    fly_s = _flight_seconds(physical, slot_s)
    move_wh = (physical.travel_power_w * fly_s + physical.cover_power_w * (slot_s - fly_s)) / 3600.0
    np.fill_diagonal(move_wh, 0.0)
    cover_wh = physical.cover_power_w * slot_s / 3600.0
    n = physical.subareas
    try:
        inst = SlottedInstance(
            subareas=n,
            horizon=horizon,
            battery=_down(physical.battery_wh),
            cover_energy=np.full(n + 1, _up(cover_wh)),
            move_energy=np.round(np.ceil(move_wh / ENERGY_STEP_WH) * ENERGY_STEP_WH, 6),
            charge_slots=charge_slots,
            mode="horizon" if physical.mode == "horizon" else "periodic",
            name=physical.name,
        )
    except InputError as exc:  # say which physical field the derived value comes from
        field, value = renames.get(exc.field, (f"{exc.field} (derived from the physical fields)", exc.value))
        raise InputError(field, value, exc.why) from None
    if limits is not None:
        check_size(inst, limits, renames)
    return inst


def _flight_seconds(physical: PhysicalInstance, slot_s: float) -> np.ndarray:
    """(N+1)x(N+1) flight times d / v in seconds, each within one slot (assumption 4)."""
    dist = distances_m(physical)
    fly_s = dist / physical.speed_m_s
    worst = np.unravel_index(int(np.argmax(fly_s)), fly_s.shape)
    if fly_s[worst] > slot_s * (1 + 1e-12):
        i, j = (int(x) for x in worst)
        raise InputError(
            "slot_min",
            physical.slot_min,
            f"is shorter than the move {i}->{j}: {dist[i, j]:.1f} m at {physical.speed_m_s} m/s takes "
            f"{fly_s[i, j] / 60:.2f} min, and every move must fit in one slot",
        )
    return fly_s  # type: ignore[no-any-return]


def check_physical_size(physical: PhysicalInstance, limits: Limits) -> SizeEstimate | None:
    """The whole size guard on a physical instance, naming its own fields.

    Parameters
    ----------
    physical
        A validated physical instance (its subarea count and slots already
        checked by `uavmilp.physical.physical_from_dict`).
    limits
        The policy limits.

    Returns
    -------
    SizeEstimate or None
        The estimate; None when the instance cannot be discretized at all
        (a move longer than a slot ...): that error is the methods' to report.

    Raises
    ------
    InputError
        When the instance exceeds ``limits``.
    """
    try:
        inst = discretize(physical)
    except InputError:
        return None
    return check_size(inst, limits, slotted_renames(physical))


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

    Raises
    ------
    InputError
        Field ``instance`` when it is neither; as `discretize` for a physical
        instance that cannot be discretized.
    """
    if isinstance(instance, PhysicalInstance):
        return discretize(instance)
    if not isinstance(instance, SlottedInstance):
        raise InputError("instance", instance, "must be a SlottedInstance or a PhysicalInstance")
    return instance
