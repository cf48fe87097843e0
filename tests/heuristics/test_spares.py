from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings

from uavmilp import read_instance, solve, uniform_instance, verify
from uavmilp.heuristics import spares

from ..exhaustive import min_fleet
from ..strategies import slotted_instances


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(slotted_instances(max_n=6))
def test_spares_schedules_verify(inst):
    r = solve(inst, "spares")
    assume(r.schedule is not None)
    rep = verify(inst, r.schedule)
    assert rep.ok and r.verified and r.uavs == rep.fleet
    assert r.uavs == r.stats.predicted_uavs
    assert r.bound is None or r.bound <= r.uavs


@pytest.mark.parametrize(
    ("n", "battery", "move", "tc"),
    [(1, 10, 1, 2), (3, 10, 1, 2), (4, 10, 1, 2), (5, 12, 2, 1), (7, 9, 1, 0), (12, 20, 1, 3), (30, 15, 1, 2)],
)
def test_uniform_equals_closed_form(n, battery, move, tc):
    d = int((battery - 2 * move) // 1)
    inst = uniform_instance(n, 3 * (d + tc + 2) + 2, battery, 1, move, tc)  # long enough to reach steady state
    r = solve(inst, "spares")
    assert r.verified
    assert r.uavs == spares.uniform_fleet(n, d, tc) == n + -(-n * (tc + 2) // d)


@pytest.mark.parametrize(
    "inst",
    [
        uniform_instance(2, 8, 5, 1, 1, 1),
        uniform_instance(2, 10, 6, 1, 1, 2),
        uniform_instance(3, 6, 5, 1, 1, 1),
        uniform_instance(2, 9, 4, 1, 1, 0),
        uniform_instance(1, 10, 5, 1, 1, 2),
    ],
    ids=lambda i: i.name,
)
def test_uniform_equals_exact_optimum(inst):
    assert solve(inst, "spares").uavs == min_fleet(inst, limit=7)


def test_spares_on_paper_instance_is_certified(paper_path):
    r = solve(read_instance(paper_path), "spares")
    assert r.verified and r.certified and r.status == "optimal"
    assert r.uavs == r.bound


def test_spares_names_an_unreachable_subarea():
    r = solve(uniform_instance(1, 6, 2, 1, 1, 0), "spares")
    assert r.status == "infeasible" and "subarea 1 cannot be covered" in r.message


def test_spares_needs_direct_relief():
    # Subarea 1 is reachable only through subarea 2 within the battery: spares cannot relieve it directly.
    from uavmilp import SlottedInstance

    move = [[0, 3, 1], [3, 0, 1], [1, 1, 0]]
    r = solve(SlottedInstance(2, 8, 5.0, (0.0, 1.0, 1.0), move, 0, name="detour"), "spares")
    assert r.status == "no_solution" and "cannot be relieved directly" in r.message
