"""Branch-and-price on the sortie formulation: node LPs price exactly under branching rows, the
search proves optima the root bound misses (the aggregated model agrees), and an open tree says so."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from uavmilp import SlottedInstance, solve, uniform_instance, verify
from uavmilp.bounds import combinatorial_bound
from uavmilp.energy import tolerance
from uavmilp.generate import generate
from uavmilp.milp.params import MilpParams
from uavmilp.milp.sortie import Flight, Pricer, Sortie
from uavmilp.milp.sortie.branch import BranchMaster, BranchRow, Search, arcs_of, reduced_cost_at
from uavmilp.progress import silent
from uavmilp.schedule import COVER, MOVE


def _gap() -> SlottedInstance:
    """The sortie LP is 5.0 here, the optimum 6 (the aggregated model's MIP proves it)."""
    return generate("random", n=3, seed=1, horizon=14)


def all_sorties(inst: SlottedInstance) -> list[Flight]:
    """Every sortie, by depth-first search in the verifier's arithmetic (battery >= -eps after
    each action, covers in slots 1..T-1): the brute force the labelling must agree with."""
    n, horizon = inst.subareas, inst.horizon
    eps = tolerance(inst.battery)
    out: list[Flight] = []

    def go(d: int, t: int, loc: int, b: float, acts: list) -> None:
        if b - float(inst.move[loc, 0]) >= -eps:
            out.append(Flight(d, t, (*acts, (MOVE, loc, 0))))
        if t == horizon:
            return
        for j in range(1, n + 1):
            if j == loc and not 1 <= t <= horizon - 1:
                continue
            nb = b - float(inst.cover[j] if j == loc else inst.move[loc, j])
            if nb >= -eps:
                go(d, t + 1, j, nb, [*acts, (COVER, j, 0) if j == loc else (MOVE, loc, j)])

    for d in range(horizon):
        for j in range(1, n + 1):
            b = float(inst.battery) - float(inst.move[0, j])
            if b >= -eps:
                go(d, d + 1, j, b, [(MOVE, 0, j)])
    return out


def _warm(inst: SlottedInstance):
    return solve(inst, "spares").schedule


def _search(inst: SlottedInstance, deadline: float = math.inf, **kw) -> Search:
    warm = _warm(inst)
    root = Sortie(branch=False, threads=1).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=warm, time_limit_s=30, progress=silent()
    )
    assert root.bound is not None
    return Search(inst, [], warm, root.bound, deadline, silent(), **kw)


def test_pricing_with_arc_costs_finds_the_least_reduced_cost_of_every_sortie():
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    flights = all_sorties(inst)
    rng = np.random.default_rng(7)
    pricer = Pricer(inst)
    for _ in range(5):
        pi = np.zeros((inst.subareas + 1, inst.horizon + 1))
        pi[1:, 1 : inst.horizon] = rng.uniform(0, 0.6, (inst.subareas, inst.horizon - 1))
        w = rng.uniform(0, 0.2, inst.horizon + 1)
        arc = rng.uniform(-0.3, 0.3, (inst.horizon + 1, inst.subareas + 1, inst.subareas + 1))
        brute = min(reduced_cost_at(inst, f, pi, w, arc) for f in flights)
        pr = pricer.run(pi, w, 50, arc_cost=arc)
        assert pr.min_rc == pytest.approx(brute, abs=1e-9)
        for f, rc in zip(pr.flights, pr.rcs):
            assert reduced_cost_at(inst, f, pi, w, arc) == pytest.approx(rc, abs=1e-9)


def _lp(master: BranchMaster) -> float:
    got = master.solve_lp(30.0)
    assert got is not None
    return got[0]


def _node_lps_match_the_lp_over_every_sortie(
    inst: SlottedInstance, flights: list[Flight], order: tuple[str, ...]
) -> tuple[BranchRow, BranchRow]:
    """The root's branching pair (as the search would choose it): each child's LP by column
    generation equals the LP over ``flights`` (every sortie) under the same row; returns the pair."""
    search = _search(inst, order=order)
    value, x, in_use, _ = search.node_lp(())
    support = [(f, float(v)) for f, v in zip(search.master.flights, x[search.master.flight_cols]) if v > 1e-9]
    pair = search.choose(support)
    assert pair is not None and not in_use
    full = BranchMaster(inst, 1, 4)
    full.add(flights)
    full.set_rows((), 1.0)
    assert _lp(full) == pytest.approx(value, abs=1e-7)
    moved = 0
    for row in pair:
        node_value, _, node_in_use, _ = search.node_lp((row,))
        full.set_rows((row,), 1e4)
        brute = _lp(full)
        assert not node_in_use and not full.art_in_use()
        assert node_value == pytest.approx(brute, abs=1e-7)
        moved += node_value > value + 1e-7
    assert moved >= 1  # the rows bite: the test compares constrained LPs, not the root's twice
    return pair


@pytest.mark.parametrize("order", [("depart",), ("arrive",), ("move",)])
def test_a_node_lp_by_column_generation_equals_the_lp_over_every_sortie(order):
    inst = _gap()
    pair = _node_lps_match_the_lp_over_every_sortie(inst, all_sorties(inst), order)
    assert pair[0].what == order[0]


