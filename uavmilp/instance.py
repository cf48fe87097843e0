"""Slotted instances (docs/formats.md): what the solvers and the verifier read.

`SlottedInstance` validates itself when it is built, as PyVRP's ``ProblemData``
does. Parsing a JSON mapping is `instance_from_dict`; reading files lives in
:mod:`uavmilp.io`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .errors import MISSING, InputError
from .limits import (
    DEFAULT_LIMITS,
    ENERGY_MAX,
    ENERGY_MIN,
    ENERGY_REL_MIN,
    MAX_COVER_SLOTS,
    Limits,
    check_int,
    check_keys,
    check_limits,
    check_mode,
    check_real,
    check_shape,
    check_size,
    check_text,
    is_real,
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
        name: a printable name (1 to 256 characters).

    Building one checks every field against the hard limits (docs/limits.md)
    and raises `InputError` naming the first flawed one; numpy integers and
    arrays are accepted where ints and lists go.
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
        n = check_int("subareas", self.subareas, minimum=1)
        ints = {
            "subareas": n,
            "horizon": check_int("horizon", self.horizon, minimum=2),
            "charge_slots": check_int("charge_slots", self.charge_slots, minimum=0),
            "max_uavs": None if self.max_uavs is None else check_int("max_uavs", self.max_uavs, minimum=1),
        }
        battery = _check_battery("battery", self.battery)
        check_mode("mode", self.mode)
        check_text("name", self.name)
        cover = _float_array("cover_energy", self.cover_energy, 1, f"must be {n + 1} numbers (index 0 unused)")
        if cover.shape != (n + 1,):
            raise InputError("cover_energy", self.cover_energy, f"needs {n + 1} entries (index 0 unused)")
        cover[0] = 0.0
        _check_array("cover_energy", cover[1:], offset=1, positive=True)
        _check_range("cover_energy", cover[1:], battery, offset=1, positive=True)
        move = _float_array("move_energy", self.move_energy, 2, f"must be {n + 1}x{n + 1} numbers")
        if move.shape != (n + 1, n + 1):
            raise InputError("move_energy", self.move_energy, f"must be {n + 1}x{n + 1}")
        np.fill_diagonal(move, 0.0)
        _check_array("move_energy", move)
        _check_range("move_energy", move, battery)
        cover.setflags(write=False)
        move.setflags(write=False)
        for key, value in {**ints, "cover_energy": cover, "move_energy": move, "battery": battery}.items():
            object.__setattr__(self, key, value)  # numpy integers become ints, energies read-only arrays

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
    n = check_int("subareas", subareas, minimum=1)
    check_real("cover_energy", cover_energy, 0.0, ENERGY_MAX, exclusive_min=True)
    check_real("move_energy", move_energy, 0.0, ENERGY_MAX)
    if name is not None:
        check_text("name", name)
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
    limits = check_limits(limits)
    if not isinstance(data, dict):
        raise InputError("instance", data, "must be a JSON object")
    check_keys("instance", data, (*_REQUIRED, *_OPTIONAL))
    for key in _REQUIRED:
        if key not in data:
            raise InputError(key, MISSING, "is required")
    if not isinstance(data["format"], str) or data["format"] != INSTANCE_FORMAT:
        raise InputError("format", data["format"], f'must be "{INSTANCE_FORMAT}"')
    n = check_int("subareas", data["subareas"], minimum=1)
    horizon = check_int("horizon", data["horizon"], minimum=2)
    charge_slots = check_int("charge_slots", data["charge_slots"], minimum=0)
    mode = check_mode("mode", data.get("mode", "horizon"))
    max_uavs = data.get("max_uavs")
    if max_uavs is not None:
        check_int("max_uavs", max_uavs, minimum=1)
    battery = _check_battery("battery", data["battery"])
    name = check_text("name", data.get("name", "unnamed"))
    check_shape(n, horizon, charge_slots, mode, limits)  # before anything of size N^2 or T exists
    inst = SlottedInstance(
        subareas=n,
        horizon=horizon,
        battery=battery,
        cover_energy=_cover_from_json(data["cover_energy"], n),
        move_energy=_move_from_json(data["move_energy"], n),
        charge_slots=charge_slots,
        mode=mode,  # type: ignore[arg-type]
        max_uavs=max_uavs,
        name=name,
    )
    check_size(inst, limits)
    return inst


def _cover_from_json(cover: Any, n: int) -> np.ndarray:
    """The file's ``cover_energy`` (one number, or a list of N) as the N+1 array (index 0 unused)."""
    if isinstance(cover, list):
        if len(cover) != n:
            raise InputError("cover_energy", cover, f"a list needs {n} entries, one per subarea")
        return np.concatenate(([0.0], _numbers("cover_energy", cover, start=1, positive=True)))
    return np.full(n + 1, check_real("cover_energy", cover, 0.0, ENERGY_MAX, exclusive_min=True))


