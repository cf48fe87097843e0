"""Slotted instances (docs/formats.md): what the solvers and the verifier read.

`SlottedInstance` validates itself when it is built, as PyVRP's ``ProblemData``
does. Parsing a JSON mapping is `instance_from_dict`; reading files lives in
:mod:`uavmilp.io`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .errors import InputError
from .limits import (
    DEFAULT_LIMITS,
    ENERGY_MAX,
    ENERGY_MIN,
    ENERGY_REL_MIN,
    Limits,
    check_int,
    check_real,
    check_shape,
    check_size,
    check_text,
)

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
        # Hard limits only (docs/limits.md); the policy size guard runs in the parsers.
        n = self.subareas
        _check_int("subareas", n, minimum=1)
        _check_int("horizon", self.horizon, minimum=2)
        _check_number("battery", self.battery)
        if self.battery <= 0:
            raise InputError("battery", self.battery, "must be > 0")
        check_real("battery", self.battery, ENERGY_MIN, ENERGY_MAX)
        _check_int("charge_slots", self.charge_slots, minimum=0)
        if not isinstance(self.mode, str) or self.mode not in ("horizon", "periodic"):
            raise InputError("mode", self.mode, 'must be "horizon" or "periodic"')
        if self.max_uavs is not None:
            _check_int("max_uavs", self.max_uavs, minimum=1)
        cover = _float_array("cover_energy", self.cover_energy, "must be numbers").reshape(-1)
        if cover.shape != (n + 1,):
            raise InputError("cover_energy", self.cover_energy, f"needs {n + 1} entries (index 0 unused)")
        cover[0] = 0.0
        _check_array("cover_energy", cover, offset=0)
        if (cover[1:] <= 0).any():
            j = int(np.argmax(cover[1:] <= 0)) + 1
            raise InputError(f"cover_energy[{j}]", float(cover[j]), "must be > 0")
        _check_range("cover_energy", cover[1:], self.battery, offset=1)
        move = _float_array("move_energy", self.move_energy, f"must be {n + 1}x{n + 1} numbers")
        if move.shape != (n + 1, n + 1):
            raise InputError("move_energy", self.move_energy, f"must be {n + 1}x{n + 1}")
        np.fill_diagonal(move, 0.0)
        _check_array("move_energy", move)
        _check_range("move_energy", move, self.battery)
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
        energy tolerance ε of the energy rule of docs/formats.md (:mod:`uavmilp.energy`).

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
        """The JSON mapping of docs/formats.md, with scalars where every entry is equal."""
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
    """A slotted instance where every cover and every move costs the same.

    Parameters
    ----------
    subareas, horizon, battery, cover_energy, move_energy, charge_slots, mode
        The fields of docs/formats.md, with scalar energies.
    name
        The name; by default one that spells out the parameters.

    Returns
    -------
    SlottedInstance
        The validated instance (hard limits only; no size guard).

    Raises
    ------
    InputError
        Naming the first flawed field.
    """
    n = subareas
    _check_int("subareas", n, minimum=1)
    _check_number("cover_energy", cover_energy)
    _check_number("move_energy", move_energy)
    return SlottedInstance(
        subareas=n,
        horizon=horizon,
        battery=battery,
        cover_energy=np.full(n + 1, float(cover_energy)),  # index 0 and the diagonal are zeroed on validation
        move_energy=np.full((n + 1, n + 1), float(move_energy)),
        charge_slots=charge_slots,
        mode=mode,
        name=name
        or f"uniform-{n}-T{horizon}-E{_num(battery)}-c{_num(cover_energy)}-e{_num(move_energy)}-Tc{charge_slots}",
    )


def instance_from_dict(data: Any, limits: Limits = DEFAULT_LIMITS) -> SlottedInstance:
    """Parse the JSON mapping of docs/formats.md; every flaw names its field and value.

    Integers are checked first and the size guard's shape part runs before the
    move matrix is built, so a 200-byte file cannot make the parser allocate
    gigabytes; the whole guard (`uavmilp.limits.check_size`) runs on the result.

    Parameters
    ----------
    data
        The mapping, as parsed from JSON.
    limits
        Policy limits of the size guard (docs/limits.md).

    Returns
    -------
    SlottedInstance
        The validated instance.

    Raises
    ------
    InputError
        Naming the first flawed field and its value, or the field to change
        when the instance exceeds ``limits``.
    """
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
    n = _check_int("subareas", data["subareas"], minimum=1)
    horizon = _check_int("horizon", data["horizon"], minimum=2)
    charge_slots = _check_int("charge_slots", data["charge_slots"], minimum=0)
    mode = data.get("mode", "horizon")
    if not isinstance(mode, str) or mode not in ("horizon", "periodic"):
        raise InputError("mode", mode, 'must be "horizon" or "periodic"')
    max_uavs = data.get("max_uavs")
    if max_uavs is not None:
        _check_int("max_uavs", max_uavs, minimum=1)
    battery = data["battery"]
    _check_number("battery", battery)
    name = check_text("name", data.get("name", "unnamed"))
    check_shape(n, horizon, charge_slots, mode, limits)  # before anything of size N^2 or T exists
    cover = data["cover_energy"]
    if isinstance(cover, list):
        if len(cover) != n:
            raise InputError("cover_energy", cover, f"a list needs {n} entries, one per subarea")
        cover_a = np.concatenate(([0.0], _numbers("cover_energy", cover, start=1)))
    else:
        _check_number("cover_energy", cover)
        cover_a = np.full(n + 1, float(cover))
    move = data["move_energy"]
    if isinstance(move, list):
        if len(move) != n + 1 or not all(isinstance(r, list) and len(r) == n + 1 for r in move):
            raise InputError("move_energy", move, f"a matrix must be {n + 1}x{n + 1} (station and {n} subareas)")
        move_a = np.array([_numbers(f"move_energy[{i}]", row) for i, row in enumerate(move)])
    else:
        _check_number("move_energy", move)
        move_a = np.full((n + 1, n + 1), float(move))
    inst = SlottedInstance(
        subareas=n,
        horizon=horizon,
        battery=float(battery),
        cover_energy=cover_a,
        move_energy=move_a,
        charge_slots=charge_slots,
        mode=mode,  # type: ignore[arg-type]
        max_uavs=max_uavs,
        name=name,
    )
    check_size(inst, limits)
    return inst


def _check_int(name: str, value: Any, minimum: int) -> int:
    return check_int(name, value, minimum)


def _check_number(name: str, value: Any) -> None:
    """A finite number >= 0 and <= ENERGY_MAX (its lower range is checked on the array)."""
    check_real(name, value, 0.0, ENERGY_MAX)


def _numbers(name: str, values: list[Any], start: int = 0) -> np.ndarray:
    """A JSON list of numbers as a float array; names the first entry that is no number.

    The common entries (a float, a small int) take the fast path; anything
    else goes through the full check, which raises for it.
    """
    for k, v in enumerate(values):
        t = type(v)
        if t is float or (t is int and -ENERGY_MAX <= v <= ENERGY_MAX):
            continue
        _check_number(f"{name}[{k + start}]", v)
    return np.array(values, dtype=float)


def _float_array(name: str, values: Any, why: str) -> np.ndarray:
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(name, values, why) from None


def _check_array(name: str, values: np.ndarray, offset: int = 0) -> None:
    """Vectorised finite / non-negative check naming the first bad entry."""
    bad = ~np.isfinite(values) | (values < 0)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "".join(f"[{i + offset}]" for i in idx)
        v = float(values[idx])
        raise InputError(f"{name}{where}", v, "must be finite" if not np.isfinite(v) else "must be >= 0")


def _check_range(name: str, values: np.ndarray, battery: float, offset: int = 0) -> None:
    """Energies are 0 or within [ENERGY_REL_MIN * E, ENERGY_MAX] (docs/limits.md): below, a full
    battery would not change in float64, and slot counts such as floor(E / c_j) would pass
    1e15 and stop being exact integers."""
    low = ENERGY_REL_MIN * battery
    bad = (values > ENERGY_MAX) | ((values > 0) & (values < low))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "".join(f"[{i + offset}]" for i in idx)
        raise InputError(
            f"{name}{where}",
            float(values[idx]),
            f"must be 0 or between {low:g} (1e-15 of the battery: one charge may last at most 1e15 slots) "
            f"and {ENERGY_MAX:g}",
        )


def _num(v: Any) -> Any:
    """Write integral floats as ints so files stay readable."""
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v