def test_branch_rows_count_the_sorties_using_their_actions():
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    f = all_sorties(inst)[3]
    arcs = arcs_of(f)
    assert arcs[0] == (f.depart, 0, f.actions[0][2]) and arcs[-1][2] == 0 and arcs[-1][0] == f.arrive
    master = BranchMaster(inst, 1, 4)
    master.add([f])
    row = BranchRow("depart", frozenset((f.depart, 0, j) for j in (1, 2)), "<=", 0)
    master.set_rows((row,), 1.0)
    rows, coef = master.column_of(f)
    assert master.rows in set(rows.tolist()) and coef[list(rows).index(master.rows)] == 1.0


def test_a_node_change_solves_by_the_dual_simplex_and_new_columns_by_the_primal():
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    flights = all_sorties(inst)
    master = BranchMaster(inst, 1, 4)
    master.add(flights[:5])

    def strategy() -> int:
        return int(master.h.getOptionValue("simplex_strategy")[1])

    assert strategy() == 4
    row = BranchRow("depart", frozenset((flights[0].depart, 0, j) for j in (1, 2)), "<=", 0)
    master.set_rows((row,), 1.0)
    assert strategy() == 1  # bounds changed: the basis is dual feasible
    master.add(flights[5:9])
    assert strategy() == 4  # columns added: the basis is primal feasible
    master.set_rows((row,), 1.0)
    master.set_art_cost(10.0)
    assert strategy() == 4  # costs changed: primal feasible again
    master.add(flights[:5])
    master.set_rows((), 10.0)
    assert strategy() == 1


def test_a_master_infeasible_over_its_sorties_is_relaxed_on_its_cover_rows_once():
    """One sortie cannot cover every slot of uniform-2-T8 exactly once: HiGHS finds the restricted
    master infeasible, which says nothing about the node. relax_cover gives each cover row two
    artificials (once): the LP is then feasible, with the artificials in use, at the artificials'
    cost, and the MIP copy still holds them at 0."""
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    master = BranchMaster(inst, 1, 4)
    master.add(all_sorties(inst)[:1])
    assert master.solve_lp(60.0) is None and master.lp_infeasible()
    assert master.relax_cover() and not master.relax_cover()
    lp = master.solve_lp(60.0)
    assert lp is not None and not master.lp_infeasible() and master.art_in_use()
    assert len(master.art_cols) == 2 * master.n_cover
    copy = master.mip_copy(0.0, 10.0)
    uppers = np.asarray(copy.getLp().col_upper_)
    assert (uppers[master.art_cols] == 0).all()


def test_a_saved_basis_is_restored_after_the_master_grew_and_is_optimal_again():
    """Columns and a branching row added after the save: the restored basis takes them as
    nonbasic at 0 and basic, and is optimal for the old rows (no simplex iteration)."""
    inst = _gap()
    flights = all_sorties(inst)
    master = BranchMaster(inst, 1, 4)
    master.add(flights[::3])
    master.set_rows((), 1.0)
    value = _lp(master)
    saved = master.save_basis()
    assert len(saved.cols) == master.h.getNumCol() and len(saved.rows) == master.h.getNumRow()
    x = np.asarray(master.h.getSolution().col_value)
    support = [f for f, v in zip(master.flights, x[master.flight_cols]) if v > 1e-6]
    d = support[0].depart
    row = BranchRow("depart", frozenset((d, 0, j) for j in range(1, inst.subareas + 1)), "<=", 0)
    master.set_rows((row,), 1e4)
    assert _lp(master) > value + 1e-7  # the row moved the basis
    master.add(flights[1::3])  # more columns, none of them in the saved basis
    master.set_rows((), 1.0)
    master.restore_basis(saved)
    assert master.h.getBasis().valid
    master.h.changeColsBounds(  # the new columns out, so the old basis is optimal again
        len(master.flights) - len(flights[::3]),
        np.array(master.flight_cols[len(flights[::3]) :], dtype=np.int32),
        np.zeros(len(master.flights) - len(flights[::3])),
        np.zeros(len(master.flights) - len(flights[::3])),
    )
    assert _lp(master) == pytest.approx(value, abs=1e-9)
    assert master.h.getInfo().simplex_iteration_count == 0  # HiGHS counts per run


def test_every_child_starts_from_its_parents_basis():
    search = _search(_gap(), node_limit=1)
    search.run()
    assert len(search.heap) == 2
    starts = {id(n.start) for n in search.heap}
    assert len(starts) == 1 and search.heap[0].start is not None
    assert len(search.heap[0].start.rows) <= search.master.h.getNumRow()


def test_the_search_proves_the_optimum_the_root_bound_misses():
    inst = _gap()
    agg = solve(inst, "milp")
    assert agg.status == "optimal"
    root = Sortie(branch=False).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=30, progress=silent()
    )
    assert root.bound is not None and root.bound < agg.uavs and root.nodes == 0 and not root.tree_closed
    r = solve(inst, "milp", MilpParams(formulation="sortie"))
    assert (r.status, r.uavs, r.bound) == ("optimal", agg.uavs, agg.uavs)
    assert str(r.bound_source) == "descent"
    step = r.stats.descent[-1]
    assert (step.fleet, step.outcome) == (agg.uavs - 1, "infeasible")
    assert (step.engine, step.model) == ("branch-and-price", "sortie")
    assert r.stats.nodes and r.stats.nodes >= 1 and r.stats.lp_bound == root.bound
    assert verify(inst, r.schedule).ok


