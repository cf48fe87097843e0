"""Physical instances (docs/formats.md): what a user writes about the real area.

The file form is ``uavmilp-physical/1``; see docs/physical-model.md for every
field, its unit and the source of its default.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import power
from .errors import MISSING, InputError
from .limits import (
    DEFAULT_LIMITS,
    MAX_INDEX,
    Limits,
    check_int,
    check_keys,
    check_limits,
    check_mode,
    check_real,
    check_shape,
    check_text,
)

PHYSICAL_FORMAT = "uavmilp-physical/1"

# Sane ranges (inclusive) of every physical number, in the unit its name says.
# They are generous physically and keep every power, energy and slot count the
# models derive finite and far from float64 overflow (docs/limits.md).
RANGES: dict[str, tuple[float, float]] = {
    "battery_wh": (1e-3, 1e9),
    "vehicle_mass_kg": (1e-6, 1e6),
    "payload_mass_kg": (0.0, 1e6),
    "electronics_power_w": (0.0, 1e9),
    "speed_m_s": (1e-6, 1e4),
    "rotor_area_m2": (1e-6, 1e4),
    "air_density_kg_m3": (1e-6, 1e4),
    "efficiency": (1e-6, 1.0),
    "lift_to_drag": (1e-6, 1e6),
    "slot_min": (1e-6, 1e6),
    "charge_min": (0.0, 1e9),
    "duration_min": (1e-6, 1e9),
    "cell_radius_m": (0.0, 1e7),
}
RADIO_RANGES: dict[str, tuple[float, float]] = {
    "altitude_m": (1e-3, 1e5),  # > 0: at zero altitude and radius the path loss is log(0)
    "carrier_hz": (1e3, 1e12),
    "received_power_dbm": (-200.0, 100.0),
    "alpha": (0.0, 100.0),  # with beta <= 5, exp(beta * alpha) stays finite
    "beta": (0.0, 5.0),
    "xi_los_db": (0.0, 200.0),
    "xi_nlos_db": (0.0, 200.0),
}
COORDINATE_MAX_M = 1e7
"""Largest |x| or |y| of a point, in metres (Earth scale)."""


@dataclass(frozen=True)
class Radio:
    """Air-to-ground link constants (paper eqs. 5-9); defaults: urban, 2 GHz."""

    altitude_m: float = 100.0
    carrier_hz: float = 2.0e9
    received_power_dbm: float = -90.0
    alpha: float = 9.61
    beta: float = 0.16
    xi_los_db: float = 1.0
    xi_nlos_db: float = 20.0

    def __post_init__(self) -> None:
        for key, (lo, hi) in RADIO_RANGES.items():
            object.__setattr__(self, key, check_real(f"radio.{key}", getattr(self, key), lo, hi))


@dataclass(frozen=True)
class PhysicalInstance:
    """A physical coverage instance (paper Table II fields, SI-ish units in names).

    Subarea centres are in metres; the station is location 0. Every field is
    checked when the instance is built (`RANGES`); a flaw raises `InputError`
    naming the field as the file names it (``subareas_m`` for ``centres_m``).
    Numbers are stored as floats, points as tuples.
    """

    name: str
    station_m: tuple[float, float]
    centres_m: tuple[tuple[float, float], ...]
    cell_radius_m: float
    battery_wh: float
    vehicle_mass_kg: float
    payload_mass_kg: float
    electronics_power_w: float
    speed_m_s: float
    rotor_area_m2: float
    air_density_kg_m3: float
    efficiency: float
    lift_to_drag: float
    slot_min: float
    charge_min: float
    duration_min: float
    radio: Radio | None = Radio()
    mode: str = "horizon"

    def __post_init__(self) -> None:
        # Fields are named as the file names them (docs/formats.md): centres_m is "subareas_m".
        check_text("name", self.name)
        if not isinstance(self.centres_m, (tuple, list)) or not self.centres_m:
            raise InputError("subareas_m", self.centres_m, "must be a non-empty sequence of (x, y) points")
        if len(self.centres_m) > MAX_INDEX:
            raise InputError("subareas_m", len(self.centres_m), f"must have at most {MAX_INDEX:,} points")
        for key, (lo, hi) in RANGES.items():
            object.__setattr__(self, key, check_real(key, getattr(self, key), lo, hi))
        object.__setattr__(self, "station_m", _check_point("station_m", self.station_m))
        centres = tuple(_check_point(f"subareas_m[{i}]", c) for i, c in enumerate(self.centres_m))
        object.__setattr__(self, "centres_m", centres)
        if self.radio is not None and not isinstance(self.radio, Radio):
            raise InputError("radio", self.radio, "must be a Radio or None (no transmit power)")
        check_mode("mode", self.mode)

    @property
    def subareas(self) -> int:
        return len(self.centres_m)

    @property
    def points_m(self) -> np.ndarray:
        """(N+1, 2) coordinates: the station, then subareas 1..N."""
        return np.array((self.station_m, *self.centres_m), dtype=float)

    @property
    def hover_power_w(self) -> float:
        return power.hover_power_w(
            self.vehicle_mass_kg + self.payload_mass_kg,
            self.air_density_kg_m3,
            self.rotor_area_m2,
            self.electronics_power_w,
        )

    @property
    def transmit_power_w(self) -> float:
        if self.radio is None:
            return 0.0
        r = self.radio
        loss = power.mean_path_loss_db(
            self.cell_radius_m, r.altitude_m, r.carrier_hz, r.alpha, r.beta, r.xi_los_db, r.xi_nlos_db
        )
        return power.dbm_to_w(power.transmit_power_dbm(r.received_power_dbm, loss))

    @property
    def cover_power_w(self) -> float:
        """Hovering plus transmitting: the power while covering a subarea."""
        return self.hover_power_w + self.transmit_power_w

    @property
    def travel_power_w(self) -> float:
        return power.travel_power_w(
            self.payload_mass_kg,
            self.vehicle_mass_kg,
            self.speed_m_s,
            self.efficiency,
            self.electronics_power_w,
            self.lift_to_drag,
        )

    @property
    def flight_wh_per_m(self) -> float:
        """The paper's travel energy per metre flown: travel power / speed, in Wh
        (flight only; the slotted model charges the whole slot instead)."""
        return self.travel_power_w / self.speed_m_s / 3600.0


_REQUIRED = (
    "format",
    "station_m",
    "battery_wh",
    "vehicle_mass_kg",
    "payload_mass_kg",
    "electronics_power_w",
    "speed_m_s",
    "rotor_area_m2",
    "efficiency",
    "slot_min",
    "charge_min",
    "duration_min",
)
_FIELDS = {*_REQUIRED, "name", "grid", "subareas_m", "air_density_kg_m3", "lift_to_drag", "radio", "mode"}


def grid_centres_m(rows: int, cols: int, width_m: float, height_m: float) -> tuple[tuple[float, float], ...]:
    """Centres of a rows x cols grid over [0, width] x [0, height], row by row.

    Parameters
    ----------
    rows, cols
        The grid's shape.
    width_m, height_m
        The area's size in metres.

    Returns
    -------
    tuple of (float, float)
        The rows x cols centres, row by row.
    """
    dx, dy = width_m / cols, height_m / rows
    return tuple(((c + 0.5) * dx, (r + 0.5) * dy) for r in range(rows) for c in range(cols))


def slots_for(minutes: float, slot_min: float) -> int:
    """Whole slots covering ``minutes`` (rounded up, with a float guard).

    Parameters
    ----------
    minutes, slot_min
        A duration and the slot length, in minutes.

    Returns
    -------
    int
        The least number of whole slots that last ``minutes``, at least 0.
    """
    return max(0, math.ceil(minutes / slot_min - 1e-9))


def slotted_horizon(duration_min: float, slot_min: float, mode: str) -> int:
    """The slotted T (horizon mode: coverage slots 1..T-1 span the duration) or P.

    Parameters
    ----------
    duration_min, slot_min
        The coverage duration (or period) and the slot length, in minutes.
    mode
        ``"horizon"`` or ``"periodic"``.

    Returns
    -------
    int
        The horizon T or the period P, at least 2.
    """
    coverage_slots = slots_for(duration_min, slot_min)
    return max(2, coverage_slots + 1 if mode == "horizon" else coverage_slots)


def slotted_renames(source: PhysicalInstance | Mapping[str, Any]) -> dict[str, tuple[str, Any]]:
    """What a physical file calls the slotted fields, with its values, for the size guard's errors.

    Parameters
    ----------
    source
        The instance, or the physical values parsed so far (by field name).

    Returns
    -------
    dict
        Slotted field -> (physical field, its value), for the fields ``source`` has.
    """
    if isinstance(source, PhysicalInstance):
        source = {
            "duration_min": source.duration_min,
            "charge_min": source.charge_min,
            "battery_wh": source.battery_wh,
            "subareas_m": source.subareas,
        }
    fields = {"horizon": "duration_min", "charge_slots": "charge_min", "battery": "battery_wh"}
    out = {slotted: (name, source[name]) for slotted, name in fields.items() if name in source}
    if "subareas_m" in source:
        out["subareas"] = ("subareas_m", source["subareas_m"])
    return out


def physical_from_dict(data: Any, limits: Limits = DEFAULT_LIMITS) -> PhysicalInstance:
    """Parse a ``uavmilp-physical/1`` mapping; every flaw names its field.

    Every number is checked for its type and its range (`RANGES`,
    `RADIO_RANGES`) before it is used, and the subarea count and the slots the
    instance will need are checked against ``limits`` before the subarea
    centres are built.

    Parameters
    ----------
    data
        The mapping, as parsed from JSON.
    limits
        Policy limits of the size guard (docs/limits.md).

    Returns
    -------
    PhysicalInstance
        The validated instance.

    Raises
    ------
    InputError
        Naming the first flawed field and its value.
    """
    limits = check_limits(limits)
    _check_keys(data)
    values = _read_numbers(data)
    mode = check_mode("mode", data.get("mode", "horizon"))
    name = check_text("name", data.get("name", "unnamed"))
    if ("grid" in data) == ("subareas_m" in data):
        given = "neither" if "grid" not in data else "both"
        raise InputError(
            "grid", data.get("grid", MISSING), f'give exactly one of "grid" and "subareas_m" ({given} given)'
        )
    # the slots the instance will need, checked with the subarea count before any centre is built
    shape = (
        slotted_horizon(values["duration_min"], values["slot_min"], mode),
        slots_for(values["charge_min"], values["slot_min"]),
        mode,
        limits,
    )
    if "grid" in data:
        centres, radius = _read_grid(data["grid"], values, *shape)
    else:
        centres, radius = _read_points(data["subareas_m"], values, *shape), 0.0
    radio, radius = _read_radio(data.get("radio", {}), radius)
    return PhysicalInstance(
        name=name,
        station_m=_point("station_m", data["station_m"]),
        centres_m=centres,
        cell_radius_m=radius,
        radio=radio,
        mode=mode,
        air_density_kg_m3=values.pop("air_density_kg_m3", 1.225),
        lift_to_drag=values.pop("lift_to_drag", 3.0),
        **values,
    )


def _check_keys(data: Any) -> None:
    """A mapping with the known keys, every required one, and the physical format."""
    if not isinstance(data, dict):
        raise InputError("instance", data, "must be a JSON object")
    check_keys("instance", data, _FIELDS)
    for key in _REQUIRED:
        if key not in data:
            raise InputError(key, MISSING, "is required")
    if not isinstance(data["format"], str) or data["format"] != PHYSICAL_FORMAT:
        raise InputError("format", data["format"], f'must be "{PHYSICAL_FORMAT}"')


def _read_numbers(data: dict[str, Any]) -> dict[str, float]:
    """The top-level numbers (`RANGES`), each checked for type and range; the
    station is checked here too, so that errors come in the file's order."""
    _point("station_m", data["station_m"])
    keys = (*_REQUIRED[2:], "air_density_kg_m3", "lift_to_drag")
    return {key: check_real(key, data[key], *RANGES[key]) for key in keys if key in data}


