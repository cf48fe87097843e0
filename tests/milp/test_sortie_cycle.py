"""The periodic search's root rows (uavmilp.milp.sortie.cycle): the cycle cuts hold for every
verified schedule, the cuts and the rotation row together lose no fleet against every sortie, they
raise the LP, and the search proves what the aggregated model proves."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from uavmilp import solve, verify
from uavmilp.bounds import combinatorial_bound
from uavmilp.generate import generate
from uavmilp.instance import uniform_instance
from uavmilp.milp.highs import run
from uavmilp.milp.params import MilpParams
from uavmilp.milp.sortie import Sortie
from uavmilp.milp.sortie.branch import BranchMaster, BranchRow, Search, arcs_of
from uavmilp.milp.sortie.cycle import (
    cycle_cuts,
    gap_rows,
    is_mirror_symmetric,
    mirror_row,
    mirror_split,
    mirrored,
    moves_into,
    periodic_root,
    periodic_rows,
    rotation_row,
    rotation_subarea,
    shortest_stay_row,
    shortest_stay_slots,
    stay_slots,
)
from uavmilp.milp.sortie.decode import decode
from uavmilp.milp.sortie.flight import Flight, flights_of
from uavmilp.progress import Clock, silent
from uavmilp.schedule import MOVE

from .test_sortie_branch import periodic_sorties  # the brute force over every periodic sortie

# Small cycles whose j* stays do not divide P, with their least fleets, for the brute forces over
# every sortie (each test adds one cycle of its own).
_SMALL_CYCLES = [
    (generate("random", n=2, seed=1, horizon=6, mode="periodic"), 4),  # j* = 1, D = 5, m = 3
    (generate("random", n=2, seed=2, horizon=9, mode="periodic"), 4),  # j* = 2, D = 6, m = 4
    (generate("random", n=3, seed=4, horizon=7, mode="periodic"), 6),  # j* = 1, D = 5, m = 3
]


def test_stay_slots_are_the_battery_left_after_the_cheapest_ways_there_and_home():
    """grid-3x3-P24: E = 20, every cover 2, round trips 0 -> j -> 0 of 4, 6, 8, 6, 8, 8, 8, 8, 10
    energy (no cheaper path through another subarea): D_j = (20 - round trip) / 2."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    assert stay_slots(inst).tolist() == [0, 8, 7, 6, 7, 6, 6, 6, 6, 5]


def test_cycle_cuts_ask_whole_stays_where_d_does_not_divide_the_period():
    """P = 24: 24 / 7 and 24 / 5 are fractions, so subareas 2, 4 (D = 7) need 4 moves in per cycle
    and subarea 9 (D = 5) needs 5; D = 8 and D = 6 divide 24 and get no row."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    cuts = cycle_cuts(inst)
    got = {next(iter(r.arcs))[2]: r.rhs for r in cuts}
    assert got == {2: 4, 4: 4, 9: 5}
    assert all(r.sense == ">=" and r.what == "cut" for r in cuts)
    assert cuts[0].arcs == moves_into(inst, 2, range(24)) and len(cuts[0].arcs) == 24 * 9
    rot = rotation_row(inst)
    assert rot is not None and rot.arcs == moves_into(inst, 9, range(1)) and rot.rhs == 1
    short = shortest_stay_row(inst)  # 5 stays of at most 5 slots in 24: the shortest lasts <= 4
    assert short is not None and short.arcs == moves_into(inst, 9, range(1, 5)) and short.rhs == 1
    assert periodic_rows(inst, mirror=False) == (*cuts, rot, short)
    # The time-reversal split takes the shortest-stay row's place; the root keeps two moves into j*
    # in slots 0..4, which every child's schedules meet.
    assert periodic_rows(inst) == (*cuts, rot, BranchRow("stay", moves_into(inst, 9, range(5)), ">=", 2))
    assert periodic_rows(inst, shortest_stay=False) == (*cuts, rot)
    assert periodic_rows(inst, rotation=False) == cuts  # the shortest stay needs the rotation row
    assert periodic_rows(inst, cuts=False, rotation=False) == ()
    assert periodic_rows(generate("grid", rows=3, cols=3, horizon=24)) == ()  # horizon mode: none


def test_the_root_splits_exactly_where_its_rows_leave_the_shortest_stay_row_to_the_children():
    """grid-3x3-P24 has symmetric moves: the split comes with the two-move row, and any option that
    keeps the shortest-stay row (or drops it) comes without a split."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    rows, split = periodic_root(inst)
    assert rows == periodic_rows(inst) and split == mirror_split(inst) and len(split) == 5
    assert rows[-1] == BranchRow("stay", moves_into(inst, 9, range(5)), ">=", 2)
    for options in ({"mirror": False}, {"shortest_stay": False}, {"rotation": False}):
        rows, split = periodic_root(inst, **options)
        assert rows == periodic_rows(inst, **options) and split == ()
        assert all(r.rhs < 2 for r in rows if r.what == "stay")
    assert periodic_root(generate("grid", rows=3, cols=3, horizon=24)) == ((), ())  # horizon mode


