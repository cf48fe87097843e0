"""Seeded instance families (``uavmilp generate``).

Slotted families put the station at the origin and the subareas at unit
spacing; a move i -> j costs ``move_base + move_per_unit * distance`` rounded
up to ``step`` (so energies stay on a grid and the aggregated model stays
exact), a covering slot ``cover``:

* ``uniform-grid``: R x C grid, every move costs ``move_base``;
* ``grid``: R x C grid centres (c + 0.5, r + 0.5), distance-dependent moves;
* ``line``: N subareas at distances 1..N on a line;
* ``random``: N points uniform in a square of side ``side``, seeded.

``table2`` writes a physical instance around the paper's Table II (grid size,
battery, charging and travel times varied), seeded only by its parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError
from .instance import SlottedInstance, uniform_instance
from .limits import ENERGY_MAX, check_int, check_mode, check_real
from .physical import PHYSICAL_FORMAT

FAMILIES = ("uniform-grid", "grid", "line", "random", "table2")


@dataclass(frozen=True)
class Energies:
    battery: float = 20.0
    cover: float = 2.0
    move_base: float = 1.0
    move_per_unit: float = 1.0
    step: float = 1.0
    charge_slots: int = 2

    def __post_init__(self) -> None:
        for key in ("battery", "cover", "move_base", "move_per_unit", "step"):
            # a step of 0 would divide by zero; the instance checks the energies' own ranges
            check_real(key, getattr(self, key), 0.0, ENERGY_MAX, exclusive_min=key == "step")
        check_int("charge_slots", self.charge_slots, minimum=0)


def _from_points(points: np.ndarray, horizon: int, en: Energies, mode: str, name: str) -> SlottedInstance:
    pts = np.vstack([[0.0, 0.0], points])
    d = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    move = np.ceil((en.move_base + en.move_per_unit * d) / en.step - 1e-9) * en.step
    np.fill_diagonal(move, 0.0)
    n = len(points)
    return SlottedInstance(
        subareas=n,
        horizon=horizon,
        battery=en.battery,
        cover_energy=np.full(n + 1, en.cover),
        move_energy=move,
        charge_slots=en.charge_slots,
        mode=mode,  # type: ignore[arg-type]
        name=name,
    )


def generate(
    family: str,
    *,
    rows: int = 3,
    cols: int = 3,
    n: int = 5,
    side: float = 3.0,
    horizon: int = 24,
    seed: int = 0,
    mode: str = "horizon",
    energies: Energies | None = None,
) -> SlottedInstance:
    """A slotted instance of one seeded family (module docstring).

    Parameters
    ----------
    family
        ``uniform-grid``, ``grid``, ``line`` or ``random`` (``table2`` is `table2`).
    rows, cols, n, side, seed
        The grid's shape (grid families); the subareas (``line``, ``random``);
        the square's side and the seed (``random``).
    horizon, mode
        T, or the period P in ``"periodic"`` mode.
    energies
        Battery, cover and move energies and the charge slots.

    Returns
    -------
    SlottedInstance
        The validated instance.

    Raises
    ------
    InputError
        Naming the flawed argument.
    """
    if energies is not None and not isinstance(energies, Energies):
        raise InputError("energies", energies, "must be an Energies or None")
    en = energies or Energies()
    for key, value, least in (("rows", rows, 1), ("cols", cols, 1), ("n", n, 1), ("horizon", horizon, 2)):
        check_int(key, value, minimum=least)
    check_int("seed", seed, minimum=0, maximum=2**63 - 1)
    check_real("side", side, 1e-9, 1e9)
    check_mode("mode", mode)
    tag = f"P{horizon}" if mode == "periodic" else f"T{horizon}"
    if family == "uniform-grid":
        return uniform_instance(
            rows * cols,
            horizon,
            en.battery,
            en.cover,
            en.move_base,
            en.charge_slots,
            mode=mode,  # type: ignore[arg-type]
            name=f"uniform-grid-{rows}x{cols}-{tag}",
        )
    pts, name = _family_points(family, rows, cols, n, side, seed)
    return _from_points(pts, horizon, en, mode, f"{name}-{tag}")


def _family_points(family: str, rows: int, cols: int, n: int, side: float, seed: int) -> tuple[np.ndarray, str]:
    """The subarea points of a distance-dependent family, and the start of its name."""
    if family == "grid":
        return np.array([(c + 0.5, r + 0.5) for r in range(rows) for c in range(cols)]), f"grid-{rows}x{cols}"
    if family == "line":
        return np.array([(float(k), 0.0) for k in range(1, n + 1)]), f"line-{n}"
    if family == "random":
        return np.random.default_rng(seed).uniform(0.0, side, size=(n, 2)), f"random-{n}-s{seed}"
    raise InputError("family", family, f"must be one of {', '.join(FAMILIES[:-1])} (table2 has its own function)")


def table2(
    rows: int = 4,
    cols: int = 4,
    battery_wh: float = 880.0,
    charge_min: float = 5.0,
    slot_min: float = 2.5,
    duration_min: float = 480.0,
    mode: str = "horizon",
) -> dict[str, Any]:
    """A physical instance around Table II (docs/physical-model.md constants)."""
    check_int("rows", rows, minimum=1)
    check_int("cols", cols, minimum=1)
    for key, v in {"battery_wh": battery_wh, "slot_min": slot_min, "duration_min": duration_min}.items():
        check_real(key, v, 0.0, math.inf, exclusive_min=True)  # the file's own ranges are checked when it is read
    check_real("charge_min", charge_min, 0.0, math.inf)
    check_mode("mode", mode)
    return {
        "format": PHYSICAL_FORMAT,
        "name": f"table2-{rows}x{cols}-E{battery_wh:g}-c{charge_min:g}-h{slot_min:g}",
        "station_m": [0, 0],
        "grid": {"rows": rows, "cols": cols, "width_m": 1000, "height_m": 1000},
        "battery_wh": battery_wh,
        "vehicle_mass_kg": 8.5,
        "payload_mass_kg": 2,
        "electronics_power_w": 150,
        "speed_m_s": 12,
        "rotor_area_m2": 0.355,
        "air_density_kg_m3": 1.225,
        "efficiency": 0.5,
        "lift_to_drag": 3,
        "slot_min": slot_min,
        "charge_min": charge_min,
        "duration_min": duration_min,
        "mode": mode,
    }
