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

from .errors import InputError
from .limits import DEFAULT_LIMITS, ENERGY_MAX, Limits, check_int, check_real, check_text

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
        kind = np.asarray(self.kind, dtype=np.int8)
        if kind.ndim != 2:
            raise InputError("actions", kind.shape, "must be a list of rows")
        src = np.asarray(self.src, dtype=np.int32).reshape(kind.shape)
        dst = np.asarray(self.dst, dtype=np.int32).reshape(kind.shape)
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
        raise InputError(where, text, "an action must be a string")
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
    if not isinstance(data, dict):
        raise InputError("schedule", data, "must be a JSON object")
    allowed = {"format", "instance", "actions", "mode", "initial", "successor"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "unknown key")
    if data.get("format") != SCHEDULE_FORMAT:
        raise InputError("format", data.get("format"), f'must be "{SCHEDULE_FORMAT}"')
    rows = data.get("actions")
    if not isinstance(rows, list) or not all(isinstance(r, list) for r in rows):
        raise InputError("actions", rows, "must be a list of lists of actions")
    width = len(rows[0]) if rows else 0
    for m, r in enumerate(rows):
        if len(r) != width:
            raise InputError(f"actions[{m}]", len(r), f"every row needs {width} actions, like row 0")
    if width > limits.max_slots:
        raise InputError("actions", width, f"rows of {width:,} slots exceed {limits.max_slots:,} (Limits.max_slots)")
    if len(rows) * width > limits.max_cells:
        raise InputError(
            "actions",
            f"{len(rows)} rows x {width} slots",
            f"{len(rows) * width:,} actions exceed the limit {limits.max_cells:,} (Limits.max_cells)",
        )
    mode = data.get("mode", "horizon")
    if not isinstance(mode, str) or mode not in ("horizon", "periodic"):
        raise InputError("mode", mode, 'must be "horizon" or "periodic"')
    name = data.get("instance", "unnamed")
    if not isinstance(name, str):
        raise InputError("instance", name, "must be a string")
    if name:  # it is printed: no control characters, no lone surrogates
        check_text("instance", name)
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
    initial = successor = None
    if mode == "periodic":
        initial = tuple(_parse_state(s, f"initial[{m}]") for m, s in enumerate(_list(data, "initial", len(rows))))
        succ = _list(data, "successor", len(rows))
        for k, s in enumerate(succ):
            check_int(f"successor[{k}]", s, minimum=0, maximum=max(0, len(rows) - 1))
        if len(set(succ)) != len(succ):
            raise InputError("successor", succ, "must be a permutation of the row indices 0..M-1")
        successor = tuple(succ)
    return Schedule(codes[:, :, 0].astype(np.int8), codes[:, :, 1], codes[:, :, 2], name, mode, initial, successor)


def _list(data: dict[str, Any], key: str, n: int) -> list[Any]:
    value = data.get(key)
    if not isinstance(value, list) or len(value) != n:
        raise InputError(key, value, f"periodic schedules need a list of {n} entries, one per row")
    return value


def _parse_state(s: Any, where: str) -> UavState:
    if not isinstance(s, dict) or set(s) - {"location", "battery", "charge_done"}:
        raise InputError(where, s, 'must be {"location": l, "battery": b, "charge_done": k or null}')
    loc, bat, done = s.get("location"), s.get("battery"), s.get("charge_done")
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
            return Schedule(np.zeros(shape), np.zeros(shape), np.zeros(shape), instance, mode, **periodic)
        return Schedule(np.stack(self._kind), np.stack(self._src), np.stack(self._dst), instance, mode, **periodic)
