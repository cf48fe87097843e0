"""Slotted instances (SPEC §2): what the solvers and the verifier read.

`SlottedInstance` validates itself when it is built, as PyVRP's ``ProblemData``
does. Parsing a JSON mapping is `instance_from_dict`; reading files lives in
:mod:`uavmilp.io`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .errors import InputError

INSTANCE_FORMAT = "uavmilp-instance/1"
Mode = Literal["horizon", "periodic"]
_REQUIRED = ("format", "subareas", "horizon", "battery", "cover_energy", "move_energy", "charge_slots")
_OPTIONAL = ("name", "mode", "max_uavs")


@dataclass(frozen=True, eq=False)
class SlottedInstance:
    """A time-slotted continuous-coverage instance.

    Locations: 0 is the charging station, 1..N the subareas. Every move between
    two distinct locations takes one slot (paper assumption 4).

    Attributes:
        subareas: N, the number of subareas.
        horizon: T. Horizon mode: slots 0..T, coverage required in 1..T-1.
            Periodic mode: the period P, slots 0..P-1, cyclic.
        battery: E, the battery capacity (any energy unit).
        cover_energy: per-subarea energy of one covering slot, index 0 unused
            (the paper's E_j^Cover); stored as a read-only array.
        move_energy: (N+1)x(N+1) energy of one move i->j (the paper's
            E_ij^Travel); the diagonal is ignored and stored as 0.
        charge_slots: Tc, slots spent charging after every arrival.
        mode: "horizon" (the paper's) or "periodic".
        max_uavs: optional upper bound on the fleet for the solvers.
    """

    subareas: int
    horizon: int
    battery: float
    cover_energy: Any
    move_energy: Any
    charge_slots: int
    mode: Mode = "horizon"
    max_uavs: int | None = None
    name: str = "unnamed"

    def __post_init__(self) -> None:
        n = self.subareas
        _check_int("subareas", n, minimum=1)
        _check_int("horizon", self.horizon, minimum=2)
        _check_number("battery", self.battery)
        if self.battery <= 0:
            raise InputError("battery", self.battery, "must be > 0")
        _check_int("charge_slots", self.charge_slots, minimum=0)
        if self.mode not in ("horizon", "periodic"):
            raise InputError("mode", self.mode, 'must be "horizon" or "periodic"')
        if self.max_uavs is not None:
            _check_int("max_uavs", self.max_uavs, minimum=1)
        try:
            cover = np.array(self.cover_energy, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError("cover_energy", self.cover_energy, "must be numbers") from None
        if cover.shape != (n + 1,):
            raise InputError("cover_energy", self.cover_energy, f"needs {n + 1} entries (index 0 unused)")
        cover[0] = 0.0
        _check_array("cover_energy", cover, offset=0)
        if (cover[1:] <= 0).any():
            j = int(np.argmax(cover[1:] <= 0)) + 1
            raise InputError(f"cover_energy[{j}]", float(cover[j]), "must be > 0")
        try:
            move = np.array(self.move_energy, dtype=float)
        except (TypeError, ValueError):
            raise InputError("move_energy", self.move_energy, f"must be {n + 1}x{n + 1} numbers") from None
        if move.shape != (n + 1, n + 1):
            raise InputError("move_energy", self.move_energy, f"must be {n + 1}x{n + 1}")
        np.fill_diagonal(move, 0.0)
        _check_array("move_energy", move)
        cover.setflags(write=False)
        move.setflags(write=False)
        object.__setattr__(self, "cover_energy", cover)
        object.__setattr__(self, "move_energy", move)
        object.__setattr__(self, "battery", float(self.battery))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SlottedInstance):
            return NotImplemented
        same = ("subareas", "horizon", "battery", "charge_slots", "mode", "max_uavs", "name")
        return all(getattr(self, k) == getattr(other, k) for k in same) and (
            np.array_equal(self.cover, other.cover) and np.array_equal(self.move, other.move)
        )

    __hash__ = None  # type: ignore[assignment]

    # -- derived views -------------------------------------------------------
    @property
    def cover(self) -> np.ndarray:
        """Cover energies as a read-only array indexed by location (0 unused)."""
        return self.cover_energy  # type: ignore[no-any-return]

    @property
    def move(self) -> np.ndarray:
        """Move energies as a read-only (N+1)x(N+1) array."""
        return self.move_energy  # type: ignore[no-any-return]

    @property
    def slots(self) -> int:
        """Number of slots in a schedule row: T+1 (horizon) or P (periodic)."""
        return self.horizon + 1 if self.mode == "horizon" else self.horizon

    @property
    def is_uniform(self) -> bool:
        """True when every cover and every move costs the same."""
        c = self.cover[1:]
        off = self.move[~np.eye(self.subareas + 1, dtype=bool)]
        return bool(np.all(c == c[0]) and np.all(off == off[0]))

    def direct_cover_slots(self, j: int, *, upper: bool = False) -> int:
        """D_j: covering slots of j on a direct 0->j->0 sortie, within the one
        energy tolerance ε of SPEC §3 rule 5 (:mod:`uavmilp.energy`).

        Parameters
        ----------
        j
            The subarea, 1..N.
        upper
            False (planner side, for heuristics' dwell): never more slots than a
            schedule can fly (:func:`~uavmilp.energy.slots_safe`). True (bound
            side): never fewer than a schedule the verifier accepts can hold
            (:func:`~uavmilp.energy.slots_upper`). They differ only where
            floating point sits on the knife edge.

        Returns
        -------
        int
            The slot count, or -1 when not even the round trip fits.
        """
        from .energy import slots_safe, slots_upper  # energy imports nothing of the package

        spare = self.battery - float(self.move[0, j]) - float(self.move[j, 0])
        count = (slots_upper if upper else slots_safe)(spare, float(self.cover[j]), self.battery)
        return max(-1, count)

    def with_changes(self, **changes: Any) -> SlottedInstance:
        """A copy with some fields replaced (validated again)."""
        data = {
            "subareas": self.subareas,
            "horizon": self.horizon,
            "battery": self.battery,
            "cover_energy": self.cover_energy,
            "move_energy": self.move_energy,
            "charge_slots": self.charge_slots,
            "mode": self.mode,
            "max_uavs": self.max_uavs,
            "name": self.name,
        }
        data.update(changes)
        return SlottedInstance(**data)

    def to_dict(self) -> dict[str, Any]:
        """The SPEC §2 JSON mapping, with scalars where every entry is equal."""
        c = self.cover[1:]
        cover: Any = float(c[0]) if np.all(c == c[0]) else [float(v) for v in c]
        off = self.move[~np.eye(self.subareas + 1, dtype=bool)]
        move: Any = float(off[0]) if np.all(off == off[0]) else self.move.tolist()
        out: dict[str, Any] = {
            "format": INSTANCE_FORMAT,
            "name": self.name,
            "subareas": self.subareas,
            "horizon": self.horizon,
            "battery": _num(self.battery),
            "cover_energy": _num(cover) if not isinstance(cover, list) else [_num(v) for v in cover],
            "move_energy": _num(move) if not isinstance(move, list) else [[_num(v) for v in r] for r in move],
            "charge_slots": self.charge_slots,
            "mode": self.mode,
        }
        if self.max_uavs is not None:
            out["max_uavs"] = self.max_uavs
        return out


def uniform_instance(
    subareas: int,
    horizon: int,
    battery: float,
    cover_energy: float = 1.0,
    move_energy: float = 1.0,
    charge_slots: int = 0,
    mode: Mode = "horizon",
    name: str | None = None,
) -> SlottedInstance:
    """A slotted instance where every cover and every move costs the same."""
    n = subareas
    _check_int("subareas", n, minimum=1)
    return SlottedInstance(
        subareas=n,
        horizon=horizon,
        battery=battery,
        cover_energy=(0.0,) + (float(cover_energy),) * n,
        move_energy=tuple(tuple(0.0 if i == j else float(move_energy) for j in range(n + 1)) for i in range(n + 1)),
        charge_slots=charge_slots,
        mode=mode,
        name=name
        or f"uniform-{n}-T{horizon}-E{_num(battery)}-c{_num(cover_energy)}-e{_num(move_energy)}-Tc{charge_slots}",
    )


def instance_from_dict(data: Any) -> SlottedInstance:
    """Parse the SPEC §2 JSON mapping; every flaw names its field and value."""
    if not isinstance(data, dict):
        raise InputError("instance", data, "must be a JSON object")
    unknown = sorted(set(data) - set(_REQUIRED) - set(_OPTIONAL))
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "unknown key")
    for key in _REQUIRED:
        if key not in data:
            raise InputError(key, None, "required key is missing")
    if data["format"] != INSTANCE_FORMAT:
        raise InputError("format", data["format"], f'must be "{INSTANCE_FORMAT}"')
    n = data["subareas"]
    _check_int("subareas", n, minimum=1)
    cover = data["cover_energy"]
    if isinstance(cover, list):
        if len(cover) != n:
            raise InputError("cover_energy", cover, f"a list needs {n} entries, one per subarea")
        for j, v in enumerate(cover, start=1):
            _check_number(f"cover_energy[{j}]", v)
        cover_t = (0.0, *tuple(float(v) for v in cover))
    else:
        _check_number("cover_energy", cover)
        cover_t = (0.0,) + (float(cover),) * n
    move = data["move_energy"]
    if isinstance(move, list):
        if len(move) != n + 1 or not all(isinstance(r, list) and len(r) == n + 1 for r in move):
            raise InputError("move_energy", move, f"a matrix must be {n + 1}x{n + 1} (station and {n} subareas)")
        for i, row in enumerate(move):
            for j, v in enumerate(row):
                _check_number(f"move_energy[{i}][{j}]", v)
        move_t = tuple(tuple(float(v) for v in row) for row in move)
    else:
        _check_number("move_energy", move)
        move_t = tuple(tuple(0.0 if i == j else float(move) for j in range(n + 1)) for i in range(n + 1))
    name = data.get("name", "unnamed")
    if not isinstance(name, str) or not name:
        raise InputError("name", name, "must be a non-empty string")
    _check_number("battery", data["battery"])
    return SlottedInstance(
        subareas=n,
        horizon=data["horizon"],
        battery=float(data["battery"]),
        cover_energy=cover_t,
        move_energy=move_t,
        charge_slots=data["charge_slots"],
        mode=data.get("mode", "horizon"),
        max_uavs=data.get("max_uavs"),
        name=name,
    )


def _check_int(name: str, value: Any, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(name, value, "must be an integer")
    if value < minimum:
        raise InputError(name, value, f"must be >= {minimum}")


def _check_number(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(name, value, "must be a number")
    if not math.isfinite(value):
        raise InputError(name, value, "must be finite")
    if value < 0:
        raise InputError(name, value, "must be >= 0")


def _check_array(name: str, values: np.ndarray, offset: int = 0) -> None:
    """Vectorised finite / non-negative check naming the first bad entry."""
    bad = ~np.isfinite(values) | (values < 0)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "".join(f"[{i + offset}]" for i in idx)
        v = float(values[idx])
        raise InputError(f"{name}{where}", v, "must be finite" if not np.isfinite(v) else "must be >= 0")


def _num(v: Any) -> Any:
    """Write integral floats as ints so files stay readable."""
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v