def _move_from_json(move: Any, n: int) -> np.ndarray:
    """The file's ``move_energy`` (one number, or the (N+1)x(N+1) matrix) as the matrix."""
    if isinstance(move, list):
        if len(move) != n + 1 or not all(isinstance(r, list) and len(r) == n + 1 for r in move):
            raise InputError("move_energy", move, f"a matrix must be {n + 1}x{n + 1} (station and {n} subareas)")
        return np.array([_numbers(f"move_energy[{i}]", row) for i, row in enumerate(move)])
    return np.full((n + 1, n + 1), check_real("move_energy", move, 0.0, ENERGY_MAX))


def _check_battery(field: str, value: Any) -> float:
    """A battery: a finite number > 0, within [ENERGY_MIN, ENERGY_MAX] (docs/limits.md).

    Parameters
    ----------
    field
        Name of the field, for the error.
    value
        The value.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    InputError
        Naming ``field``, with the rule the value breaks.
    """
    if is_real(value) and value <= 0:  # say the rule (> 0), not the float range's end (>= 1e-300)
        raise InputError(field, value, "must be > 0")
    return check_real(field, value, ENERGY_MIN, ENERGY_MAX)


def _numbers(name: str, values: list[Any], start: int = 0, positive: bool = False) -> np.ndarray:
    """A JSON list of numbers as a float array; names the first entry that is no number.

    The common entries (a float, a small int) take the fast path; anything
    else goes through the full check, which raises for it.
    """
    for k, v in enumerate(values):
        t = type(v)
        if t is float or (t is int and -ENERGY_MAX <= v <= ENERGY_MAX):
            continue
        check_real(f"{name}[{k + start}]", v, 0.0, ENERGY_MAX, exclusive_min=positive)
    return np.array(values, dtype=float)


def _float_array(name: str, values: Any, ndim: int, why: str) -> np.ndarray:
    """``values`` as a new float array of ``ndim`` dimensions; only integer and
    float data are numbers (not strings, bools, objects or complex numbers)."""
    try:
        array = np.asarray(values)
    except (TypeError, ValueError, OverflowError):  # ragged nested lists
        raise InputError(name, values, why) from None
    if array.dtype.kind not in "iuf" or array.ndim != ndim:
        raise InputError(name, values, why)
    return array.astype(float)  # a copy: the caller zeroes unused entries


def _check_array(name: str, values: np.ndarray, offset: int = 0, positive: bool = False) -> None:
    """Vectorised finite / non-negative (``positive``: > 0) check naming the first bad entry."""
    bad = ~np.isfinite(values) | ((values <= 0) if positive else (values < 0))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "".join(f"[{i + offset if k == 0 else i}]" for k, i in enumerate(idx))
        v = float(values[idx])
        raise InputError(f"{name}{where}", v, "must be finite" if not np.isfinite(v) else _SIGN[positive])


_SIGN = {True: "must be > 0", False: "must be >= 0"}

BOUNDARY_SLACK = 2.0**-50
"""Relative slack at the lower end of the energy range (docs/limits.md): a value
that equals ENERGY_REL_MIN·E up to the rounding of the decimal numbers written
(E, the energy and their product each round by at most 2**-53) is on the
boundary, which is inclusive."""


def _check_range(name: str, values: np.ndarray, battery: float, offset: int = 0, positive: bool = False) -> None:
    """Energies are 0 (moves only) or within [ENERGY_REL_MIN * E, ENERGY_MAX], both ends
    inclusive (docs/limits.md): below, a full battery would not change in float64, and
    slot counts such as floor(E / c_j) would pass MAX_COVER_SLOTS and stop being exact integers."""
    low = ENERGY_REL_MIN * battery
    bad = (values > ENERGY_MAX) | ((values > 0) & (values < low * (1 - BOUNDARY_SLACK)))
    if not bad.any():
        return
    idx = tuple(int(i) for i in np.argwhere(bad)[0])
    where = "".join(f"[{i + offset if k == 0 else i}]" for k, i in enumerate(idx))
    v = float(values[idx])
    if v > ENERGY_MAX:
        raise InputError(f"{name}{where}", v, f"must be <= {ENERGY_MAX:g}")
    ratio = battery / v
    shown = f"{ratio:.4g}" if ratio > MAX_COVER_SLOTS * 1.001 else f"{ratio:.17g}"  # never "= 1e15" when above it
    ratio_text = f"battery / {name}{where} = {shown}"
    why = (
        f"must be at least 1e-15 of the battery, {low:.6g}: one charge may cover at most "
        f"{MAX_COVER_SLOTS:.0e} slots ({ratio_text})"
        if positive
        else f"must be 0 or at least 1e-15 of the battery, {low:.6g}: a smaller energy does not change a full battery "
        f"in float64 ({ratio_text})"
    )
    raise InputError(f"{name}{where}", v, why)


def _num(v: Any) -> Any:
    """Write integral floats as ints so files stay readable."""
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v
