"""What input is accepted: sane ranges for every number, and a size guard.

Two kinds of limit live here (docs/limits.md explains both to users):

* **Hard limits** (module constants). Beyond them the arithmetic itself breaks:
  indices must fit the int32 arrays of a schedule, energies must stay far from
  float64 overflow and underflow, and slot counts derived from energies must
  be exact integers in float64. They cannot be raised.
* **Policy limits** (the fields of `Limits`). How much memory and time one run
  may take. `DEFAULT_LIMITS` suits a laptop; a caller with more memory passes
  its own ``Limits(...)`` to the readers (`uavmilp.io.read_instance`, ...).

The size guard estimates what an instance needs *before* anything big is
allocated and refuses it with an `InputError` that names the field to change,
the estimate and the limit.
"""

from __future__ import annotations

import json
import math
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from .instance import SlottedInstance

MAX_INDEX = 2**31 - 1
"""Largest subarea count, horizon, charge slots or fleet: schedules store locations in int32."""

ENERGY_MAX = 1e15
"""Largest energy (any unit): far below float64 overflow and HiGHS's infinity (1e20)."""

ENERGY_MIN = 1e-300
"""Smallest positive battery (float64's normal range); energies below are underflow."""

ENERGY_REL_MIN = 1e-15
"""Smallest positive cover or move energy, relative to the battery: anything
smaller does not change a full battery in float64 (a move may also cost 0)."""

MAX_COVER_SLOTS = 1e15
"""Largest battery / cover_energy: slot counts stay exact integers in float64 (< 2**53)."""

NAME_MAX = 256
"""Longest name (instance or schedule), in characters."""

PERIODIC_RUN_PERIODS = 14
"""Periodic schedules are cut out of a horizon run of 14 periods (uavmilp.heuristics.periodic:
``max_periods`` 12 plus 2), so a period of P slots costs about 14·P simulated slots."""

BYTES_PER_CELL = 24
"""Measured peak memory per schedule cell (one UAV, one slot): the builders'
int8/int32 rows plus the verifier's temporaries."""

SECONDS_PER_SLOT = 4e-5
SECONDS_PER_CELL = 1e-7
"""Measured run time of the heuristics plus the verifier (2 cores, 2024): per simulated
slot (Python loops over slots) and per cell (numpy work over rows)."""


@dataclass(frozen=True)
class Limits:
    """Policy limits of the size guard; every one can be raised.

    Parameters
    ----------
    max_file_bytes
        Largest instance or schedule file read, in bytes (default 32 MiB).
        Parsing JSON takes up to about 25 times the file's size in memory
        (a file of empty lists); a 2,000-subarea move matrix is about 20 MB.
    max_subareas
        Largest N (default 2,000): the move matrix has (N+1)^2 entries,
        4 million (32 MB per copy) at the default.
    max_slots
        Most slots the methods simulate (default 200,000): T+1 in horizon
        mode, 14·P+2 in periodic mode, plus the charge slots Tc. The
        heuristics and the verifier take about 40 µs per slot.
    max_cells
        Most schedule cells (UAV rows x simulated slots, estimated before
        solving; default 20 million, about 480 MB).

    Raises
    ------
    InputError
        When a limit is not an integer >= 1.
    """

    max_file_bytes: int = 32 * 2**20
    max_subareas: int = 2_000
    max_slots: int = 200_000
    max_cells: int = 20_000_000

    def __post_init__(self) -> None:
        for f in fields(self):
            check_int(f"limits.{f.name}", getattr(self, f.name), minimum=1, maximum=2**62)


