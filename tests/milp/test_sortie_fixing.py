"""Reduced-cost fixing in the sortie search: the least reduced cost through each action is exact
against enumeration, a forbidden action is priced out and its columns held at 0, an optimal
schedule keeps every one of its actions, and the search with fixing proves the same optima."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavmilp import SlottedInstance, uniform_instance, verify
from uavmilp.generate import generate
from uavmilp.milp.sortie import Flight, Pricer, Sortie
from uavmilp.milp.sortie.branch import FIX, BranchMaster, BranchRow, Search, arcs_of, reduced_cost_at
from uavmilp.milp.sortie.flight import flights_of, period_of

from .test_sortie_branch import _gap, _lp, _periodic_gap, _search, _warm, all_sorties, periodic_sorties


def _sorties(inst: SlottedInstance) -> list[Flight]:
    return periodic_sorties(inst) if inst.mode == "periodic" else all_sorties(inst)


def _shape(inst: SlottedInstance) -> tuple[int, int, int]:
    slots = inst.horizon if inst.mode == "periodic" else inst.horizon + 1
    return slots, inst.subareas + 1, inst.subareas + 1


def _least_through(inst: SlottedInstance, flights, pi, w, cost) -> np.ndarray:
    """The brute force: per action, the least reduced cost of an enumerated sortie taking it."""
    out = np.full(_shape(inst), math.inf)
    for f in flights:
        rc = reduced_cost_at(inst, f, pi, w, cost)
        for a in arcs_of(f, period_of(inst)):
            out[a] = min(out[a], rc)
    return out


SMALL = [
    uniform_instance(2, 8, 5, 1, 1, 1),
    generate("random", n=3, seed=1, horizon=9),
    uniform_instance(2, 3, 4, 1, 1, 1, mode="periodic"),  # sorties that wrap round the cycle
    generate("line", n=3, horizon=8, mode="periodic"),
]


@pytest.mark.parametrize("inst", SMALL, ids=lambda i: i.name or "periodic-2")
def test_the_least_reduced_cost_through_each_action_is_exact_against_enumeration(inst):
    """Random duals and action costs, some actions at inf (forbidden): the bidirectional labelling
    gives every action the least reduced cost of a sortie taking it, inf where none does."""
    flights = _sorties(inst)
    rng = np.random.default_rng(11)
    slots, n1, _ = _shape(inst)
    pricer = Pricer(inst)
    for trial in range(3):
        pi = np.zeros((n1, slots))
        pi[1:] = rng.uniform(-0.5, 1.5, (n1 - 1, slots))
        w = rng.uniform(0.0, 0.6, slots)
        cost = None if trial == 0 else rng.uniform(-0.3, 0.5, (slots, n1, n1))
        if trial == 2:
            cost[rng.random(cost.shape) < 0.2] = math.inf
        got = pricer.arc_bounds(pi, w, cost)
        want = _least_through(inst, flights, pi, w, cost)
        assert np.array_equal(np.isfinite(got), np.isfinite(want))
        fin = np.isfinite(want)
        assert np.abs(got[fin] - want[fin]).max() < 1e-9


def test_the_pricing_never_returns_a_sortie_taking_a_forbidden_action():
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    flights = all_sorties(inst)
    rng = np.random.default_rng(5)
    slots, n1, _ = _shape(inst)
    pi = np.zeros((n1, slots))
    pi[1:, 1 : inst.horizon] = rng.uniform(0.2, 0.9, (n1 - 1, inst.horizon - 1))
    w = rng.uniform(0.0, 0.2, slots)
    cost = np.zeros((slots, n1, n1))
    cost[3:6, 1, 1] = math.inf  # no cover of subarea 1 in slots 3..5
    pr = Pricer(inst).run(pi, w, 500, arc_cost=cost, per_key=5)
    assert pr.flights
    for f in pr.flights:
        assert not any(a[1] == a[2] == 1 and 3 <= a[0] <= 5 for a in arcs_of(f))
    allowed = [f for f in flights if reduced_cost_at(inst, f, pi, w, cost) < math.inf]
    assert len(allowed) < len(flights)
    assert pr.min_rc == pytest.approx(min(reduced_cost_at(inst, f, pi, w, cost) for f in allowed), abs=1e-9)


def test_a_fix_row_holds_the_columns_taking_its_actions_at_zero_and_frees_them_after():
    inst = _gap()
    master = BranchMaster(inst, 1, 4)
    master.add(all_sorties(inst))
    master.set_rows((), 1.0)
    free = _lp(master)
    arcs = frozenset({(5, 0, 2), (7, 2, 0)})  # a departure and a flight home
    master.set_rows((BranchRow(FIX, arcs, "<=", 0),), 1.0)
    upper = np.asarray(master.h.getLp().col_upper_)[master.flight_cols]
    takes = np.array([bool(set(a) & arcs) for a in master.flight_arcs])
    assert takes.any() and not takes.all()
    assert np.all(upper[takes] == 0.0) and np.all(upper[~takes] == math.inf)
    assert not master.quantities  # a fix row is column bounds, not a row of the master
    cost = master.arc_cost(master.branch_duals())
    assert cost is not None and cost[5, 0, 2] == math.inf and cost[7, 2, 0] == math.inf
    assert np.isfinite(np.delete(cost.ravel(), np.ravel_multi_index(([5, 7], [0, 2], [2, 0]), cost.shape))).all()
    assert _lp(master) >= free - 1e-9
    master.set_rows((), 1.0)
    assert np.all(np.asarray(master.h.getLp().col_upper_)[master.flight_cols] == math.inf)
    assert _lp(master) == pytest.approx(free, abs=1e-9)


@pytest.mark.parametrize("make", [_gap, _periodic_gap])
def test_an_optimal_schedule_keeps_every_action_when_u_minus_one_is_its_fleet(make):
    """At the root LP's duals, with U - 1 = 6 (the optimum), every action an optimal schedule takes
    prices within U - 1 - LP and is not fixed; with U - 1 = 5 (no such schedule) some are."""
    inst = make()
    opt = _warm(inst)
    search = _search(inst)
    assert opt.fleet == 6 and search.upper == 6
    value, _, _, duals = search.node_lp(())
    assert value < 6
    taken = {a for f in flights_of(opt) for a in arcs_of(f, period_of(inst))}
    loose = type("Loose", (Search,), {"upper": property(lambda self: 7)})
    search.__class__ = loose
    rows = search.fix((), value, duals)
    fixed = rows[-1].arcs if rows else frozenset()
    assert not fixed & taken
    search.__class__ = Search
    rows = search.fix((), value, duals)
    assert rows and rows[-1].what == FIX and len(rows[-1].arcs) > len(fixed)


@pytest.mark.parametrize("make", [_gap, _periodic_gap])
@pytest.mark.parametrize("workers", [1, 2])
def test_the_search_with_fixing_proves_the_same_optimum(make, workers):
    inst = make()
    search = _search(inst, workers=workers, fixing=True)
    got = search.run()
    assert got.closed and got.bound == 6 and got.schedule.fleet == 6 and verify(inst, got.schedule).ok
    assert search.fixed > 0 and got.fixed == search.fixed


def test_a_childs_fix_row_holds_its_parents_actions_too():
    inst = _periodic_gap()
    search = _search(inst, fixing=True)
    value, _, _, duals = search.node_lp(())
    rows = search.fix((), value, duals)
    assert len(rows) == 1
    search.master.set_rows(rows, 1.0)
    value, _, _, duals = search.node_lp(rows)
    again = search.fix(rows, value, duals)
    assert [r.what for r in again].count(FIX) == 1 and again[-1].arcs >= rows[-1].arcs


def test_fixing_is_on_by_default_in_both_modes():
    form = Sortie()
    assert form.mode_options(_periodic_gap()).fixing and form.mode_options(_gap()).fixing
    assert not Sortie(periodic_fixing=False).mode_options(_periodic_gap()).fixing
