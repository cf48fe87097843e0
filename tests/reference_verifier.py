"""A plain reference verifier, written from the rules in docs/formats.md and docs/verifier.md.

It shares no code with ``uavmilp.verify``: it reads a schedule in its file form
(action strings), steps every UAV action by action in plain Python, and answers
only what the tests compare: valid or not, and the fleet. It imports the
instance type and the tolerance constant, nothing else of the package.
"""

from __future__ import annotations

from typing import Any

from uavmilp.energy import REL_TOL
from uavmilp.instance import SlottedInstance


class BadInput(Exception):
    """The schedule does not describe anything in this instance."""


def _parse(text: Any, n: int) -> tuple[str, int, int]:
    if text in ("idle", "charge"):
        return text, 0, 0
    head, _, rest = str(text).partition(":")
    try:
        if head == "cover" and 1 <= int(rest) <= n:
            return "cover", int(rest), int(rest)
        i, j = (int(v) for v in rest.split(">"))
        if head == "move" and 0 <= i <= n and 0 <= j <= n and i != j:
            return "move", i, j
    except ValueError:
        pass
    raise BadInput(text)


def _run(inst: SlottedInstance, state: tuple[int, float, int], row: list[tuple[str, int, int]]) -> tuple[bool, Any]:
    """Step one row; (rules place and charging hold, (end state, charges completed, lowest battery))."""
    loc, bat, owed = state
    ok, done, low = True, 0, bat
    for kind, i, j in row:
        if owed > 0:
            ok &= kind == "charge"
        elif kind == "charge":
            ok = False
        ok &= (loc == 0) if kind in ("idle", "charge") else (loc == i)
        bat -= float(inst.cover[j]) if kind == "cover" else float(inst.move[i][j]) if kind == "move" else 0.0
        low = min(low, bat)
        if kind == "charge" and owed > 0:
            owed -= 1
            if owed == 0:
                bat, done = inst.battery, done + 1
        if kind == "move":
            loc = j
            if j == 0 and inst.charge_slots == 0:
                bat, done = inst.battery, done + 1
            elif j == 0:
                owed = inst.charge_slots
    return ok, ((loc, bat, owed), done, low)


def reference_verify(inst: SlottedInstance, data: dict[str, Any]) -> tuple[bool, int]:
    """(valid, fleet) of a schedule mapping (``Schedule.to_dict()`` form); raises BadInput."""
    n, e_full, tc, tol = inst.subareas, inst.battery, inst.charge_slots, REL_TOL * inst.battery
    periodic = data.get("mode", "horizon") == "periodic"
    rows = [[_parse(a, n) for a in r] for r in data["actions"]]
    if periodic != (inst.mode == "periodic") or not rows or any(len(r) != inst.slots for r in rows):
        raise BadInput("mode or shape")
    m_rows = len(rows)
    if periodic:
        init, succ = data.get("initial"), data.get("successor")
        if not isinstance(init, list) or len(init) != m_rows or sorted(succ or []) != list(range(m_rows)):
            raise BadInput("initial or successor")
        starts = []
        for s in init:
            loc, bat, cd = s["location"], s["battery"], s["charge_done"]
            if not 0 <= loc <= n or not -float("inf") < bat < float("inf") or (cd is not None and cd < 0):
                raise BadInput(s)
            starts.append((loc, float(bat), tc - cd if cd is not None and loc == 0 and cd < tc else 0))
    else:
        starts = [(0, e_full, 0)] * m_rows
    valid = True
    ends = []
    for m in range(m_rows):
        ok, end = _run(inst, starts[m], rows[m])
        valid &= ok
        ends.append(end)
    # Coverage: every subarea exactly once in every required slot.
    needed = range(inst.slots) if periodic else range(1, inst.horizon)
    for t in needed:
        covered = sorted(r[t][1] for r in rows if r[t][0] == "cover")
        valid &= covered == list(range(1, n + 1))
    if not periodic:
        for m in range(m_rows):
            valid &= ends[m][0][0] == 0 and ends[m][2] >= -tol  # home at the end; never below -ε
        return valid, sum(any(k == "move" for k, _, _ in r) for r in rows)
    # Initial states no UAV can be in.
    for s in init:
        valid &= -tol <= s["battery"] <= e_full + tol
        valid &= s["charge_done"] is None or (s["location"] == 0 and s["charge_done"] < tc)
    # Continuity: each row's end state (from its own start) is its successor's start.
    for m in range(m_rows):
        (loc, bat, owed), _, _ = ends[m]
        s = succ[m]
        valid &= loc == starts[s][0] and owed == starts[s][2] and bat - starts[s][1] >= -tol
    fleet, seen = 0, set()
    for first in range(m_rows):
        if first in seen:
            continue
        cycle = [first]
        while succ[cycle[-1]] != first:
            cycle.append(succ[cycle[-1]])
        seen.update(cycle)
        away = any(starts[m][0] != 0 or any(k != "idle" and k != "charge" for k, _, _ in rows[m]) for m in cycle)
        fleet += len(cycle) if away else 0
        charged = any(ends[m][1] for m in cycle)
        uses = any((k == "cover") or (k == "move" and inst.move[i][j] > 0) for m in cycle for k, i, j in rows[m])
        if not charged:
            valid &= not uses  # drain: batteries would run down over the periods
            valid &= all(ends[m][2] >= -tol for m in cycle)
            continue
        # Energy: follow one UAV round the cycle twice; each row starts with the
        # smaller of its stated battery and what the UAV has left.
        bat = starts[cycle[0]][1]
        for m in cycle * 2:
            loc, stated, owed = starts[m]
            _, ((_, bat, _), _, low) = _run(inst, (loc, min(bat, stated), owed), rows[m])
            valid &= low >= -tol
    return valid, fleet
