"""Bounds at the energy threshold: they hold for every schedule the verifier accepts.

Instances are generated on purpose within a few ε = 1e-9·E of a threshold,
E = (e_0j + k·c_j + e_j0)·(1 + δ·1e-9) with δ a few units either side of the
edge at δ = -1 (the knife edge itself, where floating point decides, is left
out). Schedules of direct sorties that use exactly as many cover slots as the
verifier allows are built explicitly, so the tests are not vacuous: the
verifier (and the reference verifier) must accept them, and no bound may exceed
their fleet, nor the optimum of the exhaustive search.
"""

from __future__ import annotations

import copy
import heapq
import math
from dataclasses import replace
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from uavmilp import SlottedInstance, schedule_from_dict, solve, verify
from uavmilp.bounds import combinatorial_bound, sortie_cover_cap
from uavmilp.energy import REL_TOL
from uavmilp.schedule import SCHEDULE_FORMAT, Schedule, UavState

from .exhaustive import min_fleet
from .reference_verifier import reference_verify

DELTAS = (-3.0, -2.0, -1.5, -0.7, -0.3, 0.0, 0.3, 0.7, 1.5, 2.0, 3.0)
COVERS = (0.3, 0.7, 1.0, 1.3, 2.5, 1 / 3, 0.1 + 0.2)
MOVES = (0.0, 0.1, 0.5, 1.0, 1.7, 2 / 3)


@st.composite
def edge_instances(draw, max_n=3, mode="horizon"):
    """A slotted instance whose battery sits a few ε from one direct sortie's need."""
    n = draw(st.integers(1, max_n))
    cover = [0.0] + [draw(st.sampled_from(COVERS)) for _ in range(n)]
    move = [[0.0 if i == j else draw(st.sampled_from(MOVES)) for j in range(n + 1)] for i in range(n + 1)]
    j, k = draw(st.integers(1, n)), draw(st.integers(1, 6))
    need = move[0][j] + k * cover[j] + move[j][0]
    battery = need * (1 + draw(st.sampled_from(DELTAS)) * REL_TOL)
    return SlottedInstance(
        subareas=n,
        horizon=draw(st.integers(2, 12)),
        battery=battery,
        cover_energy=cover,
        move_energy=move,
        charge_slots=draw(st.integers(0, 2)),
        mode=mode,
        name="edge",
    )


def true_dwell(inst: SlottedInstance, j: int, limit: int = 60) -> int:
    """Most covers of a direct 0->j->0 sortie that the verifier accepts: the
    battery is replayed action by action, as the rules say (-1: none fits)."""
    tol = REL_TOL * inst.battery
    best = -1
    for k in range(limit + 1):
        b = inst.battery - float(inst.move[0, j])
        for _ in range(k):
            b -= float(inst.cover[j])
        if b - float(inst.move[j, 0]) < -tol:
            break
        best = k
    return best


def direct_horizon_schedule(inst: SlottedInstance, dwell: list[int]) -> dict[str, Any]:
    """Blocks of ``dwell[j]`` covers per subarea, each flown 0->j->0 by the UAV
    that has been free longest (a FIFO pool), horizon mode."""
    t_end, tc = inst.horizon, inst.charge_slots
    trips = []
    for j in range(1, inst.subareas + 1):
        s = 1
        while s <= t_end - 1:
            length = min(dwell[j], t_end - s)
            trips.append((s - 1, j, s, length))
            s += length
    rows: list[list[str]] = []
    free: list[tuple[int, int]] = []  # (slot it may leave again, row)
    for dep, j, s, length in sorted(trips):
        if free and free[0][0] <= dep:
            _, r = heapq.heappop(free)
        else:
            r = len(rows)
            rows.append(["idle"] * (t_end + 1))
        rows[r][dep] = f"move:0>{j}"
        rows[r][s : s + length] = [f"cover:{j}"] * length
        rows[r][s + length] = f"move:{j}>0"
        back = s + length
        rows[r][back + 1 : min(t_end + 1, back + 1 + tc)] = ["charge"] * min(tc, t_end - back)
        heapq.heappush(free, (back + 1 + tc, r))
    return {"format": SCHEDULE_FORMAT, "instance": inst.name, "actions": rows}


def rotation_periodic_schedule(inst: SlottedInstance, block: int, q: int) -> dict[str, Any]:
    """Per subarea, r = 1 + ceil(G / block) UAVs take turns covering ``block``
    slots each (a direct sortie), P = q·block. One UAV's timeline of r·block slots
    is cut into r rows of P slots starting ``block`` apart; row φ continues as
    row φ + q. Initial states are replayed along the timeline after a charge."""
    p, tc, e_full = inst.horizon, inst.charge_slots, inst.battery
    assert p == q * block
    r = 1 + math.ceil((tc + 2) / block)
    rows: list[list[str]] = []
    initial: list[dict[str, Any]] = []
    successor: list[int] = []
    for j in range(1, inst.subareas + 1):
        idle = r * block - block - 2 - tc
        line = [f"cover:{j}"] * block + [f"move:{j}>0"] + ["charge"] * tc + ["idle"] * idle + [f"move:0>{j}"]
        # Replay the timeline twice from just after the flight out; keep the second lap's states.
        loc, bat, owed = j, e_full - float(inst.move[0, j]), 0
        states = []
        for step in range(2 * len(line)):
            if step >= len(line):
                states.append((loc, bat, owed))
            a = line[step % len(line)]
            if a.startswith("cover"):
                bat -= float(inst.cover[j])
            elif a == "charge":
                owed -= 1
                bat = e_full if owed == 0 else bat
            elif a.startswith("move"):
                loc = 0 if loc else j
                bat -= float(inst.move[j, 0] if loc == 0 else inst.move[0, j])
                if loc == 0:
                    owed = tc
                    bat = e_full if tc == 0 else bat
        base = len(rows)
        for phi in range(r):
            off = phi * block
            rows.append([line[(off + t) % len(line)] for t in range(p)])
            loc, bat, owed = states[off]
            initial.append({"location": loc, "battery": bat, "charge_done": tc - owed if owed else None})
            successor.append(base + (phi + q) % r)
    return {
        "format": SCHEDULE_FORMAT,
        "instance": inst.name,
        "mode": "periodic",
        "actions": rows,
        "initial": initial,
        "successor": successor,
    }


