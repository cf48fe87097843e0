"""The schedule verifier (docs/formats.md). It imports no solver.

It replays every UAV slot by slot, vectorised over UAVs, and collects every
violation as (rule, UAV, slot, message) instead of stopping at the first.
The fleet is recomputed from the schedule (:attr:`Schedule.fleet`), never taken
from whoever made it. docs/verifier.md states each rule with an example.

Input error or violation
------------------------
:func:`verify` raises :class:`~uavmilp.errors.InputError` (the CLI's exit 2),
naming the field, when the schedule does not describe anything in this
instance:

* its mode is not the instance's; it has no rows; its rows do not have the
  instance's number of slots (T + 1, or P);
* an action names a subarea or a move the instance does not have
  (``cover:j`` with j outside 1..N, ``move:i>j`` with i or j outside 0..N or
  i = j), field ``actions[m][t]``;
* periodic mode: ``initial`` or ``successor`` is missing or not one per row,
  ``successor`` is not a permutation of the rows, an initial location is
  outside 0..N, an initial battery is not finite, a ``charge_done`` is
  negative;
* ``instance`` is no instance or ``schedule`` no `Schedule` (fields
  ``instance``, ``schedule``). A physical instance is discretized first.

A well-formed schedule is checked against every rule and each broken rule is a
:class:`Violation` (the CLI's exit 1): ``start``, ``place``, ``coverage``,
``end``, ``energy``, ``charging``, and in periodic mode ``initial`` (a stated
state no UAV can be in: battery above E + ε or below -ε, ``charge_done``
away from the station or not below Tc), ``continuity`` and ``drain``.

Energy is compared with the one tolerance ε = 1e-9·E (:mod:`uavmilp.energy`).
In periodic mode a row starts with the smaller of its stated battery and the
battery its predecessor left: the continuity tolerance lets a stated battery be
up to ε above what is left, but lends no energy, so a sortie can dip to -ε once,
as in horizon mode, however many periods it spans.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .discretize import as_slotted
from .energy import fits, tolerance
from .errors import InputError
from .instance import SlottedInstance
from .physical import PhysicalInstance
from .schedule import CHARGE, COVER, IDLE, MOVE, Schedule

RULES = ("start", "place", "coverage", "end", "energy", "charging", "initial", "continuity", "drain")


@dataclass(frozen=True)
class Violation:
    """One broken rule. ``uav`` is a row index from 0; ``slot`` from 0."""

    rule: str
    uav: int | None
    slot: int | None
    message: str

    def __str__(self) -> str:
        where = []
        if self.uav is not None:
            where.append(f"UAV {self.uav}")
        if self.slot is not None:
            where.append(f"slot {self.slot}")
        return f"[{self.rule}] {', '.join(where) + ': ' if where else ''}{self.message}"


@dataclass(frozen=True)
class Report:
    """The verifier's verdict: the violations, the schedule's fleet
    (:attr:`Schedule.fleet`) and the lowest battery after any action."""

    violations: tuple[Violation, ...]
    fleet: int
    min_battery: float = field(default=float("nan"))

    @property
    def ok(self) -> bool:
        return not self.violations

    def by_rule(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for v in self.violations:
            counts[v.rule] = counts.get(v.rule, 0) + 1
        return counts


@dataclass(frozen=True)
class _Replay:
    """What a replay from the rows' initial states yields, battery aside (no
    rule but the energy rule depends on the battery)."""

    energy: np.ndarray  # (M, S) energy of each action
    done: np.ndarray  # (M, S) a charge completes in this slot (battery is E after it)
    loc: np.ndarray  # (M,) location after the last slot
    owed: np.ndarray  # (M,) charge slots owed after the last slot


def verify(instance: SlottedInstance | PhysicalInstance, schedule: Schedule) -> Report:
    """Check every rule of docs/formats.md for the instance's mode.

    Parameters
    ----------
    instance
        The instance the schedule is for. A physical instance is discretized
        first (`uavmilp.discretize.discretize`, as the CLI's ``verify`` does):
        the schedule is checked against the slotted instance the methods solve.
    schedule
        The schedule, in the instance's mode.

    Returns
    -------
    Report
        Every violation, sorted by rule, UAV and slot; the fleet.

    Raises
    ------
    InputError
        When the schedule is not well formed for the instance (module
        docstring), when ``instance`` is no instance (field ``instance``) or
        ``schedule`` no `Schedule` (field ``schedule``), or when a physical
        instance cannot be discretized.
    """
    instance = as_slotted(instance)
    check_input(instance, schedule)
    out: list[Violation] = []
    periodic = instance.mode == "periodic"
    m_rows = schedule.rows
    if periodic:
        loc0, bat0, owed0 = _periodic_initial(instance, schedule, out)
    else:
        loc0 = np.zeros(m_rows, dtype=np.int64)
        bat0 = np.full(m_rows, instance.battery, dtype=float)
        owed0 = np.zeros(m_rows, dtype=np.int64)
    rep = _replay(instance, schedule, loc0, owed0, out)
    _coverage(instance, schedule, out)
    start = bat0
    if periodic:
        cycles = schedule.successor_cycles()
        _, left = _battery(instance.battery, bat0, rep.energy, rep.done)
        _continuity(instance, schedule, rep, left, loc0, bat0, owed0, out)
        _drain(schedule, cycles, rep, out)
        start = _carried_start(instance, schedule, cycles, bat0, rep)
    else:
        for m in np.nonzero(rep.loc != 0)[0]:
            out.append(
                Violation("end", int(m), schedule.slots - 1, f"UAV ends at subarea {rep.loc[m]}, not the station")
            )
    drained, _ = _battery(instance.battery, start, rep.energy, rep.done)
    _energy(instance, schedule, drained, rep.done, out)
    out.sort(key=lambda v: (RULES.index(v.rule), -1 if v.uav is None else v.uav, -1 if v.slot is None else v.slot))
    min_bat = float(drained.min()) if drained.size else float(instance.battery)
    return Report(tuple(out), schedule.fleet, min_bat)


def check_input(instance: SlottedInstance, schedule: Schedule) -> None:
    """Raise :class:`InputError` naming the field when the schedule is not well
    formed for the instance (see the module docstring); return None otherwise."""
    if not isinstance(instance, SlottedInstance):
        raise InputError("instance", instance, "must be a SlottedInstance (or, for verify, a PhysicalInstance)")
    if not isinstance(schedule, Schedule):
        raise InputError("schedule", schedule, "must be a Schedule (schedule_from_dict reads the file's mapping)")
    n = instance.subareas
    if schedule.mode != instance.mode:
        raise InputError(
            "mode",
            schedule.mode,
            f"must be {instance.mode!r}: the instance {instance.name!r} is in {instance.mode} mode",
        )
    if schedule.rows == 0:
        raise InputError("actions", [], "a schedule needs at least one row")
    if schedule.slots != instance.slots:
        what = "T + 1 = " if instance.mode == "horizon" else "P = "
        raise InputError("actions[0]", schedule.slots, f"every row needs {what}{instance.slots} actions")
    kind, src, dst = schedule.kind, schedule.src, schedule.dst
    is_cover, is_move = kind == COVER, kind == MOVE
    bad = (
        ((kind != IDLE) & (kind != CHARGE) & ~is_cover & ~is_move)
        | (is_cover & ((src < 1) | (src > n)))
        | (is_move & ((src < 0) | (src > n) | (dst < 0) | (dst > n) | (src == dst)))
    )
    if bad.any():
        m, t = (int(i) for i in np.argwhere(bad)[0])
        where = f"actions[{m}][{t}]"
        k, a, b = int(kind[m, t]), int(src[m, t]), int(dst[m, t])
        if k == COVER:
            raise InputError(where, f"cover:{a}", f"the instance has subareas 1..{n}")
        if k == MOVE:
            raise InputError(where, f"move:{a}>{b}", f"the instance has moves i>j between distinct locations 0..{n}")
        raise InputError(where, k, "is not an action kind")
    if instance.mode == "periodic":
        _check_periodic_input(instance, schedule)


def _check_periodic_input(instance: SlottedInstance, schedule: Schedule) -> None:
    m_rows, n = schedule.rows, instance.subareas
    states, succ = schedule.initial, schedule.successor
    if states is None or len(states) != m_rows:
        raise InputError("initial", states, f"must be one initial state per row ({m_rows}) in a periodic schedule")
    if succ is None or len(succ) != m_rows or sorted(succ) != list(range(m_rows)):
        raise InputError("successor", succ, f"must be a permutation of the row indices 0..{m_rows - 1}")
    for m, s in enumerate(states):
        if not 0 <= s.location <= n:
            raise InputError(f"initial[{m}].location", s.location, f"must be a location 0..{n}")
        if not np.isfinite(s.battery):
            raise InputError(f"initial[{m}].battery", s.battery, "must be a finite number")
        if s.charge_done is not None and s.charge_done < 0:
            raise InputError(f"initial[{m}].charge_done", s.charge_done, "must be null or an integer >= 0")


def _replay(
    instance: SlottedInstance, schedule: Schedule, loc: np.ndarray, owed: np.ndarray, out: list[Violation]
) -> _Replay:
    """Rules start, place and charging, slot by slot from the initial states."""
    m_rows, slots, tc = schedule.rows, schedule.slots, instance.charge_slots
    kind, src, dst = schedule.kind, schedule.src.astype(np.int64), schedule.dst.astype(np.int64)
    energy = np.zeros((m_rows, slots))
    done = np.zeros((m_rows, slots), dtype=bool)
    first = "start" if instance.mode == "horizon" else "place"
    for t in range(slots):
        k, a, b = kind[:, t], src[:, t], dst[:, t]
        is_cover, is_move = k == COVER, k == MOVE
        misplaced = ((k <= CHARGE) & (loc != 0)) | ((is_cover | is_move) & (a != loc))
        for m in np.nonzero(misplaced)[0]:
            where = "the station" if loc[m] == 0 else f"subarea {loc[m]}"
            rule = first if t == 0 else "place"
            out.append(Violation(rule, int(m), t, f"{schedule.action(int(m), t)}: the UAV is at {where}"))

        # Rule 6: owed charge slots must be charged, nothing else is charging.
        must_charge = owed > 0
        for m in np.nonzero(must_charge & (k != CHARGE))[0]:
            what = schedule.action(int(m), t)
            out.append(Violation("charging", int(m), t, f"{what} while {owed[m]} of {tc} charge slots are still owed"))
        for m in np.nonzero(~must_charge & (k == CHARGE))[0]:
            out.append(Violation("charging", int(m), t, "charge with no charge owed (that slot must be idle)"))

        energy[:, t], loc, owed, done[:, t] = _step(instance, loc, owed, k, a, b)
    return _Replay(energy, done, loc, owed)


def _step(
    instance: SlottedInstance, loc: np.ndarray, owed: np.ndarray, k: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One slot for every UAV: (energy of the action, location and charge slots
    owed after it, whether a charge completes in it)."""
    n, tc = instance.subareas, instance.charge_slots
    ai, bi = np.clip(a, 0, n), np.clip(b, 0, n)
    is_cover, is_move = k == COVER, k == MOVE
    energy = np.where(is_cover, instance.cover[ai], 0.0) + np.where(is_move, instance.move[ai, bi], 0.0)
    charging = (k == CHARGE) & (owed > 0)
    owed = np.where(charging, owed - 1, owed)
    done = charging & (owed == 0)
    arrived = is_move & (bi == 0)
    if tc == 0:
        done = done | arrived
    else:
        owed = np.where(arrived, tc, owed)
    return energy, np.where(is_move, bi, loc), owed, done


def _battery(e_full: float, start: np.ndarray, energy: np.ndarray, done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Battery after each action from ``start`` (subtracted one action at a
    time, a completed charge sets E), and the battery left after the last slot."""
    b = np.asarray(start, dtype=float).copy()
    drained = np.empty(energy.shape)
    for t in range(energy.shape[1]):
        drained[:, t] = b - energy[:, t]
        b = np.where(done[:, t], e_full, drained[:, t])
    return drained, b


def _energy(
    instance: SlottedInstance, schedule: Schedule, drained: np.ndarray, done: np.ndarray, out: list[Violation]
) -> None:
    """Rule 5: ``b >= -ε`` after every action; reported once per sortie."""
    depleted = np.zeros(schedule.rows, dtype=bool)
    tol = tolerance(instance.battery)
    for t in range(schedule.slots):
        neg = ~fits(drained[:, t], instance.battery) & ~depleted
        for m in np.nonzero(neg)[0]:
            what = f"battery {drained[m, t]:.10g} after {schedule.action(int(m), t)}, below -ε = {-tol:.3g}"
            out.append(Violation("energy", int(m), t, what))
        depleted = (depleted | neg) & ~done[:, t]


def battery_after_slots(instance: SlottedInstance, schedule: Schedule) -> np.ndarray:
    """The battery of every row at the end of every slot, as the verifier replays it.

    Parameters
    ----------
    instance
        The slotted instance.
    schedule
        Horizon rows start full at the station; periodic rows from their
        ``initial`` states, carried over from their predecessors as in
        :func:`verify`.

    Returns
    -------
    numpy.ndarray
        (rows, slots) battery levels in the instance's energy unit.

    Raises
    ------
    InputError
        When the schedule is not well formed for the instance.
    """
    check_input(instance, schedule)
    scratch: list[Violation] = []  # the rules are verify's business
    m_rows, e_full = schedule.rows, instance.battery
    if instance.mode == "periodic":
        loc0, bat0, owed0 = _periodic_initial(instance, schedule, scratch)
    else:
        loc0, bat0, owed0 = np.zeros(m_rows, np.int64), np.full(m_rows, e_full), np.zeros(m_rows, np.int64)
    rep = _replay(instance, schedule, loc0, owed0, scratch)
    start = bat0
    if instance.mode == "periodic":
        start = _carried_start(instance, schedule, schedule.successor_cycles(), bat0, rep)
    drained, _ = _battery(e_full, start, rep.energy, rep.done)
    return np.where(rep.done, e_full, drained)


def boundary_states(instance: SlottedInstance, schedule: Schedule) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(location, battery, charge slots owed) of every row at every slot
    boundary 0..S, replayed with the verifier's own transition (horizon start)."""
    m = schedule.rows
    loc = np.zeros(m, dtype=np.int64)
    bat = np.full(m, instance.battery)
    owed = np.zeros(m, dtype=np.int64)
    out = [(loc, bat, owed)]
    for t in range(schedule.slots):
        k, a, b = schedule.kind[:, t], schedule.src[:, t].astype(np.int64), schedule.dst[:, t].astype(np.int64)
        energy, loc, owed, done = _step(instance, loc, owed, k, a, b)
        bat = np.where(done, instance.battery, bat - energy)
        out.append((loc, bat, owed))
    return out


def _coverage(instance: SlottedInstance, schedule: Schedule, out: list[Violation]) -> None:
    """Rule 3: exactly one UAV covers each subarea in each required slot."""
    n, slots = instance.subareas, schedule.slots
    counts = np.zeros((n + 1, slots), dtype=np.int64)
    m_idx, t_idx = np.nonzero(schedule.kind == COVER)
    np.add.at(counts, (schedule.src[m_idx, t_idx], t_idx), 1)
    required = range(slots) if instance.mode == "periodic" else range(1, instance.horizon)
    for t in required:
        for jj in np.nonzero(counts[1:, t] != 1)[0] + 1:
            c = int(counts[jj, t])
            what = "nobody covers it" if c == 0 else f"{c} UAVs cover it"
            out.append(Violation("coverage", None, t, f"subarea {jj}: {what}"))


def _periodic_initial(
    instance: SlottedInstance, schedule: Schedule, out: list[Violation]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rule ``initial``: each stated state is one a UAV can be in. Returns the
    stated locations, batteries and charge slots owed."""
    tc, e_full = instance.charge_slots, instance.battery
    states = schedule.initial or ()
    loc = np.array([s.location for s in states], dtype=np.int64)
    bat = np.array([s.battery for s in states], dtype=float)
    owed = np.zeros(len(states), dtype=np.int64)
    for m, s in enumerate(states):
        if s.battery > e_full + tolerance(e_full):
            out.append(Violation("initial", m, 0, f"initial battery {s.battery:.10g} exceeds E = {e_full:.10g}"))
        elif not fits(s.battery, e_full):  # a state after an action may sit at -ε, not below
            out.append(Violation("initial", m, 0, f"initial battery {s.battery:.10g} is below -ε"))
        if s.charge_done is None:
            continue
        if s.location != 0:
            what = f"charge_done {s.charge_done} at subarea {s.location}: a UAV charges only at the station"
            out.append(Violation("initial", m, 0, what))
        elif s.charge_done >= tc:
            out.append(Violation("initial", m, 0, f"charge_done {s.charge_done} must be < Tc = {tc} (else null)"))
        else:
            owed[m] = tc - s.charge_done
    return loc, bat, owed


def _continuity(
    instance: SlottedInstance,
    schedule: Schedule,
    rep: _Replay,
    left: np.ndarray,
    loc0: np.ndarray,
    bat0: np.ndarray,
    owed0: np.ndarray,
    out: list[Violation],
) -> None:
    """The state after slot P-1 of each row (replayed from its own initial
    state) is its successor's initial state, the battery up to ε."""
    last = schedule.slots - 1
    for m, s in enumerate(schedule.successor or ()):
        if rep.loc[m] != loc0[s]:
            out.append(Violation("continuity", m, last, f"ends at {rep.loc[m]}, successor row {s} starts at {loc0[s]}"))
        if rep.owed[m] != owed0[s]:
            out.append(
                Violation("continuity", m, last, f"owes {rep.owed[m]} charge slots, successor row {s} owes {owed0[s]}")
            )
        if not fits(left[m] - bat0[s], instance.battery):
            what = f"leaves battery {left[m]:.10g}, successor row {s} starts with {bat0[s]:.10g}"
            out.append(Violation("continuity", m, last, what))


def _drain(schedule: Schedule, cycles: tuple[tuple[int, ...], ...], rep: _Replay, out: list[Violation]) -> None:
    """A successor cycle in which no row completes a charge may contain no
    action that consumes energy: repeated forever, it would drain its batteries."""
    for cycle in cycles:
        rows = list(cycle)
        if rep.done[rows].any():
            continue
        uses = rep.energy[rows] > 0
        if not uses.any():
            continue
        i, t = (int(v) for v in np.argwhere(uses)[0])
        m = rows[i]
        what = (
            f"successor cycle {list(cycle)} completes no charge, yet {schedule.action(m, t)} uses energy: "
            "repeated every period, its batteries drain"
        )
        out.append(Violation("drain", m, t, what))


def _carried_start(
    instance: SlottedInstance,
    schedule: Schedule,
    cycles: tuple[tuple[int, ...], ...],
    bat0: np.ndarray,
    rep: _Replay,
) -> np.ndarray:
    """The battery each row really starts with: the smaller of its stated one
    and what its predecessor left. In a cycle that completes a charge this is
    a fixed point reached by going round the cycle once (after the charge,
    nothing depends on the stated values any more); a cycle that completes none
    keeps its stated batteries (the drain rule judges it)."""
    succ = np.asarray(schedule.successor, dtype=np.int64)
    closed = np.zeros(schedule.rows, dtype=bool)
    for cycle in cycles:
        rows = list(cycle)
        closed[rows] = rep.done[rows].any()
    pred = np.nonzero(closed)[0]
    start = bat0.copy()
    for _ in range(schedule.rows + 1):
        _, left = _battery(instance.battery, start, rep.energy, rep.done)
        nxt = start.copy()
        nxt[succ[pred]] = np.minimum(bat0[succ[pred]], left[pred])
        if np.array_equal(nxt, start):
            break
        start = nxt
    return start


__all__ = ["RULES", "Report", "Violation", "battery_after_slots", "boundary_states", "check_input", "verify"]