@pytest.mark.parametrize(
    "inst",
    [
        generate("grid", rows=3, cols=3, horizon=24, mode="periodic"),
        generate("random", n=5, seed=3, horizon=17, mode="periodic"),
        generate("line", n=4, horizon=11, mode="periodic"),
    ],
    ids=lambda i: i.name,
)
@pytest.mark.parametrize("method", ["spares", "cle", "cycles-opt"])
def test_every_verified_schedule_meets_the_cycle_cuts(inst, method):
    """Moves into j per cycle, counted from a verified schedule's sorties: at least the cut's."""
    r = solve(inst, method)
    if r.schedule is None:
        pytest.skip(f"{method} gives no schedule here")
    assert verify(inst, r.schedule).ok
    arcs = [a for f in flights_of(r.schedule) for a in arcs_of(f, inst.horizon)]
    for cut in cycle_cuts(inst):
        assert sum(1 for a in arcs if a in cut.arcs) >= cut.rhs


def test_the_shortest_stay_lasts_at_most_the_period_over_the_fewest_stays():
    """m = floor(P / ceil(P / D)): D = 5 in P = 24 gives 5 stays and m = 4; in P = 36, 8 stays and
    m = 4; D = 7 in 36, 6 stays and m = 6; D = 8 divides 24 and D = 6 divides 36 (no row)."""
    grid24 = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")  # D = 8, 7, 6, 7, 6, 6, 6, 6, 5
    grid36 = generate("grid", rows=3, cols=3, horizon=36, mode="periodic")
    assert [shortest_stay_slots(grid24, j) for j in (9, 2, 1, 3)] == [4, 6, None, None]
    assert [shortest_stay_slots(grid36, j) for j in (9, 2, 1, 3)] == [4, 6, 7, None]


def _on_four_cycles_with_each_heuristic(test):
    """Four periodic instances whose j* has a shortest-stay row, times three heuristics."""
    cycles = [
        generate("grid", rows=3, cols=3, horizon=24, mode="periodic"),
        generate("grid", rows=3, cols=3, horizon=36, mode="periodic"),
        generate("random", n=5, seed=3, horizon=17, mode="periodic"),
        generate("random", n=3, seed=2, horizon=8, mode="periodic"),
    ]
    test = pytest.mark.parametrize("method", ["spares", "cle", "cycles-opt"])(test)
    return pytest.mark.parametrize("inst", cycles, ids=lambda i: i.name)(test)


def _rotations_meeting_the_rows(inst, schedule) -> list[int]:
    """The rotations r of a verified schedule that meet the rotation row and the shortest-stay row:
    a move into j* in slot r, and another in one of slots r+1..r+m (mod P)."""
    p, star = inst.horizon, rotation_subarea(inst)
    m = shortest_stay_slots(inst, star)
    moves = {t for f in flights_of(schedule) for (t, a, b) in arcs_of(f, p) if b == star and a != star}
    return [r for r in sorted(moves) if any((r + k) % p in moves for k in range(1, m + 1))]


