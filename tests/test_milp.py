"""The paper MILP against an independent exhaustive search and closed forms."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

from uavmilp import SlottedInstance, read_instance, solve, uniform_instance, verify
from uavmilp.milp import paper
from uavmilp.solver import solve_milp

from .exhaustive import closed_form_single_subarea, min_fleet
from .strategies import tiny_instances

NON_UNIFORM = SlottedInstance(
    subareas=2,
    horizon=8,
    battery=6.0,
    cover_energy=(0.0, 1.0, 1.5),
    move_energy=((0.0, 1.0, 2.0), (1.0, 0.0, 0.5), (2.0, 0.5, 0.0)),
    charge_slots=1,
    name="non-uniform-2",
)

TINY = [
    uniform_instance(1, 8, 4, 1, 1, 0),
    uniform_instance(1, 10, 5, 1, 1, 2),
    uniform_instance(2, 6, 4, 1, 1, 0),
    uniform_instance(2, 8, 5, 1, 1, 1),
    uniform_instance(3, 6, 5, 1, 1, 1),
    NON_UNIFORM,
]


def _check_against_heuristics(inst, r):
    assert r.verified
    assert verify(inst, r.schedule).ok
    for method in ("cle", "sm"):
        h = solve(inst, method)
        assert r.uavs <= h.uavs


FORMULATIONS = ("paper", "aggregated")


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("inst", TINY, ids=lambda i: i.name)
def test_milp_equals_exhaustive_search(inst, formulation):
    # force: solve the model even where a heuristic already meets the bound
    r = solve_milp(inst, formulation=formulation, force=True, warm_start="cle")
    assert r.status == "optimal"
    assert r.uavs == min_fleet(inst, limit=7)
    assert r.bound == r.uavs and r.gap == 0
    assert r.extras["warm_start_accepted"] is True
    _check_against_heuristics(inst, r)


def test_shortcut_when_a_heuristic_meets_the_bound():
    r = solve_milp(uniform_instance(4, 12, 10, 1, 1, 2))
    assert r.status == "optimal" and r.uavs == 6 and r.certified
    assert "without a MILP solve" in r.message and "variables" not in r.extras


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize(("horizon", "battery", "tc"), [(6, 4, 0), (9, 4, 1), (10, 6, 3), (3, 3, 0)])
def test_single_subarea_closed_form(horizon, battery, tc, formulation):
    inst = uniform_instance(1, horizon, battery, 1, 1, tc)
    r = solve_milp(inst, formulation=formulation, force=True)
    assert r.status == "optimal" and r.uavs == closed_form_single_subarea(inst)


def test_horizon_within_one_battery_needs_n():
    inst = uniform_instance(3, 5, 10, 1, 1, 2)  # L = 4 <= D = 8
    r = solve_milp(inst)
    assert r.status == "optimal" and r.uavs == 3


def test_symmetry_breakers_and_warm_start_do_not_change_the_optimum():
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    base = solve_milp(inst, formulation="paper", force=True).uavs
    assert solve_milp(inst, formulation="paper", symmetry=False, force=True).uavs == base
    assert solve_milp(inst, formulation="paper", warm_start=False).uavs == base


def test_time_limit_with_incumbent_is_feasible_with_bound():
    inst = uniform_instance(4, 12, 10, 1, 1, 2)
    r = solve_milp(inst, formulation="paper", time_limit=0.2, warm_start="cle")  # CLE: 8 UAVs, the optimum is 6
    assert r.status == "feasible"
    assert r.verified and r.bound is not None and r.bound < r.uavs
    assert 0 < r.gap < 1


def test_time_limit_without_incumbent_is_no_solution():
    inst = uniform_instance(4, 12, 10, 1, 1, 2)
    r = solve_milp(inst, formulation="paper", time_limit=0.0, warm_start=False)
    assert r.status == "no_solution" and r.uavs is None and not r.verified


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_infeasible_by_fleet_cap(formulation):
    r = solve_milp(uniform_instance(1, 8, 4, 1, 1, 0).with_changes(max_uavs=1), formulation=formulation)
    assert r.status == "infeasible" and r.uavs is None


def test_infeasible_battery():
    r = solve_milp(uniform_instance(2, 6, 2, 1, 1, 0))
    assert r.status == "infeasible"


def test_verifier_catches_a_broken_decoding(monkeypatch):
    real = paper.decode

    def drop_a_cover(instance, values, uavs):
        values = dict(values)
        key = next(k for k, v in values.items() if k[0] == "z" and v > 0.5)
        values[key] = 0.0
        return real(instance, values, uavs)

    monkeypatch.setattr(paper, "decode", drop_a_cover)
    r = solve_milp(uniform_instance(1, 6, 4, 1, 1, 0), formulation="paper", force=True)
    assert r.status == "error" and "BUG" in r.message and not r.verified


def test_solver_failure_is_a_status(monkeypatch):
    from uavmilp import solver as solve_mod

    def boom(*a, **k):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(solve_mod.aggregated, "build_aggregated_model", boom)
    r = solve_milp(uniform_instance(1, 6, 4, 1, 1, 0), force=True)
    assert r.status == "error" and "exploded" in r.message


def test_small_instances_in_repo_solve_optimally():
    from pathlib import Path

    for path in sorted((Path(__file__).parent.parent / "instances").glob("tiny-*.json")):
        inst = read_instance(path)
        r = solve_milp(inst, force=True)
        assert r.status == "optimal", path
        _check_against_heuristics(inst, r)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_instances())
def test_random_tiny_instances(inst):
    exact = min_fleet(inst, limit=6)
    r = solve_milp(inst, force=True)
    if exact is None:
        assert r.status in ("infeasible", "optimal")
        if r.status == "optimal":
            assert r.uavs > 6
        return
    assert r.status == "optimal" and r.uavs == exact
    assert verify(inst, r.schedule).ok
    for method in ("cle", "sm"):
        try:
            assert r.uavs <= solve(inst, method).uavs
        except Exception as exc:  # heuristics may call a subarea infeasible that chains can reach
            assert type(exc).__name__ == "InputError"


def test_warm_start_survives_the_lp_cut():
    # The LP bound (16) tightens the cut above the combinatorial bound; HiGHS
    # must still hold the warm start (17 UAVs) as its incumbent afterwards.
    from pathlib import Path

    inst = read_instance(Path(__file__).parent.parent / "instances" / "bench" / "grid-3x3-P20.json")
    r = solve_milp(inst, time_limit=8.0)
    assert r.extras["lp_bound"] == 16 and r.verified
    assert "before finding a solution" not in r.message
    assert r.uavs is not None and r.uavs <= 17