def test_a_node_limit_leaves_the_tree_open_with_a_valid_bound():
    inst = _gap()
    out = Sortie(node_limit=1).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=30, progress=silent()
    )
    assert out.nodes == 1 and out.open_nodes == 2 and not out.tree_closed
    assert out.bound == 5 and out.schedule is not None and out.schedule.fleet == 6
    assert out.open_share == 1.0  # the root split into two halves, both open


def test_the_open_share_of_the_tree_never_grows_and_is_0_once_it_closes():
    """One worker solves the same tree one node further each time: a split keeps its node's weight
    (two halves) and a settled node takes its own away, so the share left open only falls."""
    inst = _gap()
    shares = []
    for k in range(1, 60):
        got = _search(inst, node_limit=k).run()
        shares.append(got.open_share)
        if got.closed:
            break
    assert got.closed and got.open_nodes == 0 and shares[-1] == 0.0
    assert shares[0] == 1.0 and len(shares) >= 3
    assert all(later <= earlier for earlier, later in itertools.pairwise(shares))
    assert any(0.0 < s < 1.0 for s in shares)  # some node was settled before the last


def test_a_deadline_in_the_past_gives_the_root_bound_and_an_open_tree():
    search = _search(_gap(), deadline=time.perf_counter())
    got = search.run()
    assert (got.closed, got.open_nodes, got.bound, got.nodes) == (False, 1, search.root_bound, 0)
    assert got.open_share == 1.0 and "1 open (1 of the tree)" in got.message
    assert got.schedule.fleet == 6


def test_a_time_limit_in_the_search_gives_feasible_and_a_bound_below_the_optimum(monkeypatch):
    """The search's first node runs out of time: the result is feasible, with the root's bound."""
    import uavmilp.milp.sortie.branch as branch

    monkeypatch.setattr(branch.Search, "left", lambda self: -1.0)
    r = solve(_gap(), "milp", MilpParams(formulation="sortie", time_limit_s=30))
    assert r.status == "feasible" and r.uavs == 6 and r.bound == 5 and r.verified


@pytest.mark.parametrize(("workers", "processes"), [(1, False), (2, False), (2, True)])
def test_an_interrupt_in_the_search_returns_the_incumbent_and_the_proven_bound(monkeypatch, workers, processes):
    """The third pricing run raises KeyboardInterrupt (with two workers, in whichever prices third
    in this process): every worker ends, the outcome keeps the incumbent and the root's bound, and
    no worker process is left running (uavmilp.milp.sortie.remote)."""
    search = _search(_gap(), workers=workers, processes=processes)
    calls = [0]
    original = Pricer.run

    def stop_on_third(self, *a, **kw):
        calls[0] += 1
        if calls[0] == 3:
            raise KeyboardInterrupt
        return original(self, *a, **kw)

    monkeypatch.setattr(Pricer, "run", stop_on_third)
    got = search.run()
    assert got.interrupted and not got.closed and got.open_nodes >= 1
    assert got.bound == 5 and got.schedule.fleet == 6
    assert all(w.remote.proc.poll() is not None for w in search.workers if w.remote is not None)


def test_without_a_time_limit_the_tree_closes_at_the_optimum():
    inst = _gap()
    out = Sortie().solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=None, progress=silent()
    )
    assert out.tree_closed and out.open_nodes == 0 and out.bound == 6 and out.search_fleet == 6
    assert out.root_bound == 5 and out.nodes >= 3  # the root and both children of its branching


def test_a_node_the_scheme_cannot_split_stays_open_unless_its_mip_meets_its_bound(monkeypatch):
    """With no flow to branch on (as when every flow is integral but the sorties are not), the node's
    restricted master MIP finds no 5-UAV schedule: the node stays open and optimality is not claimed."""
    search = _search(_gap())
    monkeypatch.setattr(Search, "choose", lambda self, support, rows=(): None)
    got = search.run()
    assert (got.closed, got.open_nodes, got.bound, got.nodes) == (False, 1, 5, 1)
    assert "stay open" in got.message and got.schedule.fleet == 6