def as_schedule(data: dict[str, Any]) -> Schedule:
    """``schedule_from_dict``, keeping initial batteries in [-ε, 0): a UAV can be
    in such a state at a period boundary, but the file parser wants >= 0."""
    clamped = copy.deepcopy(data)
    for s in clamped.get("initial", ()):
        s["battery"] = max(0.0, s["battery"])
    sched = schedule_from_dict(clamped)
    if "initial" not in data:
        return sched
    return replace(
        sched, initial=tuple(UavState(s["location"], s["battery"], s["charge_done"]) for s in data["initial"])
    )


def _methods_respect(inst: SlottedInstance, bound: int, must_verify: bool = True) -> None:
    """No method's verified fleet is below the bound (and, unless told otherwise,
    every method's schedule verifies)."""
    for method in ("spares", "sm", "cle"):
        r = solve(inst, method)
        if r.status in ("infeasible", "no_solution"):
            continue
        assert r.verified or not must_verify, (method, r.message)
        assert not r.verified or bound <= r.uavs, method


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(edge_instances())
def test_horizon_bound_at_the_threshold(inst):
    dwell = [0] + [true_dwell(inst, j) for j in range(1, inst.subareas + 1)]
    assume(min(dwell[1:]) >= 1)
    for j in range(1, inst.subareas + 1):
        # planner side never above what flies, bound side never below it
        assert inst.direct_cover_slots(j) <= dwell[j] <= inst.direct_cover_slots(j, upper=True)
    assert sortie_cover_cap(inst) >= max(dwell)
    data = direct_horizon_schedule(inst, dwell)
    rep = verify(inst, schedule_from_dict(data))
    assert rep.ok, rep.violations[:3]
    assert reference_verify(inst, data) == (True, rep.fleet)
    bound = combinatorial_bound(inst)
    assert bound is not None and bound <= rep.fleet
    _methods_respect(inst, bound)
    if inst.subareas == 1 and inst.horizon <= 9:
        best = min_fleet(inst, limit=rep.fleet)
        assert best is not None and bound <= best <= rep.fleet


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(edge_instances(max_n=2, mode="periodic"), st.integers(1, 3))
def test_periodic_bound_at_the_threshold(inst, q):
    dwell = [true_dwell(inst, j) for j in range(1, inst.subareas + 1)]
    block = min(dwell)
    assume(block >= 1 and q * block >= 2)
    inst = inst.with_changes(horizon=q * block)
    data = rotation_periodic_schedule(inst, block, q)
    rep = verify(inst, as_schedule(data))
    assert rep.ok, rep.violations[:3]
    assert reference_verify(inst, data) == (True, rep.fleet)
    bound = combinatorial_bound(inst)
    assert bound is not None and bound <= rep.fleet
    if inst.subareas == 1:
        # One subarea: the rotation is optimal and the bound proves it.
        assert bound == rep.fleet
    _methods_respect(inst, bound)


@pytest.mark.parametrize("method", ["spares", "sm", "cle", "cycles-opt"])
def test_periodic_heuristics_keep_exact_batteries(method):
    # E = 0.3 + 2ε: round(E, 9) = 0.300000001 > E + ε, so the stated batteries break rule `initial`.
    inst = SlottedInstance(1, 2, 0.3 * (1 + 2 * REL_TOL), (0, 0.3), [[0, 0], [0, 0]], 0, mode="periodic", name="e")
    assert solve(inst, method).verified


def test_audit_instance_bound_is_one():
    """1 subarea, T = 11, E = 12 - 5e-9, unit energies, Tc = 2: one UAV flies out,
    covers 10 slots and flies home (12 energy, -5e-9 >= -ε); the bound was 2."""
    inst = SlottedInstance(1, 11, 11.999999995, (0, 1), [[0, 1], [1, 0]], 2, name="audit")
    assert true_dwell(inst, 1) == 10
    assert inst.direct_cover_slots(1) == inst.direct_cover_slots(1, upper=True) == 10
    data = direct_horizon_schedule(inst, [0, 10])
    assert len(data["actions"]) == 1 and verify(inst, schedule_from_dict(data)).ok
    assert combinatorial_bound(inst) == 1
    assert solve(inst, "spares").uavs == 1
    assert combinatorial_bound(inst.with_changes(battery=12 - 2.4e-8)) == 2  # 2ε short: no longer
