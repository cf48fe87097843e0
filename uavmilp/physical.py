"""Physical instances (SPEC §1): what a user writes about the real area.

The file form is ``uavmilp-physical/1``; see docs/physical-model.md for every
field, its unit and the source of its default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import power
from .errors import InputError

PHYSICAL_FORMAT = "uavmilp-physical/1"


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


@dataclass(frozen=True)
class PhysicalInstance:
    """A physical coverage instance (paper Table II fields, SI-ish units in names).

    Subarea centres are in metres; the station is location 0.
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
        if not self.centres_m:
            raise InputError("subareas", self.centres_m, "needs at least one subarea")
        positive = {
            "battery_wh": self.battery_wh,
            "vehicle_mass_kg": self.vehicle_mass_kg,
            "speed_m_s": self.speed_m_s,
            "rotor_area_m2": self.rotor_area_m2,
            "air_density_kg_m3": self.air_density_kg_m3,
            "efficiency": self.efficiency,
            "lift_to_drag": self.lift_to_drag,
            "slot_min": self.slot_min,
            "duration_min": self.duration_min,
        }
        for key, v in positive.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(key, v, "must be a finite number > 0")
        for key, v in {
            "payload_mass_kg": self.payload_mass_kg,
            "electronics_power_w": self.electronics_power_w,
            "charge_min": self.charge_min,
            "cell_radius_m": self.cell_radius_m,
        }.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InputError(key, v, "must be a finite number >= 0")
        if self.efficiency > 1:
            raise InputError("efficiency", self.efficiency, "must be <= 1")
        if self.mode not in ("horizon", "periodic"):
            raise InputError("mode", self.mode, 'must be "horizon" or "periodic"')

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
    """Centres of a rows x cols grid over [0, width] x [0, height], row by row."""
    dx, dy = width_m / cols, height_m / rows
    return tuple(((c + 0.5) * dx, (r + 0.5) * dy) for r in range(rows) for c in range(cols))


def physical_from_dict(data: Any) -> PhysicalInstance:
    """Parse a ``uavmilp-physical/1`` mapping; every flaw names its field."""
    if not isinstance(data, dict):
        raise InputError("instance", data, "must be a JSON object")
    unknown = sorted(set(data) - _FIELDS)
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "unknown key")
    for key in _REQUIRED:
        if key not in data:
            raise InputError(key, None, "required key is missing")
    if data["format"] != PHYSICAL_FORMAT:
        raise InputError("format", data["format"], f'must be "{PHYSICAL_FORMAT}"')
    station = _point("station_m", data["station_m"])
    if ("grid" in data) == ("subareas_m" in data):
        raise InputError("grid", data.get("grid"), 'give exactly one of "grid" and "subareas_m"')
    if "grid" in data:
        g = data["grid"]
        if not isinstance(g, dict) or set(g) != {"rows", "cols", "width_m", "height_m"}:
            raise InputError("grid", g, 'must be {"rows", "cols", "width_m", "height_m"}')
        for key in ("rows", "cols"):
            if isinstance(g[key], bool) or not isinstance(g[key], int) or g[key] < 1:
                raise InputError(f"grid.{key}", g[key], "must be an integer >= 1")
        for key in ("width_m", "height_m"):
            _num(f"grid.{key}", g[key], positive=True)
        centres = grid_centres_m(g["rows"], g["cols"], g["width_m"], g["height_m"])
        radius = math.hypot(g["width_m"] / g["cols"], g["height_m"] / g["rows"]) / 2
    else:
        pts = data["subareas_m"]
        if not isinstance(pts, list) or not pts:
            raise InputError("subareas_m", pts, "must be a non-empty list of [x, y] points")
        centres = tuple(_point(f"subareas_m[{i}]", p) for i, p in enumerate(pts))
        radius = 0.0
    radio_data = data.get("radio", {})
    radio: Radio | None
    if radio_data is None:
        radio = None
    else:
        if not isinstance(radio_data, dict):
            raise InputError("radio", radio_data, "must be an object or null")
        allowed = set(Radio.__dataclass_fields__)
        extra = sorted(set(radio_data) - allowed - {"cell_radius_m"})
        if extra:
            raise InputError(f"radio.{extra[0]}", radio_data[extra[0]], "unknown key")
        for key, v in radio_data.items():
            _num(f"radio.{key}", v, allow_negative=key == "received_power_dbm")
        radius = float(radio_data.get("cell_radius_m", radius))
        radio = Radio(**{k: float(v) for k, v in radio_data.items() if k != "cell_radius_m"})
    values = {}
    for key in (*_REQUIRED[2:], "air_density_kg_m3", "lift_to_drag"):
        if key in data:
            values[key] = _num(key, data[key])
    name = data.get("name", "unnamed")
    if not isinstance(name, str) or not name:
        raise InputError("name", name, "must be a non-empty string")
    return PhysicalInstance(
        name=name,
        station_m=station,
        centres_m=centres,
        cell_radius_m=radius,
        radio=radio,
        mode=data.get("mode", "horizon"),
        air_density_kg_m3=values.pop("air_density_kg_m3", 1.225),
        lift_to_drag=values.pop("lift_to_drag", 3.0),
        **values,
    )


def _num(key: str, v: Any, positive: bool = False, allow_negative: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(key, v, "must be a finite number")
    if positive and v <= 0:
        raise InputError(key, v, "must be > 0")
    if not allow_negative and v < 0:
        raise InputError(key, v, "must be >= 0")
    return float(v)


def _point(key: str, p: Any) -> tuple[float, float]:
    if not isinstance(p, list) or len(p) != 2:
        raise InputError(key, p, "must be a point [x, y] in metres")
    return (_num(f"{key}[0]", p[0], allow_negative=True), _num(f"{key}[1]", p[1], allow_negative=True))
