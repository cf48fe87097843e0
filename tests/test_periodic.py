"""Periodic mode: the verifier on hand-made schedules, heuristics, the flow model.

Hand-made instance: one subarea, period P = 4, E = 4, unit energies, Tc = 0.
A sortie is out (1), two covers, home (1): two UAVs keep the subarea covered,
the closed form 1 + ceil(1 * (0 + 2) / 2) = 2.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings

from uavmilp import InputError, MilpParams, schedule_from_dict, solve, solve_milp, uniform_instance, verify
from uavmilp.bounds import combinatorial_bound
from uavmilp.heuristics.spares import uniform_fleet
from uavmilp.schedule import SCHEDULE_FORMAT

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
    assert {r for r, _, _ in rules(rep)} == {"continuity"}


def test_successor_needs_no_more_battery_than_left():
    rich = dict(AT_ONE, battery=3)
    rep = verify(INST, sched([A, B], [AT_STATION, rich], [0, 1]))
    assert ("continuity", 1, 3) in rules(rep)
    assert any("leaves battery 2" in v.message for v in rep.violations)


def test_charge_done_must_be_below_tc():
    inst = uniform_instance(1, 4, 4, 1, 1, 1, mode="periodic", name="p")
    bad = dict(AT_STATION, charge_done=1)
    rep = verify(inst, sched([A, B], [bad, AT_ONE], [0, 1]))
    assert any(v.rule == "continuity" and "charge_done" in v.message for v in rep.violations)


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


def test_network_too_large_keeps_the_warm_start():
    inst = uniform_instance(2, 12, 10, 1, 1, 2)
    tiny = 1e-5  # GB: a few arcs' worth
    r = solve_milp(inst, MilpParams(force=True, memory_limit_gb=tiny, auto_resolution=False))
    assert r.status in ("feasible", "optimal") and r.verified and "GB" in r.message
    assert r.termination == "too_large"
    r = solve_milp(inst, MilpParams(force=True, warm_start=False, memory_limit_gb=tiny, auto_resolution=False))
    assert r.status == "no_solution" and r.uavs is None and r.termination == "too_large"