def test_strong_branching_takes_the_flow_whose_weaker_child_lp_is_highest_and_restores_the_node():
    inst = _gap()
    search = _search(inst, strong=4)
    _, x, _, _ = search.node_lp(())
    master = search.master
    support = [(f, float(v)) for f, v in zip(master.flights, x[master.flight_cols]) if v > 1e-9]
    chosen = search.choose(support, ())
    assert chosen is not None and master.branch == ()  # the node's own rows are back
    # The candidates, as choose ranks them, and each child's restricted master LP by hand.
    search.strong = 1
    first = search.choose(support, ())
    flow: dict = {}
    for f, v in support:
        for a in arcs_of(f):
            flow[a] = flow.get(a, 0.0) + v
    moves = [(frozenset([a]), v) for a, v in sorted(flow.items()) if a[1] != a[2]]
    cands = Search.most_fractional(moves, 4)
    assert len(cands) == 4 and first is not None and first[0].arcs == cands[0][0]
    keys = {}
    for q, v in cands:
        vals = []
        for child in (BranchRow("move", q, "<=", math.floor(v)), BranchRow("move", q, ">=", math.ceil(v))):
            master.set_rows((child,), master.art_cost)
            vals.append(_lp(master))
        keys[q] = (min(vals), max(vals))
    assert keys[chosen[0].arcs][0] == pytest.approx(max(k[0] for k in keys.values()), abs=1e-9)
    assert chosen[0].arcs != first[0].arcs  # here the most fractional flow is not the strongest
    assert chosen[0].sense == "<=" and chosen[1].sense == ">=" and chosen[1].rhs == chosen[0].rhs + 1


def test_a_trial_lp_stopped_early_is_below_the_child_lp_and_the_limit_is_lifted_after():
    inst = _gap()
    search = _search(inst)
    _, x, _, _ = search.node_lp(())
    master = search.master
    support = [(f, float(v)) for f, v in zip(master.flights, x[master.flight_cols]) if v > 1e-9]
    search.strong = 1
    pair = search.choose(support, ())
    assert pair is not None
    lows, fulls = [], []
    for child in pair:
        master.set_rows((child,), master.art_cost)
        lows.append(master.trial_lp(30.0, 1))
        assert master.h.getOptionValue("simplex_iteration_limit")[1] == 2**31 - 1
        full = master.trial_lp(30.0)  # no limit: the child's restricted master LP at its optimum
        assert full is not None and full == pytest.approx(_lp(master), abs=1e-9)
        fulls.append(full)
        master.set_rows((), master.art_cost)
        _lp(master)  # back at the parent's basis for the next child
    assert all(lo is not None for lo in lows)
    # From the parent's dual feasible basis the dual simplex only raises the objective.
    assert all(lo <= full + 1e-9 for lo, full in zip(lows, fulls))
    assert any(lo < full - 1e-9 for lo, full in zip(lows, fulls))  # one iteration did not finish one


def test_strong_branching_needs_one_candidate_at_least():
    from uavmilp.errors import InputError

    with pytest.raises(InputError, match="strong_branching"):
        Sortie(strong_branching=0)
    with pytest.raises(InputError, match="trial_iterations"):
        Sortie(trial_iterations=0)


@pytest.mark.parametrize("strong", [1, 3])
def test_the_search_proves_the_optimum_with_and_without_strong_branching(strong):
    inst = _gap()
    out = Sortie(strong_branching=strong).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=30, progress=silent()
    )
    assert out.tree_closed and out.bound == 6 and out.nodes >= 1


def test_an_unknown_branching_family_is_an_input_error():
    from uavmilp.errors import InputError

    with pytest.raises(InputError, match="branch_order"):
        Sortie(branch_order=("stay",))
    with pytest.raises(InputError, match="branch_order"):
        Sortie(branch_order=())


@pytest.mark.parametrize("order", [("depart", "arrive", "move"), ("arrive",), ("move",)])
def test_every_branching_order_proves_the_same_optimum(order):
    """Departures or arrivals alone may leave nodes the scheme cannot split: those stay open."""
    inst = _gap()
    out = Sortie(branch_order=order).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=30, progress=silent()
    )
    assert out.bound is not None and out.bound <= 6
    if len(order) == 3 or order == ("move",):
        assert out.tree_closed and out.bound == 6


def test_an_interrupt_before_the_first_node_keeps_the_root_bound():
    search = _search(_gap())
    got = search.finish(interrupted=True)
    assert got.interrupted and not got.closed and got.open_nodes == 1 and got.bound == 5


def periodic_sorties(inst: SlottedInstance) -> list[Flight]:
    """Every sortie the periodic pricing ranges over, by depth-first search: departures in 0..P-1,
    covers in any slot, home by the pricer's last unrolled slot (the brute force for periodic mode)."""
    n, last = inst.subareas, Pricer(inst).last
    eps = tolerance(inst.battery)
    out: list[Flight] = []

    def go(d: int, t: int, loc: int, b: float, acts: list) -> None:
        if b - float(inst.move[loc, 0]) >= -eps:
            out.append(Flight(d, t, (*acts, (MOVE, loc, 0))))
        if t >= last:
            return
        for j in range(1, n + 1):
            nb = b - float(inst.cover[j] if j == loc else inst.move[loc, j])
            if nb >= -eps:
                go(d, t + 1, j, nb, [*acts, (COVER, j, 0) if j == loc else (MOVE, loc, j)])

    for d in range(inst.horizon):
        for j in range(1, n + 1):
            go(d, d + 1, j, float(inst.battery) - float(inst.move[0, j]), [(MOVE, 0, j)])
    return out


def _periodic_gap() -> SlottedInstance:
    """Periodic, P = 8: the sortie root bound is 5, the optimum 6 (the aggregated model proves it)."""
    return generate("random", n=3, seed=2, horizon=8, mode="periodic")


