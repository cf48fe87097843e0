"""The schedule verifier (SPEC §3). It imports no solver.

It replays every UAV slot by slot, vectorised over UAVs, and collects every
violation as (rule, UAV, slot, message) instead of stopping at the first.
Statistics (the fleet) are recomputed from the schedule, never taken from
whoever made it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .instance import SlottedInstance
from .schedule import CHARGE, COVER, MOVE, Schedule

RULES = ("shape", "start", "place", "coverage", "end", "energy", "charging", "continuity")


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
    """The verifier's verdict."""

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


def verify(instance: SlottedInstance, schedule: Schedule) -> Report:
    """Check every rule of SPEC §3 for the instance's mode."""
    out: list[Violation] = []
    n, e_full, tc = instance.subareas, instance.battery, instance.charge_slots
    tol = 1e-9 * e_full
    periodic = instance.mode == "periodic"
    if schedule.mode != instance.mode:
        out.append(
            Violation("shape", None, None, f"schedule mode {schedule.mode!r} but instance mode {instance.mode!r}")
        )
        return Report(tuple(out), schedule.fleet)
    if schedule.slots != instance.slots:
        out.append(
            Violation("shape", None, None, f"rows have {schedule.slots} slots, the instance needs {instance.slots}")
        )
        return Report(tuple(out), schedule.fleet)
    m_rows, slots = schedule.rows, schedule.slots
    kind, src, dst = schedule.kind, schedule.src, schedule.dst

    # Initial states: horizon rule 1, or the periodic rows' stated ones.
    loc = np.zeros(m_rows, dtype=np.int64)
    bat = np.full(m_rows, e_full, dtype=float)
    owed = np.zeros(m_rows, dtype=np.int64)  # charge slots still owed
    if periodic:
        loc, bat, owed = _periodic_initial(instance, schedule, out)
    start_loc, start_bat, start_owed = loc.copy(), bat.copy(), owed.copy()
    depleted = np.zeros(m_rows, dtype=bool)
    min_bat = float(bat.min()) if m_rows else float(e_full)
    rows = np.arange(m_rows)

    for t in range(slots):
        k, a, b = kind[:, t], src[:, t].astype(np.int64), dst[:, t].astype(np.int64)
        at_station = k <= CHARGE
        is_cover, is_move = k == COVER, k == MOVE
        bad_index = (is_cover & ((a < 1) | (a > n))) | (is_move & ((a < 0) | (a > n) | (b < 0) | (b > n) | (a == b)))
        misplaced = (at_station & (loc != 0)) | ((is_cover | is_move) & (a != loc)) | bad_index
        rule = "start" if (t == 0 and not periodic) else "place"
        for m in rows[misplaced]:
            where = "the station" if loc[m] == 0 else f"subarea {loc[m]}"
            what = schedule.action(int(m), t)
            why = "not a valid action here" if bad_index[m] else f"the UAV is at {where}"
            out.append(Violation(rule, int(m), t, f"{what}: {why}"))

        # Rule 6: owed charge slots must be charged, nothing else is charging.
        must_charge = owed > 0
        for m in rows[must_charge & (k != CHARGE)]:
            out.append(
                Violation(
                    "charging",
                    int(m),
                    t,
                    f"{schedule.action(int(m), t)} while {owed[m]} of {tc} charge slots are still owed",
                )
            )
        for m in rows[~must_charge & (k == CHARGE)]:
            out.append(Violation("charging", int(m), t, "charge with no charge owed (that slot must be idle)"))

        # Rule 5: energy of the action; report once per sortie.
        drained, loc, bat, owed, done = _transition(instance, loc, bat, owed, k, a, b)
        neg = (drained < -tol) & ~depleted
        for m in rows[neg]:
            out.append(
                Violation("energy", int(m), t, f"battery {drained[m]:.6g} < 0 after {schedule.action(int(m), t)}")
            )
        depleted = (depleted | neg) & ~done
        if m_rows:
            min_bat = min(min_bat, float(drained.min()))

    _coverage(instance, schedule, out)
    if periodic:
        _continuity(instance, schedule, loc, bat, owed, start_loc, start_bat, start_owed, out)
    else:
        for m in rows[loc != 0]:
            out.append(Violation("end", int(m), slots - 1, f"UAV ends at subarea {loc[m]}, not the station"))
    out.sort(key=lambda v: (RULES.index(v.rule), -1 if v.uav is None else v.uav, -1 if v.slot is None else v.slot))
    return Report(tuple(out), schedule.fleet, min_bat)