@dataclass(frozen=True)
class SizeEstimate:
    """What an instance needs, estimated before any method runs.

    Attributes
    ----------
    subareas
        N.
    slots
        Slots of one schedule row: T+1 (horizon) or P (periodic).
    run_slots
        Slots the methods simulate: T+1, or 14·P+2 in periodic mode.
    timeline_slots
        ``run_slots`` plus the charge slots (the heuristics' timelines).
    matrix_entries
        (N+1)^2, the move matrix.
    rows
        Estimated schedule rows (UAVs): direct relief of every subarea, a
        bound on every heuristic's schedule.
    cells
        The largest of the registered heuristics' own estimates
        (``Heuristic.estimate_cells``: schedule cells plus their tables).
    """

    subareas: int
    slots: int
    run_slots: int
    timeline_slots: int
    matrix_entries: int
    rows: int
    cells: int

    @property
    def memory_bytes(self) -> int:
        """Rough peak memory of a heuristic run with verification."""
        return self.cells * BYTES_PER_CELL + self.matrix_entries * 8 * 4

    @property
    def seconds(self) -> float:
        """Rough run time of one heuristic with verification (not the MILP)."""
        return self.timeline_slots * SECONDS_PER_SLOT + self.cells * SECONDS_PER_CELL


# -- scalar checks shared by the parsers ----------------------------------------


def check_int(field: str, value: Any, minimum: int, maximum: int = MAX_INDEX) -> int:
    """An integer (not a bool, not a float such as ``5.0``) in ``[minimum, maximum]``.

    A numpy integer is an integer too (Python callers index with them).

    Parameters
    ----------
    field
        Name of the field, for the error.
    value
        The value as parsed from JSON.
    minimum, maximum
        The inclusive range.

    Returns
    -------
    int
        ``value``.

    Raises
    ------
    InputError
        Naming ``field`` and ``value`` when it is not such an integer.
    """
    if not is_integer(value):
        raise InputError(field, value, "must be an integer")
    if value < minimum:
        raise InputError(field, value, f"must be >= {minimum}")
    if value > maximum:
        raise InputError(field, value, f"must be <= {maximum}")
    return int(value)


def check_real(field: str, value: Any, minimum: float, maximum: float, *, exclusive_min: bool = False) -> float:
    """A finite number (int or float, not a bool) in the given range, as a float.

    Integers are compared before they are converted, so a 400-digit integer is
    refused as out of range instead of overflowing.

    Parameters
    ----------
    field
        Name of the field, for the error.
    value
        The value as parsed from JSON.
    minimum, maximum
        The range; ``minimum`` is excluded when ``exclusive_min``.
    exclusive_min
        Require ``value > minimum`` instead of ``>=``.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    InputError
        Naming ``field`` and ``value`` when it is not such a number.
    """
    if not is_real(value):
        raise InputError(field, value, "must be a number")
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        raise InputError(field, value, "must be finite")
    if value < minimum or (exclusive_min and value == minimum):
        raise InputError(field, value, f"must be {'>' if exclusive_min else '>='} {minimum:g}")
    if value > maximum:
        raise InputError(field, value, f"must be <= {maximum:g}")
    return float(value)


def is_integer(value: Any) -> bool:
    """An int or a numpy integer, not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def is_real(value: Any) -> bool:
    """An int, a float or a numpy integer or float, not a bool."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def check_keys(field: str, data: Mapping[Any, Any], allowed: Any, prefix: str = "") -> None:
    """Refuse a key that is not a string, or not one of ``allowed``.

    Parameters
    ----------
    field
        Name of the mapping, for a key that is not a string.
    data
        The mapping.
    allowed
        The known keys (any container of str).
    prefix
        Put before an unknown key in the error's field (``"radio."``).

    Raises
    ------
    InputError
        Naming the first odd key: ``field`` for a key that is not a string
        (only Python callers can make one), else ``prefix + key``.
    """
    odd = [k for k in data if not isinstance(k, str)]
    if odd:
        raise InputError(field, odd[0], "has a key that is not a string")
    unknown = sorted(k for k in data if k not in allowed)
    if unknown:
        key = unknown[0]
        shown = key if key.isprintable() and key else json.dumps(key)  # "" or control characters: quoted, escaped
        raise InputError(prefix + shown, data[key], "is not a known key (docs/formats.md lists the keys)")


MODES = ("horizon", "periodic")