def test_periodic_pricing_with_arc_costs_on_the_cycle_is_exact_against_enumeration():
    """Arc costs on the cycle's (slot mod P, src, dst), charged at every pass: the pricing's least
    reduced cost is the least over every sortie it ranges over, wrapping ones included."""
    inst = uniform_instance(2, 3, 4, 1, 1, 1, mode="periodic")
    flights = periodic_sorties(inst)
    assert max(f.arrive - f.depart for f in flights) >= inst.horizon  # sorties that pass a slot twice
    rng = np.random.default_rng(3)
    pricer = Pricer(inst)
    n, p = inst.subareas, inst.horizon
    for _ in range(5):
        pi = rng.uniform(-0.3, 0.8, (n + 1, p))
        w = rng.uniform(0, 0.3, p)
        arc = rng.uniform(-0.4, 0.4, (p, n + 1, n + 1))
        brute = min(reduced_cost_at(inst, f, pi, w, arc) for f in flights)
        pr = pricer.run(pi, w, 50, arc_cost=arc, per_key=3)
        assert pr.min_rc == pytest.approx(brute, abs=1e-9)
        for f, rc in zip(pr.flights, pr.rcs, strict=True):
            assert reduced_cost_at(inst, f, pi, w, arc) == pytest.approx(rc, abs=1e-9)


def test_periodic_branch_rows_count_every_pass_of_a_wrapping_sortie():
    """A sortie longer than P takes the move 1 -> 2 in slot 1 mod 3 twice: coefficient 2 in that
    row, whether the row exists before the column or is added after it."""
    inst = uniform_instance(2, 3, 10, 1, 1, 1, mode="periodic")
    acts = ((MOVE, 0, 1), (MOVE, 1, 2), (MOVE, 2, 1), (COVER, 1, 0), (MOVE, 1, 2), (MOVE, 2, 0))
    f = Flight(0, 5, acts)
    assert arcs_of(f, 3) == ((0, 0, 1), (1, 1, 2), (2, 2, 1), (0, 1, 1), (1, 1, 2), (2, 2, 0))
    row = BranchRow("move", frozenset([(1, 1, 2)]), "<=", 0)
    for first in ("row", "column"):
        master = BranchMaster(inst, 1, 4)
        if first == "row":
            master.set_rows((row,), 1.0)
            master.add([f])
            rows, coef = master.column_of(f)
            assert dict(zip(rows.tolist(), coef.tolist()))[master.rows] == 2.0
        else:
            master.add([f])
            master.set_rows((row,), 1.0)
        lp = master.h.getLp()
        col = master.flight_cols[0]
        start, stop = lp.a_matrix_.start_[col], lp.a_matrix_.start_[col + 1]
        entries = dict(zip(lp.a_matrix_.index_[start:stop], lp.a_matrix_.value_[start:stop]))
        assert entries[master.rows] == 2.0
    y = np.array([-0.5])
    cost = master.arc_cost(y)
    assert cost is not None and cost.shape == (3, 3, 3) and cost[1, 1, 2] == 0.5


@pytest.mark.parametrize("order", [("depart",), ("move",)])
def test_a_periodic_node_lp_by_column_generation_equals_the_lp_over_every_sortie(order):
    inst = generate("random", n=2, seed=1, horizon=6, mode="periodic")
    pair = _node_lps_match_the_lp_over_every_sortie(inst, periodic_sorties(inst), order)
    assert pair[0].what == order[0]


def test_the_periodic_search_proves_the_optimum_the_root_bound_misses():
    """random-3-s2-P8: the root bound is 5, the optimum 6; the search closes its tree at 6, and the
    aggregated model (which proves by MIP) agrees."""
    inst = _periodic_gap()
    root = Sortie(branch=False, threads=1).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=20, progress=silent()
    )
    assert root.bound == 5 and root.nodes == 0
    r = solve(inst, "milp", MilpParams(formulation="sortie", force=True, threads=1, time_limit_s=20))
    assert (r.status.value, r.uavs, r.bound) == ("optimal", 6, 6) and r.verified
    assert r.stats is not None and r.stats.nodes and r.stats.lp_bound == 5
    step = r.stats.descent[-1]
    assert (step.fleet, step.outcome, step.engine) == (5, "infeasible", "branch-and-price")
    assert r.schedule is not None and r.schedule.mode == "periodic" and verify(inst, r.schedule).ok
    exact = solve(inst, "milp", MilpParams(threads=1, time_limit_s=20))
    assert exact.status.value == "optimal" and exact.uavs == 6


def test_a_periodic_node_solution_is_decoded_verified_and_becomes_the_incumbent():
    """random-2-s1-P6: the root's restricted master MIP has 5 UAVs, the bound is 4; a node's integer
    solution, decoded into a cyclic schedule with 4 UAVs, passes the verifier and closes the tree."""
    inst = generate("random", n=2, seed=1, horizon=6, mode="periodic")
    warm = _warm(inst)
    assert warm is not None and warm.fleet == 5
    # No dive: it finds the 4 at the root (tests/milp/test_sortie_dive.py), and this is about the nodes.
    out = Sortie(threads=1, periodic_dive_share=0.0).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=warm, time_limit_s=20, progress=silent()
    )
    assert out.root_bound == 4 and out.tree_closed and out.bound == 4 and out.nodes >= 1
    assert out.schedule is not None and out.schedule.fleet == 4 and out.schedule.mode == "periodic"
    assert verify(inst, out.schedule).ok