def _read_grid(
    g: Any, values: Mapping[str, Any], horizon: int, charge_slots: int, mode: str, limits: Limits
) -> tuple[tuple[tuple[float, float], ...], float]:
    """The centres of a ``grid`` and the radius of its cells (half a cell's diagonal)."""
    if not isinstance(g, dict) or set(g) != {"rows", "cols", "width_m", "height_m"}:
        raise InputError("grid", g, 'must be an object with exactly the keys "rows", "cols", "width_m" and "height_m"')
    rows = check_int("grid.rows", g["rows"], minimum=1)
    cols = check_int("grid.cols", g["cols"], minimum=1)
    width = check_real("grid.width_m", g["width_m"], 0.0, COORDINATE_MAX_M, exclusive_min=True)
    height = check_real("grid.height_m", g["height_m"], 0.0, COORDINATE_MAX_M, exclusive_min=True)
    renames = slotted_renames(values)
    renames["subareas"] = ("grid", f"{rows} x {cols}")
    check_shape(rows * cols, horizon, charge_slots, mode, limits, renames)
    return grid_centres_m(rows, cols, width, height), math.hypot(width / cols, height / rows) / 2


def _read_points(
    pts: Any, values: Mapping[str, Any], horizon: int, charge_slots: int, mode: str, limits: Limits
) -> tuple[tuple[float, float], ...]:
    """The centres listed in ``subareas_m``."""
    if not isinstance(pts, list) or not pts:
        raise InputError("subareas_m", pts, "must be a non-empty list of [x, y] points")
    check_shape(len(pts), horizon, charge_slots, mode, limits, slotted_renames({**values, "subareas_m": len(pts)}))
    return tuple(_point(f"subareas_m[{i}]", p) for i, p in enumerate(pts))