def check_mode(field: str, value: Any) -> str:
    """``"horizon"`` or ``"periodic"``.

    Raises
    ------
    InputError
        Naming ``field`` when ``value`` is anything else.
    """
    if not isinstance(value, str) or value not in MODES:
        raise InputError(field, value, 'must be "horizon" or "periodic"')
    return value


def check_limits(limits: Any) -> Limits:
    """``limits`` itself, when it is a `Limits`.

    Raises
    ------
    InputError
        Naming ``limits`` when it is anything else (a dict, None ...).
    """
    if not isinstance(limits, Limits):
        raise InputError("limits", limits, "must be a uavmilp.Limits (for example Limits(max_slots=10**6))")
    return limits


def check_text(field: str, value: Any, max_length: int = NAME_MAX) -> str:
    """A non-empty printable string: no control characters, no lone surrogates.

    A lone surrogate (JSON ``"\\ud800"``) cannot be printed to a UTF-8 stdout,
    and control characters garble a terminal, so names carry neither.

    Parameters
    ----------
    field
        Name of the field, for the error.
    value
        The value as parsed from JSON.
    max_length
        Most characters allowed.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    InputError
        Naming ``field`` and ``value`` when it is not such a string.
    """
    if not isinstance(value, str) or not value:
        raise InputError(field, value, "must be a non-empty string")
    if len(value) > max_length:
        raise InputError(field, value, f"must be at most {max_length} characters (has {len(value)})")
    for ch in value:
        if unicodedata.category(ch) in ("Cc", "Cs"):
            raise InputError(field, value, f"must not contain the control or surrogate character U+{ord(ch):04X}")
    return value


# -- the size guard ---------------------------------------------------------------

DEFAULT_LIMITS = Limits()
"""The default policy limits (docs/limits.md)."""


def run_slots(horizon: int, mode: str) -> int:
    """Slots the methods simulate: T+1 (horizon), or 14·P+2 (periodic, see `PERIODIC_RUN_PERIODS`)."""
    return horizon + 1 if mode == "horizon" else PERIODIC_RUN_PERIODS * horizon + 2


Renames = Mapping[str, tuple[str, Any]]
"""Slotted field -> (the field and value to report instead): a physical instance
says ``duration_min`` (in minutes) where a slotted one says ``horizon`` (in slots)."""


def check_shape(
    subareas: int,
    horizon: int,
    charge_slots: int,
    mode: str,
    limits: Limits = DEFAULT_LIMITS,
    renames: Renames | None = None,
) -> None:
    """The part of the size guard that needs no energies: run it before allocating.

    Parameters
    ----------
    subareas, horizon, charge_slots, mode
        N, T (or P), Tc and the mode, already checked to be integers / a mode.
    limits
        The policy limits.
    renames
        The fields (and values) to report instead of the slotted ones.

    Raises
    ------
    InputError
        Naming the field, the estimate and the limit.
    """
    if subareas > limits.max_subareas:
        entries = (subareas + 1) ** 2
        raise _refuse(
            renames,
            "subareas",
            subareas,
            f"{subareas:,} subareas need a move matrix of {entries:,} entries ({_bytes(entries * 8)} per copy); "
            f"the limit is {limits.max_subareas:,} subareas (raise it with --max-subareas, or Limits.max_subareas)",
        )
    run = run_slots(horizon, mode)
    timeline = run + charge_slots
    if timeline <= limits.max_slots:
        return
    if charge_slots > run:
        raise _refuse(
            renames,
            "charge_slots",
            charge_slots,
            f"{charge_slots:,} charge slots against {run:,} slots to simulate: the heuristics keep timelines of "
            f"{timeline:,} slots ({_bytes(timeline * 8)} each); the limit is {limits.max_slots:,} slots "
            "(raise it with --max-slots, or Limits.max_slots)",
        )
    periods = "" if mode == "horizon" else f" ({PERIODIC_RUN_PERIODS} periods of {horizon:,})"
    raise _refuse(
        renames,
        "horizon",
        horizon,
        f"the methods would simulate {run:,} slots{periods}, plus {charge_slots:,} charge slots: {timeline:,} "
        f"(about {_duration(run * SECONDS_PER_SLOT)}); the limit is {limits.max_slots:,} slots "
        "(raise it with --max-slots, or Limits.max_slots)",
    )