def test_a_periodic_node_the_scheme_cannot_split_goes_to_its_mip_and_stays_open(monkeypatch):
    """random-3-s2-P8 with no flow to branch on: the root node's restricted master MIP (F <= 5, its
    solutions decoded periodically and verified) finds no 5-UAV schedule, as there is none (the
    optimum is 6): the node stays open at 5 and optimality is not claimed."""
    search = _search(_periodic_gap())
    monkeypatch.setattr(Search, "choose", lambda self, support, rows=(): None)
    got = search.run()
    assert (got.closed, got.open_nodes, got.bound, got.nodes) == (False, 1, 5, 1)
    assert "stay open" in got.message and got.schedule.fleet == 6


def test_a_periodic_search_out_of_time_gives_feasible_and_the_root_bound(monkeypatch):
    """The search's first node runs out of time: feasible at the incumbent, the root's bound 5 (the
    optimum is 6)."""
    import uavmilp.milp.sortie.branch as branch

    monkeypatch.setattr(branch.Search, "left", lambda self: -1.0)
    r = solve(_periodic_gap(), "milp", MilpParams(formulation="sortie", force=True, threads=1, time_limit_s=20))
    assert r.status.value == "feasible" and r.uavs == 6 and r.bound == 5 and r.verified


def test_a_periodic_time_limit_leaves_the_tree_open_with_a_valid_bound():
    """grid-3x3-P24 (optimum 16, tests/milp/test_sortie_cycle.py): without the time-reversal split
    (which closes it in about 2.4 s), three seconds are not enough to close the tree; the answer is
    feasible, its bound the root's 15, and nodes ran."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    out = Sortie(threads=1, mirror=False).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=_warm(inst), time_limit_s=3.0, progress=silent()
    )
    assert out.nodes >= 1 and out.open_nodes >= 1 and not out.tree_closed
    assert out.bound == 15 and out.schedule is not None and out.schedule.fleet >= 16
    assert verify(inst, out.schedule).ok


@pytest.mark.slow
def test_line_4_p8_is_proven_at_8_by_both_models():
    inst = generate("line", n=4, horizon=8, mode="periodic")
    for form in ("aggregated", "sortie"):
        r = solve(inst, "milp", MilpParams(formulation=form, force=True, threads=1, time_limit_s=120))
        assert (r.status.value, r.uavs, r.bound) == ("optimal", 8, 8)


def test_the_sortie_racer_runs_beside_a_two_core_search_and_the_answer_is_proven():
    """random-3-s1-T14: the aggregated LP leaves a gap, so with two cores the sortie model's
    branch-and-price races beside the descent; whichever proves first, the result is the optimum 6
    with the racer's note, and its verified schedule. With ``sortie_racer=False`` or one core,
    no racer runs."""
    inst = _gap()
    raced = solve(inst, "milp", MilpParams(threads=2, force=True, time_limit_s=30))
    assert raced.status.value == "optimal" and raced.uavs == 6 and raced.bound == 6 and raced.verified
    assert raced.stats is not None and any("the sortie model raced beside" in n for n in raced.stats.notes)
    for params in (MilpParams(threads=2, force=True, sortie_racer=False), MilpParams(threads=1, force=True)):
        alone = solve(inst, "milp", params)
        assert alone.uavs == 6 and alone.stats is not None
        assert not any("raced beside" in n for n in alone.stats.notes)


def test_in_periodic_mode_the_sortie_search_takes_every_core_instead_of_racing():
    """random-3-s2-P8 (optimum 6, the sortie root bound 5): where the sortie model would race beside a
    two-core periodic search, its branch-and-price runs on both cores instead, and the descent does
    not run; the answer is the proven optimum with a verified cyclic schedule."""
    inst = _periodic_gap()
    handed = solve(inst, "milp", MilpParams(threads=2, force=True, time_limit_s=30))
    assert handed.status.value == "optimal" and handed.uavs == 6 and handed.bound == 6 and handed.verified
    assert handed.schedule is not None and handed.schedule.mode == "periodic"
    stats = handed.stats
    assert stats is not None and stats.formulation == "aggregated" and stats.search == "branch-and-price"
    assert any("ran on 2 cores instead of racing" in n for n in stats.notes)
    assert [(s.fleet, s.outcome, s.engine) for s in stats.descent] == [(5, "infeasible", "branch-and-price")]
    assert str(handed.bound_source) == "descent"
    alone = solve(inst, "milp", MilpParams(threads=2, force=True, time_limit_s=30, sortie_racer=False))
    assert alone.uavs == 6 and alone.stats is not None and alone.stats.search != "branch-and-price"
    assert not any("instead of racing" in n or "raced beside" in n for n in alone.stats.notes)


def test_the_racers_answer_combines_the_better_schedule_and_the_larger_bound():
    """`_combine`: the main search left [5, 7] with the warm start; the racer proved 6 with a schedule
    of 6 (verified here): optimal, bound from the racer, both proof logs kept."""
    from uavmilp.milp.solve import MilpOutcome, _combine
    from uavmilp.progress import Clock
    from uavmilp.result import BoundSource, MilpStats, ProofStep, Termination
    from uavmilp.schedule import schedule_from_dict

    inst = _gap()
    six = solve(inst, "milp", MilpParams(threads=1, force=True)).schedule
    assert six is not None and six.fleet == 6
    # The same schedule with one more UAV that flies out to subarea 1 and straight back (it verifies).
    data = six.to_dict()
    tc = inst.charge_slots
    data["actions"].append(["move:0>1", "move:1>0", *["charge"] * tc, *["idle"] * (inst.slots - 2 - tc)])
    seven = schedule_from_dict(data)
    assert seven.fleet == 7 and verify(inst, seven).ok
    step = ProofStep(5, "infeasible", "branch-and-price", "sortie", 3, 0.1)
    main = MilpOutcome(seven, False, 5, BoundSource.LP, Termination.TIME_LIMIT, None, "", MilpStats("aggregated"))
    side = MilpOutcome(
        six, True, 6, BoundSource.DESCENT, Termination.OPTIMAL, None, "", MilpStats("sortie", descent=(step,))
    )

    class _R:  # what _combine reads of a run
        instance, clock = inst, Clock()

    out = _combine(_R(), main, side)  # type: ignore[arg-type]
    assert out.schedule is six and out.from_model and (out.bound, out.bound_source) == (6, BoundSource.DESCENT)
    assert out.termination == Termination.OPTIMAL and out.stats is not None and out.stats.descent == (step,)
    assert any("the sortie racer proved it first" in n for n in out.stats.notes)


# --------------------------------------------------------------------------- several workers


@pytest.mark.parametrize("make", [_gap, _periodic_gap])
def test_two_workers_share_the_tree_and_prove_the_same_optimum(make):
    """random-3-s1-T14 and random-3-s2-P8 (both 5 at the root, 6 optimal): two threads, each with its
    own master, close the tree at 6, and their schedule is verified."""
    inst = make()
    search = _search(inst, workers=2)
    got = search.run()
    assert got.closed and got.bound == 6 and got.schedule.fleet == 6 and verify(inst, got.schedule).ok
    assert len(search.workers) == 2 and search.workers[1].master is not search.workers[0].master
    assert got.nodes >= 3 and got.open_nodes == 0 and got.open_share == 0.0


def test_a_node_limit_holds_across_workers():
    got = _search(_gap(), workers=2, node_limit=2).run()
    assert got.nodes <= 3 and not got.closed and got.bound == 5  # a worker may be mid-node at the limit


def test_workers_must_be_a_positive_count():
    from uavmilp.errors import InputError

    inst = _gap()
    with pytest.raises(InputError, match="workers"):
        Sortie().solve(inst, fleet_bound=1, warm=_warm(inst), time_limit_s=5, progress=silent(), workers=0)


def test_a_worker_that_fails_ends_the_search_with_its_node_open(monkeypatch):
    """An unexpected error in a worker's node (here below the root, with no deadline): the search
    ends at once instead of waiting for that node, which counts as open, so the bound stays the
    root's and the message names the error."""
    original = Search.solve_node

    def fail(self, node):
        if node.neg_depth < 0:
            raise RuntimeError("a bug")
        return original(self, node)

    monkeypatch.setattr(Search, "solve_node", fail)
    got = _search(_gap(), workers=2).run()
    assert not got.closed and not got.interrupted and got.open_nodes >= 1
    assert got.bound == 5 and got.schedule.fleet == 6
    assert "a worker ended on an error, its node open: RuntimeError: a bug" in got.message


