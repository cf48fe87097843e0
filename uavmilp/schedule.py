"""Schedules (docs/formats.md): one action per UAV per slot.

A schedule is stored as three integer arrays, so the verifier and the builders
work on whole rows at once; the strings of the file format (``"cover:3"``,
``"move:0>2"``) exist only at the edges.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import MISSING, InputError
from .limits import (
    DEFAULT_LIMITS,
    ENERGY_MAX,
    MAX_INDEX,
    Limits,
    check_int,
    check_keys,
    check_limits,
    check_mode,
    check_real,
    check_text,
    is_integer,
    is_real,
)

SCHEDULE_FORMAT = "uavmilp-schedule/1"

IDLE, CHARGE, COVER, MOVE = 0, 1, 2, 3
KIND_NAMES = ("idle", "charge", "cover", "move")


@dataclass(frozen=True)
class UavState:
    """A UAV's state at a slot boundary (periodic mode's ``initial``).

    ``charge_done`` counts charge slots done since the last arrival; None when
    the UAV is not charging.
    """

    location: int
    battery: float
    charge_done: int | None = None

    def __post_init__(self) -> None:
        # Types only: the verifier judges the values (a location beyond N, a NaN battery).
        if not is_integer(self.location):
            raise InputError("location", self.location, "must be an integer")
        if not is_real(self.battery):
            raise InputError("battery", self.battery, "must be a number")
        if self.charge_done is not None and not is_integer(self.charge_done):
            raise InputError("charge_done", self.charge_done, "must be an integer or None")


@dataclass(frozen=True)
class Schedule:
    """Actions of M UAVs over S slots.

    The fleet is recomputed from the actions (and, in periodic mode, the initial
    states and successors) whenever a schedule is built, never taken from whoever
    made it, as PyVRP's ``Solution`` recomputes its statistics.

    Attributes:
        kind: (M, S) action kinds: IDLE, CHARGE, COVER or MOVE.
        src: (M, S) the covered subarea (COVER) or the origin (MOVE); else 0.
        dst: (M, S) the destination of a MOVE; else 0.
        instance: name of the instance it was made for.
        mode: "horizon" or "periodic".
        initial: periodic mode, one initial state per row.
        successor: periodic mode, the row each row continues as next period.

    Building one checks the types (docs/limits.md, Python callers): integer
    arrays of one 2-D shape, kinds in 0..3, indices within int32 (never
    wrapped), a mode, a printable name, and sequences of `UavState` and of
    row indices; a flaw raises `InputError` naming the field. Whether the
    actions make sense for an instance is the verifier's to judge.
    """

    kind: np.ndarray
    src: np.ndarray
    dst: np.ndarray
    instance: str = "unnamed"
    mode: str = "horizon"
    initial: tuple[UavState, ...] | None = None
    successor: tuple[int, ...] | None = None
    _fleet: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        kind = _int_array(
            "kind", self.kind, IDLE, MOVE, np.int8, "must be an action kind: 0 idle, 1 charge, 2 cover, 3 move"
        )
        if kind.ndim != 2:
            raise InputError("kind", kind.shape, "must be a 2-D array, one row per UAV")
        src = _int_array("src", self.src, -MAX_INDEX - 1, MAX_INDEX, np.int32)
        dst = _int_array("dst", self.dst, -MAX_INDEX - 1, MAX_INDEX, np.int32)
        for key, a in (("src", src), ("dst", dst)):
            if a.shape != kind.shape:
                raise InputError(key, a.shape, f"must have the shape of kind, {kind.shape}")
        if not isinstance(self.instance, str):
            raise InputError("instance", self.instance, "must be a string (the instance's name)")
        if self.instance:  # it is printed: no control characters, no lone surrogates
            check_text("instance", self.instance)
        check_mode("mode", self.mode)
        if self.initial is not None:
            if not isinstance(self.initial, (tuple, list)) or not all(isinstance(s, UavState) for s in self.initial):
                raise InputError("initial", self.initial, "must be None or a sequence of UavState, one per row")
            object.__setattr__(self, "initial", tuple(self.initial))
        if self.successor is not None:
            if not isinstance(self.successor, (tuple, list)) or not all(is_integer(s) for s in self.successor):
                raise InputError("successor", self.successor, "must be None or a sequence of row indices (integers)")
            object.__setattr__(self, "successor", tuple(int(s) for s in self.successor))
        for a in (kind, src, dst):
            a.setflags(write=False)
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "src", src)
        object.__setattr__(self, "dst", dst)
        object.__setattr__(self, "_fleet", int(self.counted_rows().sum()))

    @property
    def rows(self) -> int:
        return int(self.kind.shape[0])

    @property
    def slots(self) -> int:
        return int(self.kind.shape[1])

    @property
    def fleet(self) -> int:
        """The UAVs the schedule uses (docs/formats.md, Fleet).

        Horizon mode: rows that move at least once. Periodic mode: every row of
        each successor cycle that contains a row ever away from the station (it
        starts away, covers or moves); if the successors are not a permutation,
        every row that is ever away (the verifier rejects such input anyway).
        """
        return self._fleet

    def ever_away(self) -> np.ndarray:
        """Per row: is the UAV ever away from the station? Periodic mode: it starts
        away, covers or moves; horizon mode (every row starts at the station): it moves."""
        moves = np.any(self.kind == MOVE, axis=1)
        if self.mode != "periodic":
            return moves
        away = moves | np.any(self.kind == COVER, axis=1)
        for m, s in enumerate((self.initial or ())[: self.rows]):
            away[m] |= s.location != 0
        return away

    def successor_cycles(self) -> tuple[tuple[int, ...], ...]:
        """Periodic mode: the cycles of the successor permutation, each listed from
        its lowest row in successor order; () when the successors are not a
        permutation of the rows (or in horizon mode)."""
        succ = self.successor
        if self.mode != "periodic" or succ is None or sorted(succ) != list(range(self.rows)):
            return ()
        seen = [False] * self.rows
        cycles = []
        for first in range(self.rows):
            r, cycle = first, []
            while not seen[r]:
                seen[r] = True
                cycle.append(r)
                r = succ[r]
            if cycle:
                cycles.append(tuple(cycle))
        return tuple(cycles)

    def counted_rows(self) -> np.ndarray:
        """Per row: does the fleet count it? (see :attr:`fleet`)"""
        away = self.ever_away()
        cycles = self.successor_cycles()
        if not cycles:
            return away
        # A row that idles this period while its successor chain flies is one of
        # the UAVs taking turns: count whole cycles.
        counted = np.zeros(self.rows, dtype=bool)
        for cycle in cycles:
            idx = list(cycle)
            counted[idx] = away[idx].any()
        return counted

    def without_unused_rows(self) -> Schedule:
        """Drop the rows the fleet does not count (periodic mode: whole successor
        cycles that never leave the station; the successors are renumbered)."""
        keep = self.counted_rows()
        if keep.all():
            return self
        if self.mode != "periodic":
            return Schedule(self.kind[keep], self.src[keep], self.dst[keep], self.instance, self.mode)
        succ, initial = self.successor or (), self.initial or ()
        if not self.successor_cycles() or len(initial) != self.rows:
            return self  # malformed periodic data: nothing to renumber, the verifier will say why
        order = np.nonzero(keep)[0]
        index = {int(m): i for i, m in enumerate(order)}
        return Schedule(
            self.kind[order],
            self.src[order],
            self.dst[order],
            self.instance,
            self.mode,
            tuple(initial[m] for m in order),
            tuple(index[succ[m]] for m in order),
        )

    def action(self, m: int, t: int) -> str:
        return format_action(int(self.kind[m, t]), int(self.src[m, t]), int(self.dst[m, t]))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "format": SCHEDULE_FORMAT,
            "instance": self.instance,
            "actions": [[self.action(m, t) for t in range(self.slots)] for m in range(self.rows)],
        }
        if self.mode == "periodic":
            out["mode"] = "periodic"
            out["initial"] = [
                {"location": s.location, "battery": s.battery, "charge_done": s.charge_done} for s in self.initial or ()
            ]
            out["successor"] = list(self.successor or ())
        return out


def _int_array(
    name: str, values: Any, low: int, high: int, dtype: type[np.integer[Any]], why: str | None = None
) -> np.ndarray:
    """``values`` as a new integer array of ``dtype``, refused (never wrapped) when an
    entry is not an integer in ``low..high``: numpy casts 2**40 to int32 as 0."""
    try:
        array = np.asarray(values)
    except (TypeError, ValueError, OverflowError):  # ragged rows
        raise InputError(name, values, "must be an array of integers") from None
    if array.dtype.kind not in "iu" and not (array.dtype.kind == "f" and array.size == 0):
        raise InputError(name, values, "must be an array of integers")
    if array.size and (array.min() < low or array.max() > high):
        bad = tuple(int(i) for i in np.argwhere((array < low) | (array > high))[0])
        where = "".join(f"[{i}]" for i in bad)
        raise InputError(f"{name}{where}", int(array[bad]), why or f"must be an integer in {low:,}..{high:,}")
    return array.astype(dtype)


def format_action(kind: int, src: int, dst: int) -> str:
    if kind == COVER:
        return f"cover:{src}"
    if kind == MOVE:
        return f"move:{src}>{dst}"
    return KIND_NAMES[kind]


# The one spelling of each action (docs/formats.md): plain ASCII decimal indices with no
# sign, space, underscore or leading zero, at most 9 digits (they must fit the
# schedule's int32 arrays). Python's int() would accept " 1", "+1", "1_0" and
# non-ASCII digits such as "١".
_INDEX = r"(0|[1-9][0-9]{0,8})"
_ACTION = re.compile(rf"cover:{_INDEX}|move:{_INDEX}>{_INDEX}", re.ASCII)
_SPELLING = 'must be exactly "idle", "charge", "cover:j" or "move:i>j" (j, i plain decimal, no leading zeros)'


def parse_action(text: Any, where: str) -> tuple[int, int, int]:
    """Parse one action string of the file format, spelled exactly.

    Parameters
    ----------
    text
        The action as parsed from JSON.
    where
        Its place ("actions[m][t]"), for the error.

    Returns
    -------
    tuple of int
        (kind, src, dst) as stored by `Schedule`.

    Raises
    ------
    InputError
        Naming ``where`` and the text when it is not an action spelled exactly
        as docs/formats.md writes it: "cover:0" (no subarea 0) and "move:i>i" (no
        move) are refused too, as is an index of more than 9 digits.
    """
    if not isinstance(text, str):
        raise InputError(where, text, 'must be a string, an action such as "idle" or "cover:1"')
    if text == "idle":
        return IDLE, 0, 0
    if text == "charge":
        return CHARGE, 0, 0
    match = _ACTION.fullmatch(text)
    if match is None:
        raise InputError(where, text, _SPELLING)
    cover, i, j = match.groups()
    if cover is not None:
        if cover == "0":
            raise InputError(where, text, "cover:j needs a subarea j >= 1 (0 is the station)")
        return COVER, int(cover), 0
    if i == j:
        raise InputError(where, text, "move:i>j needs two different locations")
    return MOVE, int(i), int(j)


def schedule_from_dict(data: Any, limits: Limits = DEFAULT_LIMITS) -> Schedule:
    """Parse the docs/formats.md schedule mapping.

    Parameters
    ----------
    data
        The mapping, as parsed from JSON.
    limits
        Policy limits: at most ``max_slots`` slots per row and ``max_cells``
        actions in all (docs/limits.md).

    Returns
    -------
    Schedule
        The parsed schedule (its rules are the verifier's to check).

    Raises
    ------
    InputError
        Naming the first flawed field and its value.
    """
    limits = check_limits(limits)
    if not isinstance(data, dict):
        raise InputError("schedule", data, "must be a JSON object")
    check_keys("schedule", data, ("format", "instance", "actions", "mode", "initial", "successor"))
    fmt = data.get("format", MISSING)
    if fmt is MISSING:
        raise InputError("format", MISSING, f'is required ("{SCHEDULE_FORMAT}")')
    if not isinstance(fmt, str) or fmt != SCHEDULE_FORMAT:
        raise InputError("format", fmt, f'must be "{SCHEDULE_FORMAT}"')
    rows = _action_rows(data.get("actions", MISSING), limits)
    mode = check_mode("mode", data.get("mode", "horizon"))
    name = data.get("instance", "unnamed")
    if not isinstance(name, str):
        raise InputError("instance", name, "must be a string")
    if name:  # it is printed: no control characters, no lone surrogates
        check_text("instance", name)
    codes = _action_codes(rows)
    initial = successor = None
    if mode == "periodic":
        initial = tuple(_parse_state(s, f"initial[{m}]") for m, s in enumerate(_list(data, "initial", len(rows))))
        successor = _parse_successor(_list(data, "successor", len(rows)))
    return Schedule(codes[:, :, 0].astype(np.int8), codes[:, :, 1], codes[:, :, 2], name, mode, initial, successor)


def _action_rows(rows: Any, limits: Limits) -> list[list[Any]]:
    """The ``actions`` rows, checked for shape and size before any action is parsed."""
    if rows is MISSING:
        raise InputError("actions", MISSING, "is required (a list of rows of actions)")
    if not isinstance(rows, list) or not all(isinstance(r, list) for r in rows):
        raise InputError("actions", rows, "must be a list of lists of actions")
    width = len(rows[0]) if rows else 0
    for m, r in enumerate(rows):
        if len(r) != width:
            raise InputError(f"actions[{m}]", len(r), f"must have {width} actions, as row 0 has")
    if width > limits.max_slots:
        raise InputError(
            "actions", width, f"rows of {width:,} slots exceed the limit of {limits.max_slots:,} (Limits.max_slots)"
        )
    if len(rows) * width > limits.max_cells:
        raise InputError(
            "actions",
            f"{len(rows)} rows x {width} slots",
            f"{len(rows) * width:,} actions exceed the limit {limits.max_cells:,} (Limits.max_cells)",
        )
    return rows


def _action_codes(rows: list[list[Any]]) -> np.ndarray:
    """(M, S, 3) kind, src and dst of every action string."""
    width = len(rows[0]) if rows else 0
    codes = np.zeros((len(rows), width, 3), dtype=np.int32)
    seen: dict[str, tuple[int, int, int]] = {}  # a schedule spells few distinct actions
    for m, r in enumerate(rows):
        row = []
        for t, a in enumerate(r):
            code = seen.get(a) if isinstance(a, str) else None
            if code is None:
                code = parse_action(a, f"actions[{m}][{t}]")
                seen[a] = code
            row.append(code)
        if row:
            codes[m] = row
    return codes


def _list(data: dict[str, Any], key: str, n: int) -> list[Any]:
    value = data.get(key, MISSING)
    if value is MISSING:
        raise InputError(key, MISSING, f"is required in a periodic schedule (a list of {n} entries, one per row)")
    if not isinstance(value, list) or len(value) != n:
        raise InputError(key, value, f"must be a list of {n} entries, one per row")
    return value


def _parse_successor(succ: list[Any]) -> tuple[int, ...]:
    for k, s in enumerate(succ):
        check_int(f"successor[{k}]", s, minimum=0, maximum=max(0, len(succ) - 1))
    if len(set(succ)) != len(succ):
        raise InputError("successor", succ, "must be a permutation of the row indices 0..M-1")
    return tuple(succ)


_STATE_KEYS = ("location", "battery", "charge_done")


def _parse_state(s: Any, where: str) -> UavState:
    if not isinstance(s, dict) or not all(isinstance(k, str) and k in _STATE_KEYS for k in s):
        raise InputError(where, s, 'must be {"location": l, "battery": b, "charge_done": k or null}')
    loc, bat, done = s.get("location", MISSING), s.get("battery", MISSING), s.get("charge_done")
    for key, value in (("location", loc), ("battery", bat)):
        if value is MISSING:
            raise InputError(f"{where}.{key}", MISSING, "is required")
    location = check_int(f"{where}.location", loc, minimum=0)
    # any finite number: a UAV may sit at -eps, and the verifier's `initial` rule judges the value
    battery = check_real(f"{where}.battery", bat, -ENERGY_MAX, ENERGY_MAX)
    charge_done = None if done is None else check_int(f"{where}.charge_done", done, minimum=0)
    return UavState(location, battery, charge_done)


class ScheduleBuilder:
    """Mutable row-by-row construction used by heuristics and decoders."""

    def __init__(self, slots: int) -> None:
        self.slots = slots
        self._kind: list[np.ndarray] = []
        self._src: list[np.ndarray] = []
        self._dst: list[np.ndarray] = []

    def new_row(self) -> int:
        self._kind.append(np.zeros(self.slots, dtype=np.int8))
        self._src.append(np.zeros(self.slots, dtype=np.int32))
        self._dst.append(np.zeros(self.slots, dtype=np.int32))
        return len(self._kind) - 1

    @property
    def rows(self) -> int:
        return len(self._kind)

    def move(self, m: int, t: int, i: int, j: int) -> None:
        self._kind[m][t], self._src[m][t], self._dst[m][t] = MOVE, i, j

    def cover(self, m: int, t0: int, t1: int, j: int) -> None:
        """Cover j in slots t0..t1-1."""
        self._kind[m][t0:t1] = COVER
        self._src[m][t0:t1] = j

    def charge(self, m: int, t0: int, t1: int) -> None:
        self._kind[m][t0:t1] = CHARGE

    def build(self, instance: str, mode: str = "horizon", **periodic: Any) -> Schedule:
        if not self._kind:
            shape = (0, self.slots)
            empty = np.zeros(shape, dtype=np.int8)
            return Schedule(empty, empty, empty, instance, mode, **periodic)
        return Schedule(np.stack(self._kind), np.stack(self._src), np.stack(self._dst), instance, mode, **periodic)
