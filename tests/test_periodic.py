"""Periodic mode: the verifier on hand-made schedules, heuristics, the flow model.

Hand-made instance: one subarea, period P = 4, E = 4, unit energies, Tc = 0.
A sortie is out (1), two covers, home (1): two UAVs keep the subarea covered,
the closed form 1 + ceil(1 * (0 + 2) / 2) = 2.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import HealthCheck, assume, given, settings

from uavmilp import (
    InputError,
    MilpParams,
    SlottedInstance,
    schedule_from_dict,
    solve,
    solve_milp,
    uniform_instance,
    verify,
)
from uavmilp.bounds import combinatorial_bound
from uavmilp.heuristics.spares import uniform_fleet
from uavmilp.schedule import SCHEDULE_FORMAT, UavState

from .reference_verifier import reference_verify
from .strategies import tiny_instances

INST = uniform_instance(1, 4, 4, 1, 1, 0, mode="periodic", name="p")
A = ["move:0>1", "cover:1", "cover:1", "move:1>0"]
B = ["cover:1", "move:1>0", "move:0>1", "cover:1"]
IDLE = ["idle"] * 4
AT_STATION = {"location": 0, "battery": 4, "charge_done": None}
AT_ONE = {"location": 1, "battery": 2, "charge_done": None}


def sched(rows, initial, successor):
    return schedule_from_dict(
        {
            "format": SCHEDULE_FORMAT,
            "instance": "p",
            "mode": "periodic",
            "actions": rows,
            "initial": initial,
            "successor": successor,
        }
    )


def rules(rep):
    return {(v.rule, v.uav, v.slot) for v in rep.violations}


def test_valid_periodic_schedule():
    rep = verify(INST, sched([A, B], [AT_STATION, AT_ONE], [0, 1]))
    assert rep.ok, rep.violations
    assert rep.fleet == 2


def test_swapped_successors_break_continuity():
    rep = verify(INST, sched([A, B], [AT_STATION, AT_ONE], [1, 0]))
    assert {("continuity", 0, 3), ("continuity", 1, 3)} <= rules(rep)
    # Row 0 really starts with what row 1 left (2), not its stated 4: energy too.
    assert {r for r, _, _ in rules(rep)} == {"continuity", "energy"}


def test_successor_needs_no_more_battery_than_left():
    rich = dict(AT_ONE, battery=3)
    rep = verify(INST, sched([A, B], [AT_STATION, rich], [0, 1]))
    assert ("continuity", 1, 3) in rules(rep)
    assert any("leaves battery 2" in v.message for v in rep.violations)


def test_charge_done_must_be_below_tc():
    inst = uniform_instance(1, 4, 4, 1, 1, 1, mode="periodic", name="p")
    bad = dict(AT_STATION, charge_done=1)
    rep = verify(inst, sched([A, B], [bad, AT_ONE], [0, 1]))
    assert any(v.rule == "initial" and "charge_done" in v.message for v in rep.violations)


def test_initial_battery_above_e():
    rep = verify(INST, sched([A, B], [dict(AT_STATION, battery=4 + 2e-9 * 4), AT_ONE], [0, 1]))
    # Row 0 is its own successor and leaves E: its stated start is also too high for continuity.
    assert rules(rep) == {("initial", 0, 0), ("continuity", 0, 3)}
    # Within ε above E is only floating point: accepted.
    rep = verify(INST, sched([A, B], [dict(AT_STATION, battery=4 + 0.5e-9 * 4), AT_ONE], [0, 1]))
    assert rep.ok


def test_charge_done_away_from_the_station():
    inst = uniform_instance(1, 4, 4, 1, 1, 1, mode="periodic", name="p")
    rep = verify(inst, sched([A, B], [AT_STATION, dict(AT_ONE, charge_done=0)], [0, 1]))
    assert any(v.rule == "initial" and "subarea 1" in v.message for v in rep.violations)


@pytest.mark.parametrize(
    ("initial", "successor", "field"),
    [
        ([AT_STATION, dict(AT_ONE, location=2)], [0, 1], r"initial\[1\]\.location: must be a location 0\.\.1"),
        ([AT_STATION, dict(AT_ONE, location=7)], [1, 0], r"initial\[1\]\.location"),
    ],
)
def test_periodic_input_errors(initial, successor, field):
    with pytest.raises(InputError, match=field):
        verify(INST, sched([A, B], initial, successor))


def test_periodic_data_missing_or_not_a_permutation():
    good = sched([A, B], [AT_STATION, AT_ONE], [0, 1])
    with pytest.raises(InputError, match=r"^successor"):
        verify(INST, replace(good, successor=(0, 0)))
    with pytest.raises(InputError, match=r"^initial"):
        verify(INST, replace(good, initial=good.initial[:1]))
    with pytest.raises(InputError, match=r"^initial\[0\]\.battery"):
        verify(INST, replace(good, initial=(UavState(0, float("nan")), good.initial[1])))


def test_initial_battery_below_minus_epsilon():
    # A state at a period boundary may sit at -ε (an action may end there), not lower.
    good = sched([A, B], [AT_STATION, AT_ONE], [0, 1])
    eps = 1e-9 * INST.battery
    for battery, broken in ((-0.5 * eps, False), (-1.5 * eps, True), (-2.0, True)):
        low = replace(good, initial=(good.initial[0], UavState(1, battery)))
        assert (("initial", 1, 0) in rules(verify(INST, low))) is broken


# -- drain: energy cannot be borrowed from the tolerance ------------------------------

LOOPHOLE = SlottedInstance(1, 2, 100.0, (0, 1e-8), [[0, 1], [1, 0]], 0, mode="periodic", name="loophole")


def test_loophole_one_row_covering_forever_is_drain():
    """The audit's case: ε = 1e-7 > two covers of 1e-8, so continuity holds up to
    ε and the row never moves; it was "valid: 0 UAVs" while the bound says 2."""
    s = sched([["cover:1", "cover:1"]], [dict(AT_ONE, battery=50)], [0])
    rep = verify(LOOPHOLE, s)
    assert rules(rep) == {("drain", 0, 0)}
    assert "drain" in rep.violations[0].message and "cover:1" in rep.violations[0].message
    assert rep.fleet == s.fleet == 1  # it covers (and starts away): it is a UAV
    assert reference_verify(LOOPHOLE, s.to_dict()) == (False, 1)
    assert combinatorial_bound(LOOPHOLE) == 2


def test_loophole_is_drain_even_with_exact_continuity():
    s = sched([["cover:1", "cover:1"]], [dict(AT_ONE, battery=2e-8)], [0])
    assert rules(verify(LOOPHOLE, s)) == {("drain", 0, 0)}


def _shuttle_instance(shuttle_energy):
    """2 subareas, P = 4, E = 4, covers 1, station moves 1, moves 1<->2 cost ``shuttle_energy``."""
    move = [[0, 1, 1], [1, 0, shuttle_energy], [1, shuttle_energy, 0]]
    return SlottedInstance(2, 4, 4.0, (0, 1, 1), move, 0, mode="periodic", name="shuttle")


def _shuttle_schedule():
    rows, initial = [], []
    for j in (1, 2):  # two UAVs per subarea: cover 2 slots, home, out
        rows += [[f"cover:{j}", f"cover:{j}", f"move:{j}>0", f"move:0>{j}"]]
        rows += [[f"move:{j}>0", f"move:0>{j}", f"cover:{j}", f"cover:{j}"]]
        initial += [dict(AT_ONE, location=j, battery=3), dict(AT_ONE, location=j, battery=1)]
    rows.append(["move:1>2", "move:2>1", "move:1>2", "move:2>1"])  # never charges, never covers
    initial.append(dict(AT_ONE, battery=0))
    return sched(rows, initial, [0, 1, 2, 3, 4])


def test_drain_allows_a_cycle_that_uses_no_energy():
    rep = verify(_shuttle_instance(0), _shuttle_schedule())
    assert rep.ok, rep.violations
    assert rep.fleet == 5  # the shuttle is away from the station: a UAV
    assert reference_verify(_shuttle_instance(0), _shuttle_schedule().to_dict()) == (True, 5)


def test_drain_rejects_any_energy_without_a_charge():
    # A shuttle move of 1e-12 is far below ε = 4e-9, but it repeats every period.
    rep = verify(_shuttle_instance(1e-12), _shuttle_schedule())
    assert rules(rep) == {("drain", 4, 0)}


def test_continuity_tolerance_lends_no_energy():
    """Reading the successor's stated battery as its real one would let every
    period boundary lend ε. Here one sortie needs 1.5ε beyond E and borrows
    0.9ε at the boundary: 2 UAVs would pass although the bound (and the true
    optimum) is 3. A row really starts with the smaller of its stated battery
    and what its predecessor left, so the sortie ends at -1.5ε < -ε."""
    eps = 1e-9
    inst = SlottedInstance(1, 2, 1.0, (0, (1 + 1.5 * eps) / 2), [[0, 0], [0, 0]], 0, mode="periodic", name="lend")
    c = float(inst.cover[1])
    x = ["cover:1", "move:1>0"]  # second half of a sortie, then home (Tc = 0: full at once)
    y = ["move:0>1", "cover:1"]  # out, first half
    s = sched([x, y], [dict(AT_ONE, battery=1 - c + 0.9 * eps), dict(AT_STATION, battery=1)], [1, 0])
    rep = verify(inst, s)
    assert rules(rep) == {("energy", 0, 0)}  # continuity itself holds: 0.9ε < ε
    assert reference_verify(inst, s.to_dict()) == (False, 2)
    assert combinatorial_bound(inst) == 3


# -- the periodic fleet -----------------------------------------------------------------


def test_idle_cycle_at_the_station_is_not_a_uav():
    s = sched([A, B, IDLE], [AT_STATION, AT_ONE, AT_STATION], [0, 1, 2])
    rep = verify(INST, s)
    assert rep.ok and rep.fleet == 2
    trimmed = s.without_unused_rows()
    assert trimmed.rows == 2 and trimmed.successor == (0, 1) and verify(INST, trimmed).fleet == 2


def test_without_unused_rows_renumbers_successors():
    s = sched([IDLE, A, B], [AT_STATION, AT_STATION, AT_ONE], [0, 2, 1])
    trimmed = s.without_unused_rows()
    assert trimmed.successor == (1, 0) and trimmed.initial == s.initial[1:]


def test_coverage_needed_in_every_slot():
    rep = verify(INST, sched([A, IDLE], [AT_STATION, AT_STATION], [0, 1]))
    assert ("coverage", None, 0) in rules(rep) and ("coverage", None, 3) in rules(rep)


def test_idle_row_whose_successor_moves_is_a_uav():
    # Rows 0 and 2 swap every period: two UAVs take turns at A's sortie.
    rep = verify(INST, sched([A, B, IDLE], [AT_STATION, AT_ONE, AT_STATION], [2, 1, 0]))
    assert rep.ok and rep.fleet == 3


def test_needs_initial_states():
    with pytest.raises(InputError, match="initial"):
        schedule_from_dict({"format": SCHEDULE_FORMAT, "mode": "periodic", "actions": [A], "successor": [0]})


@pytest.mark.parametrize(("n", "dwell", "tc", "period"), [(1, 4, 1, 8), (3, 5, 0, 10), (4, 8, 2, 24), (5, 4, 1, 8)])
def test_uniform_closed_form_when_dwell_divides_period(n, dwell, tc, period):
    inst = uniform_instance(n, period, dwell + 2, 1, 1, tc, mode="periodic")
    expect = uniform_fleet(n, dwell, tc)
    r = solve_milp(inst, MilpParams(force=True))
    assert r.status == "optimal" and r.uavs == expect and r.verified
    assert solve(inst, "spares").uavs == expect
    assert combinatorial_bound(inst) == expect


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(tiny_instances(max_n=3, horizon=(2, 12), battery=(4, 12), modes=("periodic",)))
def test_periodic_optimum_below_every_heuristic(inst):
    fleets = {}
    for method in ("spares", "sm", "cle"):
        r = solve(inst, method)
        if r.schedule is None:
            continue
        assert r.verified and verify(inst, r.schedule).ok
        fleets[method] = r.uavs
    assume(fleets)
    exact = solve_milp(inst, MilpParams(force=True))
    assert exact.status == "optimal" and exact.verified
    assert all(exact.uavs <= f for f in fleets.values())
    assert exact.bound <= exact.uavs


def _two_workers_met_an_infeasible_master() -> SlottedInstance:
    """Found by the property test above: N = 2, P = 3. With two workers, a node LP that HiGHS found
    infeasible over one worker's sorties left the sortie model's tree open at [4, 5] in 2 runs of 3,
    with no time limit, before the master relaxed its cover rows (tests/milp/test_sortie_branch.py)."""
    import numpy as np

    return SlottedInstance(
        subareas=2,
        horizon=3,
        battery=8.0,
        cover_energy=np.array([0.0, 1.0, 2.0]),
        move_energy=np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 2.0], [1.0, 0.0, 0.0]]),
        charge_slots=1,
        mode="periodic",
        name="hyp",
    )


def test_a_periodic_tree_on_two_workers_closes_where_a_master_was_infeasible():
    r = solve_milp(_two_workers_met_an_infeasible_master(), MilpParams(force=True, threads=2))
    assert (r.status.value, r.uavs, r.bound) == ("optimal", 5, 5) and r.verified


def test_an_open_sortie_tree_with_time_left_hands_the_question_to_the_descent(monkeypatch):
    """Every node of the sortie model's tree fails, so it ends open at [4, 5] with no time limit;
    the descent on the aggregated model then proves 4 UAVs impossible, so the run ends optimal at
    5 and its notes say the sortie model ran first."""
    from uavmilp.milp.sortie import branch

    def fail(self, node):
        raise branch._NodeFailed

    monkeypatch.setattr(branch.Search, "solve_node", fail)
    r = solve_milp(_two_workers_met_an_infeasible_master(), MilpParams(force=True))
    assert (r.status.value, r.uavs, r.bound) == ("optimal", 5, 5) and r.verified
    assert any(note.startswith("the sortie model's branch-and-price ran first") for note in r.stats.notes)


def test_network_too_large_keeps_the_warm_start():
    inst = uniform_instance(2, 12, 10, 1, 1, 2)
    tiny = 1e-5  # GB: a few arcs' worth
    r = solve_milp(inst, MilpParams(force=True, memory_limit_gb=tiny, auto_resolution=False))
    assert r.status in ("feasible", "optimal") and r.verified and "GB" in r.message
    assert r.termination == "too_large"
    r = solve_milp(inst, MilpParams(force=True, warm_start=False, memory_limit_gb=tiny, auto_resolution=False))
    assert r.status == "no_solution" and r.uavs is None and r.termination == "too_large"