# --------------------------------------------------------------------------- column management


def _solved_with_a_row() -> tuple[BranchMaster, BranchRow]:
    """random-3-s1-T14's master over every sortie, under one branching row (so artificial
    columns sit among the sorties' columns), at its LP optimum."""
    inst = _gap()
    master = BranchMaster(inst, 1, 4)
    master.add(all_sorties(inst))
    master.set_rows((), 1.0)
    _lp(master)
    x = np.asarray(master.h.getSolution().col_value)
    d = next(f for f, v in zip(master.flights, x[master.flight_cols]) if v > 1e-6).depart
    row = BranchRow("depart", frozenset((d, 0, j) for j in range(1, 4)), "<=", 0)
    master.set_rows((row,), 1e4)
    _lp(master)
    return master, row


def _droppable(master: BranchMaster) -> np.ndarray:
    """The sorties' columns nonbasic at 0 with a positive reduced cost."""
    import highspy

    cols = np.asarray(master.flight_cols)
    status = master.h.getBasis().col_status
    rc = np.asarray(master.h.getSolution().col_dual)
    return np.array([c for c in cols if status[c] != highspy.HighsBasisStatus.kBasic and rc[c] > 1e-6], np.int32)


def test_dropping_nonbasic_columns_keeps_the_optimum_the_indices_and_lets_them_be_priced_again():
    master, _ = _solved_with_a_row()
    value, before = _lp(master), list(master.flights)
    cols = _droppable(master)
    assert 0 < len(cols) < len(before)
    dropped = [f for f, c in zip(before, master.flight_cols) if c in set(cols.tolist())]
    keep = master.drop(cols)
    assert int(keep.sum()) == master.columns == master.h.getNumCol()
    assert len(master.flights) == len(master.flight_cols) == len(master.flight_arcs) == len(before) - len(cols)
    lp = master.h.getLp()
    cost = np.asarray(lp.col_cost_)
    assert np.all(cost[master.art_cols] == master.art_cost) and np.all(cost[master.flight_cols] == 0.0)
    start, index, val = (np.asarray(a) for a in (lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_))
    for f, c in zip(master.flights[::7], master.flight_cols[::7]):  # each sortie still owns its column
        rows, coef = master.column_of(f)
        got = dict(zip(index[start[c] : start[c + 1]].tolist(), val[start[c] : start[c + 1]].tolist()))
        assert got == dict(zip(rows.tolist(), coef.tolist()))
    assert _lp(master) == pytest.approx(value, abs=1e-9)
    assert master.h.getInfo().simplex_iteration_count == 0  # the basis survived the drop
    assert master.add(dropped) == len(dropped)  # their keys were released: pricing may bring them back


