from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings

from uavmilp import InputError, discretize, read_instance, solve, uniform_instance, verify
from uavmilp.bounds import combinatorial_bound
from uavmilp.heuristics import cycles as cyc

from ..strategies import physical_instances, slotted_instances


def test_theorem2_least_k():
    # k * T_cov / n >= (n + 1) * T + Tc: n = 3, T_cov = 30, T = 2.5, Tc = 5 -> k * 10 >= 15 -> k = 2
    assert cyc.theorem2_spares(3, 30.0, 2.5, 5.0) == 2
    assert cyc.theorem2_spares(3, 45.0, 2.5, 5.0) == 1
    with pytest.raises(ValueError):
        cyc.theorem2_spares(1, 0.0, 1.0, 1.0)


def test_cle_on_paper_instance(paper_path):
    r = solve(read_instance(paper_path), "cle")
    d = r.to_dict()
    assert len(d["cycles"]) == 5
    assert d["paper_uavs"] == 21
    assert d["verified"] is True
    assert sorted(j for c in d["cycles"] for j in c["subareas"]) == list(range(1, 17))
    # uavs is the fleet of the schedule behind it, recomputed by the verifier
    inst = discretize(read_instance(paper_path))
    assert verify(inst, r.schedule).fleet == r.uavs
    assert r.uavs == 16 + sum(c["slotted_spares"] for c in d["cycles"])
    assert r.uavs >= d["paper_uavs"]


def test_sm_on_paper_instance(paper_path):
    r = solve(read_instance(paper_path), "sm")
    assert r.stats.paper_uavs == 32
    assert r.verified and r.uavs == 32


def test_slotted_cle_nearest_by_move_energy(data_dir):
    inst = read_instance(data_dir / "good-matrix-2.json")
    sol = cyc.find_cycles("cle", inst)
    assert next(j for c in sol.cycles for j in c.subareas) == 1  # cheapest from the station
    r = solve(inst, "cle")
    assert r.verified


def test_infeasible_subarea_is_named():
    inst = uniform_instance(2, 10, 2, 1, 1, 0)
    r = solve(inst, "cle")
    assert r.status == "infeasible" and r.uavs is None and "subarea 1 cannot be covered" in r.message


def test_cycle_that_cle_cannot_fly_is_no_solution_not_infeasible():
    # 0 -> 1 -> 0 costs 3 + 3 but 0 -> 2 -> 1 -> 2 -> 0 costs 1 + 1 + 1 + 1: with E = 5 subarea 1 can be covered,
    # yet CLE's direct check gives it no coverage time. That proves nothing: no_solution, not infeasible.
    from uavmilp import SlottedInstance

    move = [[0, 3, 1], [3, 0, 1], [1, 1, 0]]
    inst = SlottedInstance(2, 8, 5.0, (0.0, 1.0, 1.0), move, 0, name="detour")
    r = solve(inst, "sm")
    assert r.status == "no_solution" and r.uavs is None and "subarea 1" in r.message


def _check(instance, slotted):
    for method in ("sm", "cle"):
        r = solve(instance, method)
        assume(r.schedule is not None)  # a subarea its cycles cannot cover: infeasible or no_solution, said so
        rep = verify(slotted, r.schedule)
        assert rep.ok, rep.violations[:3]
        assert r.verified and r.uavs == rep.fleet
        bound = combinatorial_bound(slotted)
        assert bound is None or bound <= r.uavs


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(slotted_instances())
def test_slotted_heuristic_schedules_verify(inst):
    _check(inst, inst)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(physical_instances())
def test_physical_heuristic_schedules_verify(phys):
    try:
        slotted = discretize(phys)
    except InputError:
        assume(False)
    _check(phys, slotted)