def _read_radio(radio_data: Any, radius: float) -> tuple[Radio | None, float]:
    """The ``radio`` object (null: no transmit power) and the cell radius, which
    ``radio.cell_radius_m`` may set (else the grid's, or 0 for listed points)."""
    if radio_data is None:
        return None, radius
    if not isinstance(radio_data, dict):
        raise InputError("radio", radio_data, "must be an object or null")
    check_keys("radio", radio_data, {*Radio.__dataclass_fields__, "cell_radius_m"}, prefix="radio.")
    ranges = {**RADIO_RANGES, "cell_radius_m": RANGES["cell_radius_m"]}
    checked = {key: check_real(f"radio.{key}", v, *ranges[key]) for key, v in radio_data.items()}
    radius = checked.pop("cell_radius_m", radius)
    return Radio(**checked), radius


def _point(key: str, p: Any) -> tuple[float, float]:
    if not isinstance(p, list) or len(p) != 2:
        raise InputError(key, p, "must be a point [x, y] in metres")
    return (
        check_real(f"{key}[0]", p[0], -COORDINATE_MAX_M, COORDINATE_MAX_M),
        check_real(f"{key}[1]", p[1], -COORDINATE_MAX_M, COORDINATE_MAX_M),
    )


def _check_point(key: str, p: Any) -> tuple[float, float]:
    if not isinstance(p, (tuple, list)) or len(p) != 2:
        raise InputError(key, p, "must be a point (x, y) in metres")
    return (
        check_real(f"{key}[0]", p[0], -COORDINATE_MAX_M, COORDINATE_MAX_M),
        check_real(f"{key}[1]", p[1], -COORDINATE_MAX_M, COORDINATE_MAX_M),
    )