def test_a_saved_basis_remapped_after_a_drop_is_optimal_again():
    master, row = _solved_with_a_row()
    value = _lp(master)
    saved = master.save_basis()
    master.set_rows((), 1.0)
    _lp(master)  # the basis moves away from the saved one
    cols = np.intersect1d(_droppable(master), _nonbasic_in(saved))
    assert len(cols)
    keep = master.drop(cols)
    master.set_rows((row,), 1e4)
    master.restore_basis(saved.without(keep))
    assert master.h.getBasis().valid
    assert _lp(master) == pytest.approx(value, abs=1e-9)
    assert master.h.getInfo().simplex_iteration_count == 0


def _nonbasic_in(saved) -> np.ndarray:
    import highspy

    return np.array([i for i, s in enumerate(saved.cols) if s != highspy.HighsBasisStatus.kBasic], np.int32)


@pytest.mark.parametrize("make", [_gap, _periodic_gap])
@pytest.mark.parametrize("workers", [1, 2])
def test_the_search_with_column_management_proves_the_same_optimum(make, workers):
    """A cap of half a sortie per row: the masters are cut back at nearly every node, and the
    tree still closes at the optimum 6 with a verified schedule."""
    inst = make()
    search = _search(inst, workers=workers, column_cap=0.5, column_keep=0.25)
    got = search.run()
    assert got.closed and got.bound == 6 and got.schedule.fleet == 6 and verify(inst, got.schedule).ok
    assert got.dropped > 0


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"column_keep": 0}, "column_keep"),
        ({"column_cap": 3.0, "column_keep": 3.0}, "column_cap"),
        ({"periodic_column_cap": 2.0}, "periodic_column_cap"),
    ],
)
def test_column_management_limits_are_checked(kw, field):
    from uavmilp.errors import InputError

    with pytest.raises(InputError, match=field):
        Sortie(**kw)


def test_column_management_is_on_in_periodic_mode_only_by_default():
    form = Sortie()
    assert form.mode_options(_periodic_gap()).column_cap == 7.0
    assert form.mode_options(_gap()).column_cap is None
    assert Sortie(column_cap=5.0).mode_options(_gap()).column_cap == 5.0


@pytest.mark.parametrize(
    ("make", "fleet", "stuck"),
    [(lambda: generate("random", n=3, seed=5, horizon=12), 5, []), (_gap, 6, [5])],
    ids=["random-3-s5-T12", "random-3-s1-T14"],
)
def test_a_node_mip_runs_on_a_copy_and_leaves_the_master_as_it_was(make, fleet, stuck):
    """The node MIP (every branching flow integral) runs in a HiGHS instance of its own, so a
    MIP that HiGHS does not stop in time is abandoned with its copy, never with the master that
    every later node LP needs. random-3-s5-T12: the root's sorties hold a 5-UAV schedule (spares
    flies 6), which the MIP finds and the verifier takes; random-3-s1-T14: none with 5, so the
    node stays open at its bound. Either way the master still holds the node's LP solution,
    with the same column bounds and no integer column."""
    inst = make()
    search = _search(inst)
    node = search.heap[0]
    value, _, _, _ = search.node_lp(node.rows)
    before = search.master.h.getLp()
    search.node_mip(node)
    assert search.upper == fleet and verify(inst, search.incumbent).ok
    assert [b for b, _ in search.stuck] == stuck
    h = search.master.h
    assert h.getInfo().objective_function_value == pytest.approx(value, abs=1e-9)  # no MIP ran here
    after = h.getLp()
    assert np.array_equal(after.col_lower_, before.col_lower_) and np.array_equal(after.col_upper_, before.col_upper_)
    assert len(after.integrality_) == 0
    assert _lp(search.master) == pytest.approx(value, abs=1e-7)
