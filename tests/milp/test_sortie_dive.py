"""The dive before the sortie search, and node LPs that HiGHS fails on.

The dive is a primal heuristic: it may only ever improve the incumbent with a verified schedule,
and it must leave the master as it found it (column bounds and root LP value), so that the search
after it bounds exactly what it bounded before. A node LP that HiGHS ends short of optimal with
time left is tried once more from a cleared solver; if that fails too, the node stays open and
the other nodes are still solved."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavmilp import InputError, SlottedInstance, solve, verify
from uavmilp.generate import generate
from uavmilp.milp.sortie import Sortie
from uavmilp.milp.sortie.branch import Search
from uavmilp.progress import silent

from .test_sortie_branch import _gap, _search


def _dive_gap() -> SlottedInstance:
    """Horizon, T = 12: the spares schedule flies 6 UAVs, the sortie root bound is 5, and the
    dive finds a 5-UAV schedule (so 5 is optimal)."""
    return generate("random", n=3, seed=5, horizon=12)


def _periodic_small() -> SlottedInstance:
    """Periodic, P = 6: the spares schedule flies 5 UAVs, the optimum is 4 (the aggregated model
    proves it)."""
    return generate("random", n=2, seed=1, horizon=6, mode="periodic")


def _bounds(search: Search) -> tuple[np.ndarray, np.ndarray]:
    lp = search.master.h.getLp()
    cols = search.master.flight_cols
    return np.asarray(lp.col_lower_)[cols], np.asarray(lp.col_upper_)[cols]


@pytest.mark.parametrize("make", [_dive_gap, _periodic_small, _gap])
def test_the_dive_leaves_the_master_as_it_found_it(make):
    inst = make()
    search = _search(inst)
    before, _, _, _ = search.node_lp(())
    root_sorties = list(search.master.flights)
    lps = search.dive(30.0)
    assert lps >= 1
    assert search.master.flights == root_sorties  # the dive's own sorties are dropped
    lower, upper = _bounds(search)
    assert np.all(lower == 0.0) and np.all(upper == math.inf)
    after, _, _, _ = search.node_lp(())
    assert after == pytest.approx(before, abs=1e-7)


def test_the_dive_finds_a_verified_schedule_at_the_root_bound():
    inst = _dive_gap()
    search = _search(inst)
    assert search.upper == 6 and search.root_bound == 5
    search.dive(30.0)
    assert search.upper == 5 and verify(inst, search.incumbent).ok


def test_a_search_whose_dive_meets_the_root_bound_closes_without_a_node():
    inst = _dive_gap()
    search = _search(inst, dive_share=0.5)
    got = search.run()
    assert got.closed and got.bound == 5 and got.schedule.fleet == 5 and verify(inst, got.schedule).ok
    assert got.nodes == 0 and got.dive_lps == search.dived >= 1 and got.dive_fleet == 5


@pytest.mark.parametrize("workers", [1, 2])
def test_a_search_with_a_dive_proves_the_same_optimum(workers):
    inst = _periodic_small()
    search = _search(inst, dive_share=0.25, workers=workers)
    got = search.run()
    assert got.dive_lps >= 1 and got.dive_fleet in (None, 4)
    assert got.closed and got.bound == 4 and got.schedule.fleet == 4 and verify(inst, got.schedule).ok


def test_a_dive_with_no_time_solves_nothing_and_keeps_the_incumbent():
    search = _search(_dive_gap())
    assert search.dive(0.0) == 0 and search.upper == 6


def test_the_dive_is_on_by_default_in_both_modes_and_its_share_is_checked():
    form = Sortie()
    assert form.mode_options(_periodic_small()).dive_share > 0 and form.mode_options(_gap()).dive_share > 0
    assert Sortie(dive_share=0.0).mode_options(_gap()).dive_share == 0.0
    for field in ("dive_share", "periodic_dive_share"):
        with pytest.raises(InputError, match=field):
            Sortie(**{field: 1.5})


def _failing(search: Search, when) -> list[int]:
    """Make the master's LP fail (None, as for a status other than optimal) whenever ``when()``;
    returns the list the failures are counted in."""
    master = search.master
    solve_lp = master.solve_lp
    failures: list[int] = []

    def flaky(time_limit_s, *args, **kw):
        if when():
            failures.append(search.nodes)
            return None
        return solve_lp(time_limit_s, *args, **kw)

    master.solve_lp = flaky
    return failures


def test_a_node_lp_that_fails_once_is_solved_again_from_a_cleared_solver():
    inst = _gap()
    search = _search(inst)
    want, _, _, _ = search.node_lp(())
    calls = iter([True])
    failures = _failing(search, lambda: next(calls, False))
    got, _, _, _ = search.node_lp(())
    assert failures == [0] and got == pytest.approx(want, abs=1e-7)


def test_a_node_lp_that_keeps_failing_leaves_its_node_open_and_the_search_goes_on():
    inst = _gap()
    search = _search(inst)
    failures = _failing(search, lambda: search.nodes == 2)
    got = search.run()
    assert failures == [2, 2]  # the node's LP, and the retry
    assert got.failed == search.failed == 1 and search.nodes > 2  # the other nodes were still solved
    assert not got.closed and got.open_nodes >= 1 and got.bound <= 6
    assert "failed in HiGHS" in got.message


def test_the_root_mip_runs_after_a_dive_that_found_nothing_better(monkeypatch):
    """With a warm start the search dives first, and the restricted master MIP runs after it only
    when the dive found nothing better than the warm schedule; without a warm start the MIP runs
    first, as it gives the search its incumbent."""
    import uavmilp.milp.sortie as sortie

    seen: list[tuple[str, int | None]] = []
    dive_first, integer = Search.dive_first, sortie._Run.integer

    def spy_dive(self):
        seen.append(("dive", self.upper))
        return dive_first(self)

    def spy_mip(self):  # with the search's incumbent at that point, if a search runs
        seen.append(("mip", None if self.searching is None else self.searching.upper))
        return integer(self)

    monkeypatch.setattr(Search, "dive_first", spy_dive)
    monkeypatch.setattr(sortie._Run, "integer", spy_mip)
    inst = _gap()
    warm = solve(inst, "spares").schedule
    out = Sortie(threads=1, node_limit=1).solve(inst, fleet_bound=1, warm=warm, time_limit_s=60.0, progress=silent())
    # (Search.run asks for the dive again: it has run, so it does nothing.)
    assert [what for what, _ in seen][:2] == ["dive", "mip"] and seen[1][1] == warm.fleet == 6
    assert out.dive_lps >= 1
    seen.clear()
    Sortie(threads=1, node_limit=1).solve(inst, fleet_bound=1, warm=None, time_limit_s=60.0, progress=silent())
    assert [what for what, _ in seen][:1] == ["mip"]
    seen.clear()
    better = _dive_gap()
    out = Sortie(threads=1).solve(
        better, fleet_bound=1, warm=solve(better, "spares").schedule, time_limit_s=60.0, progress=silent()
    )
    assert out.dive_fleet == 5 and "mip" not in [what for what, _ in seen]


def test_a_result_proven_by_a_dive_at_the_root_bound_cites_the_sortie_lp():
    """random-4-s2-P10: the combinatorial bound is 6, the sortie root bound 7, the warm start 8, and
    the dive finds a 7. The tree closed without a node, so the bound is the root LP's, not a
    branch-and-price proof."""
    from uavmilp import MilpParams

    inst = generate("random", n=4, seed=2, horizon=10, mode="periodic")
    r = solve(inst, "milp", MilpParams(formulation="sortie", threads=1, time_limit_s=60))
    assert (r.status.value, r.uavs, r.bound) == ("optimal", 7, 7) and verify(inst, r.schedule).ok
    assert r.bound_source.value == "sortie_lp"
    assert not [s for s in r.stats.descent if s.engine == "branch-and-price"]
    assert any("the dive before the search" in n and "a schedule with 7 UAVs" in n for n in r.stats.notes)


def test_the_dive_keeps_the_roots_rows_but_the_shortest_stay_row(monkeypatch):
    """random-2-s1-P6 (j* = 1, D = 5, m = 3): the dive's LPs keep the cycle cuts and the rotation row
    and leave out the shortest-stay row. Its one rotation only narrows where a schedule may be found,
    and every schedule the dive finds is verified anyway."""
    from uavmilp.milp.sortie.cycle import periodic_rows

    inst = _periodic_small()
    rows = periodic_rows(inst, mirror=False)  # the time-reversal split leaves the row to its children
    assert [r.what for r in rows][-2:] == ["rotation", "stay"]
    search = _search(inst, rows=rows)
    seen: list[tuple] = []
    original = Search.node_lp

    def spy(self, node_rows, *a, **kw):
        seen.append(node_rows)
        return original(self, node_rows, *a, **kw)

    monkeypatch.setattr(Search, "node_lp", spy)
    assert search.dive(30.0) >= 1
    assert seen and all(got == rows[:-1] for got in seen)