@_on_four_cycles_with_each_heuristic
def test_every_verified_schedule_has_a_rotation_that_meets_the_rotation_rows(inst, method):
    """The argument of the shortest-stay row, on real schedules: some move into j* starts a stay of
    at most m slots, so rotating the schedule to it meets both rows."""
    assert shortest_stay_row(inst) is not None
    r = solve(inst, method)
    if r.schedule is None:
        pytest.skip(f"{method} gives no schedule here")
    assert verify(inst, r.schedule).ok
    assert _rotations_meeting_the_rows(inst, r.schedule)


def _mip_over_every_sortie(inst, rows) -> int:
    """The least fleet over every sortie, with ``rows`` (no artificials), by HiGHS's MIP (F is a
    maximum of integer busy counts, so integral at the optimum)."""
    master = BranchMaster(inst, 1, 4)
    master.add(periodic_sorties(inst))
    master.set_rows(rows, 1.0)
    h = master.mip_copy(0.0, math.inf)
    assert run(h, Clock(120.0))
    return round(h.getInfo().objective_function_value)


def test_the_cuts_and_the_rotation_rows_lose_no_fleet_and_raise_the_lp():
    """random-3-s2-P8 (D = 7, 6, 6; every subarea gets a cut; j* = 2, whose 2 stays in 8 slots
    give m = 4): over all 5,184 sorties the least fleet is 6 with or without the rows, and the root
    LP rises from 4.905 to 5.344 with the cuts and the rotation row, and to 5.345 with the
    shortest-stay row beside them."""
    inst = generate("random", n=3, seed=2, horizon=8, mode="periodic")
    rows = periodic_rows(inst, mirror=False)
    assert len(rows) == 5 and rows[-1] == shortest_stay_row(inst)
    assert _mip_over_every_sortie(inst, ()) == _mip_over_every_sortie(inst, rows) == 6
    warm = solve(inst, "spares").schedule
    plain = Search(inst, [], warm, 5, math.inf, silent()).node_lp(())[0]
    cut = Search(inst, [], warm, 5, math.inf, silent(), rows=rows[:-1]).node_lp(rows[:-1])[0]
    short = Search(inst, [], warm, 5, math.inf, silent(), rows=rows).node_lp(rows)[0]
    assert plain == pytest.approx(103 / 21) and cut == pytest.approx(5.34375) and short == pytest.approx(294 / 55)