def _transition(
    instance: SlottedInstance,
    loc: np.ndarray,
    bat: np.ndarray,
    owed: np.ndarray,
    k: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One slot for every UAV: (battery after the action's energy, location,
    battery and charge slots owed after the slot, whether a charge completed)."""
    n, e_full, tc = instance.subareas, instance.battery, instance.charge_slots
    ai, bi = np.clip(a, 0, n), np.clip(b, 0, n)
    is_cover, is_move = k == COVER, k == MOVE
    energy = np.where(is_cover, instance.cover[ai], 0.0) + np.where(is_move, instance.move[ai, bi], 0.0)
    drained = bat - energy
    charging = (k == CHARGE) & (owed > 0)
    owed = np.where(charging, owed - 1, owed)
    done = charging & (owed == 0)
    arrived = is_move & (bi == 0)
    if tc == 0:
        done = done | arrived
    else:
        owed = np.where(arrived, tc, owed)
    return drained, np.where(is_move, bi, loc), np.where(done, e_full, drained), owed, done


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
        _, loc, bat, owed, _ = _transition(instance, loc, bat, owed, k, a, b)
        out.append((loc, bat, owed))
    return out


def _coverage(instance: SlottedInstance, schedule: Schedule, out: list[Violation]) -> None:
    """Rule 3: exactly one UAV covers each subarea in each required slot."""
    n, slots = instance.subareas, schedule.slots
    counts = np.zeros((n + 1, slots), dtype=np.int64)
    m_idx, t_idx = np.nonzero(schedule.kind == COVER)
    j = schedule.src[m_idx, t_idx]
    ok = (j >= 1) & (j <= n)
    np.add.at(counts, (j[ok], t_idx[ok]), 1)
    required = range(slots) if instance.mode == "periodic" else range(1, instance.horizon)
    for t in required:
        for jj in np.nonzero(counts[1:, t] != 1)[0] + 1:
            c = int(counts[jj, t])
            what = "nobody covers it" if c == 0 else f"{c} UAVs cover it"
            out.append(Violation("coverage", None, t, f"subarea {jj}: {what}"))


def _periodic_initial(
    instance: SlottedInstance, schedule: Schedule, out: list[Violation]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m_rows, n, tc, e_full = schedule.rows, instance.subareas, instance.charge_slots, instance.battery
    loc = np.zeros(m_rows, dtype=np.int64)
    bat = np.full(m_rows, e_full, dtype=float)
    owed = np.zeros(m_rows, dtype=np.int64)
    states = schedule.initial or ()
    if len(states) != m_rows or schedule.successor is None or len(schedule.successor) != m_rows:
        out.append(Violation("continuity", None, None, "periodic rows need one initial state and a successor each"))
        return loc, bat, owed
    for m, s in enumerate(states):
        if not 0 <= s.location <= n:
            out.append(Violation("continuity", m, 0, f"initial location {s.location} is not 0..{n}"))
            continue
        if s.battery > e_full * (1 + 1e-9):
            out.append(Violation("continuity", m, 0, f"initial battery {s.battery} exceeds E = {e_full}"))
        if s.charge_done is not None and (s.location != 0 or s.charge_done >= tc):
            out.append(
                Violation("continuity", m, 0, f"charge_done {s.charge_done} needs the station and a value < Tc = {tc}")
            )
        loc[m] = s.location
        bat[m] = min(s.battery, e_full)
        if s.charge_done is not None and s.location == 0 and s.charge_done < tc:
            owed[m] = tc - s.charge_done
    return loc, bat, owed


def _continuity(
    instance: SlottedInstance,
    schedule: Schedule,
    loc: np.ndarray,
    bat: np.ndarray,
    owed: np.ndarray,
    start_loc: np.ndarray,
    start_bat: np.ndarray,
    start_owed: np.ndarray,
    out: list[Violation],
) -> None:
    """Periodic mode: the state after slot P-1 is the successor's initial state."""
    succ = schedule.successor
    if succ is None or len(succ) != schedule.rows:
        return
    tol = 1e-9 * instance.battery
    last = schedule.slots - 1
    for m, s in enumerate(succ):
        if loc[m] != start_loc[s]:
            out.append(
                Violation("continuity", m, last, f"ends at {loc[m]}, successor row {s} starts at {start_loc[s]}")
            )
        if owed[m] != start_owed[s]:
            out.append(
                Violation("continuity", m, last, f"owes {owed[m]} charge slots, successor row {s} owes {start_owed[s]}")
            )
        if start_bat[s] > bat[m] + tol:
            out.append(
                Violation(
                    "continuity",
                    m,
                    last,
                    f"leaves battery {bat[m]:.6g}, successor row {s} starts with {start_bat[s]:.6g}",
                )
            )


__all__ = ["RULES", "Report", "Violation", "verify"]