def estimate_size(instance: SlottedInstance) -> SizeEstimate:
    """Estimate the schedule rows and cells the heuristics need on ``instance``.

    Each registered heuristic declares its own need
    (`uavmilp.heuristics.base.Heuristic.estimate_cells`: its schedule cells
    plus any table it builds); ``cells`` is the largest. ``rows`` is the
    direct-relief row count that bounds every heuristic's schedule
    (`uavmilp.heuristics.size.relief_rows`).

    Parameters
    ----------
    instance
        A validated slotted instance.

    Returns
    -------
    SizeEstimate
        The estimate.
    """
    return _estimate(instance)[0]


def _estimate(instance: SlottedInstance) -> tuple[SizeEstimate, str]:
    """The estimate and the name of the heuristic that needs the most cells."""
    from .heuristics import size  # in the function: the heuristics import the readers, which import this module

    n, tc = instance.subareas, instance.charge_slots
    run = run_slots(instance.horizon, instance.mode)
    name, cells = size.heaviest(instance)
    rows = size.relief_rows(instance, run)
    return SizeEstimate(n, instance.slots, run, run + tc, (n + 1) ** 2, rows, cells), name


def check_size(
    instance: SlottedInstance, limits: Limits = DEFAULT_LIMITS, renames: Renames | None = None
) -> SizeEstimate:
    """The whole size guard: refuse an instance the methods could not run within ``limits``.

    Parameters
    ----------
    instance
        A validated slotted instance.
    limits
        The policy limits.
    renames
        The fields (and values) to report instead of the slotted ones.

    Returns
    -------
    SizeEstimate
        The estimate, when it fits.

    Raises
    ------
    InputError
        Naming the field, the estimate and the limit.
    """
    check_shape(instance.subareas, instance.horizon, instance.charge_slots, instance.mode, limits, renames)
    est, heaviest = _estimate(instance)
    if est.cells <= limits.max_cells:
        return est
    schedule_cells = est.rows * est.run_slots
    if est.cells - schedule_cells > schedule_cells:  # mostly tables, and their size grows with the dwell
        key, value = "battery", instance.battery
        why = f"one battery covers so many slots that the {heaviest} heuristic (its schedule and the tables it builds)"
    else:
        key, value = "horizon", instance.horizon
        why = f"about {est.rows:,} UAV rows x {est.run_slots:,} slots"
    raise _refuse(
        renames,
        key,
        value,
        f"{why} needs about {est.cells:,} schedule cells ({_bytes(est.memory_bytes)}); "
        f"the limit is {limits.max_cells:,} cells (raise it with --max-cells, or Limits.max_cells)",
    )


def _refuse(renames: Renames | None, key: str, value: Any, why: str) -> InputError:
    """The error for slotted field ``key``, named as the user wrote it."""
    if renames and key in renames:
        key, value = renames[key]
    return InputError(key, value, why)


def _bytes(n: float) -> str:
    for unit, size in (("EiB", 2**60), ("PiB", 2**50), ("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"~{n / size:,.1f} {unit}" if n < 1024 * size else f"~{n:.2g} bytes"  # beyond 1024 EiB
    return f"~{n / 2**10:,.0f} KiB"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 3e7:
        return f"{seconds / 3600:,.0f} h"
    return f"{seconds / 3.15e7:.3g} years"


__all__ = [
    "DEFAULT_LIMITS",
    "ENERGY_MAX",
    "ENERGY_MIN",
    "ENERGY_REL_MIN",
    "MAX_COVER_SLOTS",
    "MAX_INDEX",
    "NAME_MAX",
    "Limits",
    "SizeEstimate",
    "check_int",
    "check_keys",
    "check_limits",
    "check_mode",
    "check_real",
    "check_shape",
    "check_size",
    "check_text",
    "estimate_size",
    "is_integer",
    "is_real",
    "run_slots",
]