@pytest.mark.parametrize(
    ("inst", "fleet"),
    [
        *_SMALL_CYCLES,
        (generate("random", n=3, seed=3, horizon=7, mode="periodic"), 6),  # j* = 2, D = 6, m = 3
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_the_rotation_rows_lose_no_fleet_over_every_sortie(inst, fleet):
    """Small cycles where j*'s stays do not divide P: the least fleet over every sortie is the same
    with the rotation row alone, with the shortest-stay row beside it, and without either."""
    short = shortest_stay_row(inst)
    assert short is not None
    rot = (rotation_row(inst),)
    assert _mip_over_every_sortie(inst, ()) == fleet
    assert _mip_over_every_sortie(inst, rot) == _mip_over_every_sortie(inst, (*rot, short)) == fleet


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(n=st.integers(2, 3), seed=st.integers(1, 40), period=st.integers(4, 9))
def test_the_rotation_rows_lose_no_fleet_on_any_small_cycle(n, seed, period):
    """Random small cycles: over every sortie, the rows of the periodic search's root (cycle cuts,
    rotation row, shortest-stay row) leave the least fleet as it is without them."""
    inst = generate("random", n=n, seed=seed, horizon=period, mode="periodic")
    assume(shortest_stay_row(inst) is not None and len(periodic_sorties(inst)) <= 12_000)
    assert _mip_over_every_sortie(inst, periodic_rows(inst)) == _mip_over_every_sortie(inst, ())


@pytest.mark.parametrize(("inst", "fleet"), [(generate("random", n=2, seed=1, horizon=5, mode="periodic"), 4)])
def test_no_shortest_stay_row_where_one_stay_may_cover_the_whole_cycle(inst, fleet):
    """random-2-s1-P5: j* = 2 has D = 6 >= P, so one stay may last the whole cycle and the next move
    into j* is in slot 0 again. A row over slots 1..5 would ask for a move in slot 5, which the cycle
    has not: over every sortie it raised the least fleet from 4 to 5."""
    star = rotation_subarea(inst)
    assert star == 2 and int(stay_slots(inst)[star]) >= inst.horizon
    assert shortest_stay_slots(inst, star) is None and shortest_stay_row(inst) is None
    assert _mip_over_every_sortie(inst, periodic_rows(inst)) == fleet
    wrong = BranchRow("stay", moves_into(inst, star, range(1, inst.horizon + 1)), ">=", 1)
    assert _mip_over_every_sortie(inst, (rotation_row(inst), wrong)) == fleet + 1


def test_a_periodic_search_without_the_rows_or_with_them_proves_the_same_optimum():
    """random-3-s2-P8: the search proves 6 with the default root rows and order, and with neither;
    the aggregated model's MIP agrees (tests/milp/test_sortie_branch.py)."""
    inst = generate("random", n=3, seed=2, horizon=8, mode="periodic")
    warm = solve(inst, "spares").schedule
    for kw in ({}, {"mirror": False}, {"cycle_cuts": False, "fix_rotation": False, "periodic_order": ("move",)}):
        out = Sortie(threads=1, **kw).solve(
            inst, fleet_bound=combinatorial_bound(inst) or 1, warm=warm, time_limit_s=60, progress=silent()
        )
        assert out.tree_closed and out.bound == 6 and out.schedule is not None and out.schedule.fleet == 6
        assert verify(inst, out.schedule).ok


def test_periodic_search_options_are_checked():
    from uavmilp.errors import InputError

    with pytest.raises(InputError, match="periodic_order"):
        Sortie(periodic_order=("stay",))
    with pytest.raises(InputError, match="periodic_order"):
        Sortie(periodic_order=())
    with pytest.raises(InputError, match="periodic_strong_branching"):
        Sortie(periodic_strong_branching=0)
    with pytest.raises(InputError, match="periodic_branch_mip_share"):
        Sortie(periodic_branch_mip_share=1.5)
    with pytest.raises(InputError, match="branch_mip_share"):
        Sortie(branch_mip_share=-0.1)


@pytest.mark.parametrize(("mode", "horizon", "seed", "share"), [("periodic", 8, 2, 0.05), ("horizon", 14, 1, 0.25)])
def test_the_root_mip_gets_its_modes_share_of_the_time_left(monkeypatch, mode, horizon, seed, share):
    """Periodic mode: 5 % of the time left (after the dive) for the root's restricted master MIP,
    horizon mode a quarter (random-3-s2-P8 and random-3-s1-T14: both have a gap of one at the root)."""
    import uavmilp.milp.sortie as sortie

    got: list[float] = []
    original = sortie.solve_mip

    def spy(h, clock, *a, **kw):
        got.append(clock.limit_s)
        return original(h, clock, *a, **kw)

    monkeypatch.setattr(sortie, "solve_mip", spy)
    inst = generate("random", n=3, seed=seed, horizon=horizon, mode=mode)
    warm = solve(inst, "spares").schedule
    Sortie(threads=1, node_limit=1).solve(inst, fleet_bound=1, warm=warm, time_limit_s=100.0, progress=silent())
    assert got and 0.9 * 100.0 * share <= got[0] <= 100.0 * share


@pytest.mark.parametrize(("workers", "threads", "expected"), [(1, None, 1), (2, None, 2), (2, 1, 1)])
def test_the_root_mip_takes_the_runs_cores_and_no_more(monkeypatch, workers, threads, expected):
    """random-3-s1-T14: the root's restricted master MIP runs with the HiGHS threads the run was
    given (its workers, or the formulation's own ``threads``). HiGHS's default (every core) would,
    beside the descent, put a second MIP worker on the descent's core."""
    import uavmilp.milp.sortie as sortie

    got: list[object] = []
    original = sortie.solve_mip

    def spy(h, clock, *a, **kw):
        got.append(dict(kw["options"]).get("threads"))
        return original(h, clock, *a, **kw)

    monkeypatch.setattr(sortie, "solve_mip", spy)
    inst = generate("random", n=3, seed=1, horizon=14)
    warm = solve(inst, "spares").schedule
    Sortie(threads=threads, node_limit=1).solve(
        inst, fleet_bound=1, warm=warm, time_limit_s=100.0, progress=silent(), workers=workers
    )
    assert got == [expected]


@pytest.mark.slow
def test_grid_3x3_p24_is_proven_at_16():
    """Open at [15, 16] before the root rows: the sortie model alone closes its tree at 16."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    r = solve(inst, "milp", MilpParams(formulation="sortie", force=True, threads=1, time_limit_s=300))
    assert (r.status.value, r.uavs, r.bound) == ("optimal", 16, 16)


def test_the_rotation_subarea_is_one_with_a_cut_and_never_one_that_needs_a_move_every_slot():
    """line-8: D = 8, 7, ..., 1. At P = 24 the subareas with a cut are 2 (D = 7) and 4 (D = 5): j* = 4,
    not subarea 8, whose D = 1 needs a move in every slot. At P = 840 every D divides P: the shortest
    stays with D >= 2, subarea 7."""
    assert rotation_subarea(generate("line", n=8, horizon=24, mode="periodic")) == 4
    assert rotation_subarea(generate("line", n=8, horizon=840, mode="periodic")) == 7


def test_only_the_periodic_search_starts_nodes_from_their_parents_basis(monkeypatch):
    """random-3-s2-P8 and random-3-s1-T14 (a gap of one at the root): the periodic search restores
    each node's parent basis, the horizon search keeps the basis HiGHS last solved."""
    import uavmilp.milp.sortie as sortie

    seen: list[bool] = []

    class Spy(sortie.Search):
        def __init__(self, *a, **kw):
            seen.append(kw["parent_basis"])
            super().__init__(*a, **kw)

    monkeypatch.setattr(sortie, "Search", Spy)
    for mode, horizon, seed in (("periodic", 8, 2), ("horizon", 14, 1)):
        inst = generate("random", n=3, seed=seed, horizon=horizon, mode=mode)
        warm = solve(inst, "spares").schedule
        Sortie(threads=1, node_limit=1).solve(inst, fleet_bound=1, warm=warm, time_limit_s=30, progress=silent())
    assert seen == [True, False]


# Time reversal (docs/formulation.md, "Time reversal"): with symmetric move energies a periodic
# schedule reversed in time is one too, so the root splits on the shortest stay of j* and each child
# keeps one of every schedule and its reversal.


def _rotated(flights: list[Flight], r: int, p: int) -> list[Flight]:
    """The sorties of the schedule rotated by -r slots."""
    return [Flight((f.depart - r) % p, (f.depart - r) % p + f.arrive - f.depart, f.actions) for f in flights]


def _reversed(flights: list[Flight], s: int, p: int) -> list[Flight]:
    """The sorties of the schedule reversed about the stay in slots 1..s (slot t to s + 1 - t)."""
    out = []
    for f in flights:
        acts = tuple((k, b, a) if k == MOVE else (k, a, b) for k, a, b in reversed(f.actions))
        depart = (s + 1 - f.arrive) % p
        out.append(Flight(depart, depart + f.arrive - f.depart, acts))
    return out


def _lhs(row: BranchRow, flights: list[Flight], p: int) -> int:
    """A row's left-hand side over a schedule's sorties."""
    return sum(1 if a in row.arcs else 0 for f in flights for a in arcs_of(f, p)) + sum(
        c for f in flights for a in arcs_of(f, p) for b, c in row.terms if a == b
    )


def _meets(row: BranchRow, flights: list[Flight], p: int) -> bool:
    v = _lhs(row, flights, p)
    return v <= row.rhs if row.sense == "<=" else v >= row.rhs


def _at_the_shortest_gap(inst, schedule) -> tuple[list[Flight], int]:
    """The schedule's sorties rotated so that a move into j* is in slot 0 and the next one as soon
    after it as anywhere in the cycle, and that gap g (0: two moves into j* in one slot)."""
    p, star = inst.horizon, rotation_subarea(inst)
    flights = flights_of(schedule)
    moves = sorted(t for f in flights for (t, a, b) in arcs_of(f, p) if b == star and a != star)
    gaps = {r: (moves[(i + 1) % len(moves)] - r) % p for i, r in enumerate(moves)}
    r = min(moves, key=lambda t: gaps[t])
    return _rotated(flights, r, p), gaps[r]


def test_a_reversed_move_goes_the_other_way_about_the_stay():
    """Slot t becomes s + 1 - t mod P, source and destination swap, and twice is the identity."""
    assert mirrored((3, 0, 2), 2, 8) == (0, 2, 0)
    assert mirrored((0, 4, 4), 3, 10) == (4, 4, 4)
    for arc in [(t, a, b) for t in range(7) for a in range(3) for b in range(3)]:
        assert mirrored(mirrored(arc, 4, 7), 4, 7) == arc


@_on_four_cycles_with_each_heuristic
def test_a_verified_schedule_and_its_reversal_fall_in_one_child_and_one_meets_the_mirror_row(inst, method):
    """The argument of the split, on real schedules: rotated to its shortest gap g between moves into
    j*, the schedule meets the root's rows and every row of child g but the mirror row; reversed
    about slots 1..g it is still a schedule with the same fleet and meets them too; the mirror row's
    sums are each other's negatives, so one of the two meets it."""
    split = mirror_split(inst)
    assert split and sum(2.0**-d for _, d in split) == 1.0  # the children's shares: the whole tree
    r = solve(inst, method)
    if r.schedule is None:
        pytest.skip(f"{method} gives no schedule here")
    assert verify(inst, r.schedule).ok
    p = inst.horizon
    flights, s = _at_the_shortest_gap(inst, r.schedule)
    back = _reversed(flights, s, p)
    reversed_schedule = decode(inst, back)
    assert verify(inst, reversed_schedule).ok and reversed_schedule.fleet == r.schedule.fleet
    rows, _ = split[s]
    for sorties in (flights, back):
        assert all(_meets(row, sorties, p) for row in (*periodic_rows(inst), *rows) if row.what != "mirror")
    mirror = [row for row in rows if row.what == "mirror"]
    assert len(mirror) == 1 and mirror[0] == mirror_row(inst, s)
    assert _lhs(mirror[0], flights, p) == -_lhs(mirror[0], back, p)
    assert _meets(mirror[0], flights, p) or _meets(mirror[0], back, p)


@pytest.mark.parametrize(
    ("inst", "fleet"),
    [
        *_SMALL_CYCLES,
        (generate("random", n=3, seed=2, horizon=8, mode="periodic"), 6),  # j* = 2, D = 7, m = 4
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_the_split_loses_no_fleet_over_every_sortie(inst, fleet):
    """Over every sortie, the least fleet of the best child (root rows, the child's rows and its
    mirror row) is the least fleet without any row: every schedule has a rotation in some child, and
    the mirror row keeps one of each schedule and its reversal."""
    split = mirror_split(inst)
    assert len(split) == shortest_stay_slots(inst, rotation_subarea(inst)) + 1
    children = [_mip_over_every_sortie(inst, (*periodic_rows(inst), *rows)) for rows, _ in split]
    assert min(children) == _mip_over_every_sortie(inst, ()) == fleet


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(n=st.integers(2, 3), seed=st.integers(1, 40), period=st.integers(4, 9))
def test_the_split_loses_no_fleet_on_any_small_cycle(n, seed, period):
    """Random small cycles: over every sortie, the best child of the split keeps the least fleet."""
    inst = generate("random", n=n, seed=seed, horizon=period, mode="periodic")
    split = mirror_split(inst)
    assume(split and len(periodic_sorties(inst)) <= 12_000)
    best = min(_mip_over_every_sortie(inst, (*periodic_rows(inst), *rows)) for rows, _ in split)
    assert best == _mip_over_every_sortie(inst, ())


def test_no_split_where_the_moves_cost_more_one_way():
    """An asymmetric move-energy matrix: a reversed schedule may break the battery, so neither the
    split nor a mirror row; horizon mode has neither either."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    assert is_mirror_symmetric(inst) and mirror_split(inst)
    move = np.array(inst.move_energy, dtype=float)
    move[0, 9] += 0.5
    lopsided = dataclasses.replace(inst, move_energy=move)
    assert not is_mirror_symmetric(lopsided) and mirror_split(lopsided) == ()
    assert all(r.what != "mirror" for r in periodic_rows(lopsided))
    assert mirror_split(generate("grid", rows=3, cols=3, horizon=24)) == ()


def test_a_row_with_terms_prices_as_its_coefficients():
    """A row with (action, coefficient) terms: each sortie's coefficient in the master is its
    actions' coefficients summed, and the pricing's cost on an action is -coefficient x dual."""
    inst = generate("random", n=3, seed=2, horizon=8, mode="periodic")
    master = BranchMaster(inst, 1, 4)
    sorties = periodic_sorties(inst)[:300]
    master.add(sorties)
    row = mirror_row(inst, 2)
    master.set_rows((row,), 1.0)
    lp = master.h.getLp()
    starts, index, value = (np.asarray(v) for v in (lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_))
    line = master.rows  # the first row after the cover and busy rows
    for f, col in zip(master.flights, master.flight_cols):
        mine = dict(zip(index[starts[col] : starts[col + 1]], value[starts[col] : starts[col + 1]]))
        assert mine.get(line, 0.0) == _lhs(row, [f], inst.horizon)
    cost = master.arc_cost(np.array([2.0]))
    assert cost is not None
    for a, c in row.terms:
        assert cost[a] == -2.0 * c


@pytest.mark.parametrize(("subareas", "period"), [(1, 3), (2, 5), (2, 7)])
def test_where_the_shortest_stay_is_one_slot_the_split_has_two_children(subareas, period):
    """E = 10, covers 2, moves 3: D = 2, and an odd P needs (P + 1) / 2 stays, so m = 1: child 0
    (two moves into j* in slot 0) and child 1 (one move into j* in every slot at most, one in slot
    1), both at depth 1. Over every sortie the best child keeps the least fleet."""
    inst = uniform_instance(subareas, period, 10, cover_energy=2, move_energy=3, charge_slots=1, mode="periodic")
    assert shortest_stay_slots(inst, rotation_subarea(inst)) == 1
    split = mirror_split(inst)
    assert [d for _, d in split] == [1, 1]
    rows = periodic_rows(inst)
    assert rows[-1] == BranchRow("stay", moves_into(inst, 1, range(2)), ">=", 2)
    best = min(_mip_over_every_sortie(inst, (*rows, *child)) for child, _ in split)
    assert best == _mip_over_every_sortie(inst, ())


def test_the_gap_rows_of_a_child():
    """grid-3x3-P24 (j* = 9, m = 4): child 3 has no move into j* in slots 1..2 and one in slot 3, at
    most one in any 3 slots in a row (24 windows) and at most 8 in the cycle; child 1 asks at most
    one per slot and has no count row; child 0 asks two in slot 0."""
    inst = generate("grid", rows=3, cols=3, horizon=24, mode="periodic")
    rows = gap_rows(inst, 3)
    assert rows[0].arcs == moves_into(inst, 9, range(3, 4)) and (rows[0].sense, rows[0].rhs) == (">=", 1)
    assert rows[1].arcs == moves_into(inst, 9, range(1, 3)) and (rows[1].sense, rows[1].rhs) == ("<=", 0)
    windows = rows[2:-1]
    assert len(windows) == 24 and all((r.sense, r.rhs) == ("<=", 1) for r in windows)
    assert moves_into(inst, 9, (23, 0, 1)) in {r.arcs for r in windows}
    assert rows[-1].arcs == moves_into(inst, 9, range(24)) and rows[-1].rhs == 8
    assert len(gap_rows(inst, 1)) == 1 + 24
    assert gap_rows(inst, 0) == (BranchRow("gap", moves_into(inst, 9, range(1)), ">=", 2),)
    assert [d for _, d in mirror_split(inst)] == [1, 2, 3, 4, 4]
