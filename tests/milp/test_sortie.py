"""The sortie formulation: its LP equals the aggregated network's LP, its bounds
never exceed a verified fleet, its schedules verify, and pricing honours the
energy tolerance exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavmilp import MilpParams, SlottedInstance, instance_from_dict, solve, uniform_instance, verify
from uavmilp.bounds import combinatorial_bound, sortie_cover_cap, uav_cover_capacity
from uavmilp.energy import tolerance
from uavmilp.generate import generate
from uavmilp.milp.aggregated import matrix_from_network
from uavmilp.milp.highs import lp_bound
from uavmilp.milp.network import build_network
from uavmilp.milp.sortie import (
    Flight,
    Master,
    Pricer,
    Sortie,
    decode,
    flight_energy_left,
    flights_of,
    reduced_cost,
)
from uavmilp.milp.sortie.pricing import sortie_length_bound
from uavmilp.progress import Clock, silent
from uavmilp.schedule import COVER, MOVE

from ..fixtures import TINY_INSTANCE_DATA


def _mixed() -> SlottedInstance:
    """3 subareas with their own cover energies and fractional move energies, Tc = 1."""
    move = [[0, 1.1, 1.3, 0.7], [1.1, 0, 0.4, 0.9], [1.3, 0.4, 0, 0.6], [0.7, 0.9, 0.6, 0]]
    return SlottedInstance(3, 11, 6.3, [0, 0.9, 1.7, 1.2], move, 1, name="mixed-3")


CASES = [
    instance_from_dict(TINY_INSTANCE_DATA),
    uniform_instance(2, 8, 5, 1, 1, 1),
    uniform_instance(3, 12, 10, 1, 1, 2),
    uniform_instance(2, 9, 4.5, 1.5, 0.75, 0),  # Tc = 0: full again on arrival
    generate("line", n=3, horizon=12),
    generate("grid", rows=2, cols=2, horizon=12),
    generate("random", n=4, seed=1, horizon=12),
    _mixed(),
]


def _network_lp(inst: SlottedInstance) -> float:
    value = lp_bound(matrix_from_network(build_network(inst), 0, None), Clock(), silent())
    assert value is not None
    return value


def _run(inst: SlottedInstance, **kw):
    """The column generation to the end (the LP), even when a bound meets the warm start early."""
    kw.setdefault("stop_at_upper", False)
    warm = solve(inst, "spares").schedule
    bound = combinatorial_bound(inst)
    assert bound is not None
    out = Sortie(**kw).solve(inst, fleet_bound=bound, warm=warm, time_limit_s=60, progress=silent())
    return warm, out


@pytest.mark.parametrize("inst", CASES, ids=lambda i: i.name)
def test_sortie_lp_equals_the_network_lp(inst):
    warm, out = _run(inst)
    assert out.closed and out.lp_value is not None
    assert out.lp_value == pytest.approx(_network_lp(inst), abs=1e-6)
    assert out.bound is not None and out.bound <= warm.fleet
    assert out.lagrangian_bound is not None and out.lagrangian_bound <= out.lp_value + 1e-6
    assert out.schedule is not None and verify(inst, out.schedule).ok
    assert out.schedule.fleet <= warm.fleet


def test_without_a_warm_start_artificial_columns_make_it_feasible():
    inst = generate("line", n=3, horizon=12)
    bound = combinatorial_bound(inst)
    out = Sortie(stop_at_upper=False).solve(inst, fleet_bound=bound, warm=None, time_limit_s=60, progress=silent())
    assert out.closed and out.lp_value == pytest.approx(_network_lp(inst), abs=1e-6)
    assert out.schedule is not None and verify(inst, out.schedule).ok


def test_master_duals_price_the_seed_columns_at_zero_or_more():
    """HiGHS's dual signs as the pricing reads them: reduced cost = sum of busy prices - cover duals."""
    inst = generate("grid", rows=2, cols=2, horizon=12)
    flights = flights_of(solve(inst, "spares").schedule)
    m = Master(inst)
    m.add(flights)
    lp = m.solve_lp(math.inf)
    assert lp is not None
    _, pi, w = lp
    col_dual = np.asarray(m.h.getSolution().col_dual)
    for k, f in enumerate(flights):
        rc = sum(w[t] for t in range(f.depart, f.busy_until(inst) + 1)) - sum(pi[j, t] for j, t in f.covers)
        assert rc == pytest.approx(col_dual[k + 1], abs=1e-7)
        assert rc >= -1e-7


@pytest.mark.parametrize("below, allowed", [(0.5, True), (2.0, False)])
def test_pricing_honours_the_tolerance_edge(below, allowed):
    """A sortie out, three covers, home, with E short of its energy by ``below``·ε:
    ending at -ε/2 is allowed (the pricing finds it), at -2ε it is not."""
    e_need = 5.0  # move 1 + 3 covers + move 1
    battery = e_need / (1 + 1e-9 * below)  # E - 5 = -below·1e-9·E = -below·ε
    inst = uniform_instance(1, 4, battery, 1.0, 1.0, 0, name="edge")  # cover slots 1..3, home in 4
    f = Flight(0, 4, ((MOVE, 0, 1), (COVER, 1, 0), (COVER, 1, 0), (COVER, 1, 0), (MOVE, 1, 0)))
    left = flight_energy_left(inst, f)
    assert left == pytest.approx(-below * tolerance(battery), rel=1e-3)
    pi = np.zeros((2, 5))
    pi[1, 1:4] = 1.0  # each cover of slots 1..3 is worth 1; busy slots are free
    pr = Pricer(inst).run(pi, np.zeros(5), limit=10)
    best = min(pr.rcs) if pr.rcs else math.inf
    assert (best == pytest.approx(-3.0)) is allowed
    assert (f in pr.flights) is allowed
    schedule = decode(inst, [f])
    assert verify(inst, schedule).ok is allowed


def test_decode_uses_as_many_uavs_as_sorties_busy_at_once():
    inst = uniform_instance(1, 9, 3, 1, 1, 1)
    out_home = ((MOVE, 0, 1), (COVER, 1, 0), (MOVE, 1, 0))
    flights = [Flight(0, 2, out_home), Flight(4, 6, out_home), Flight(2, 4, out_home)]
    s = decode(inst, flights)
    # [0, 3] and [4, 7] share a UAV; [2, 5] overlaps both.
    assert s.fleet == 2
    assert sorted(flights_of(s), key=lambda f: f.depart) == sorted(flights, key=lambda f: f.depart)


def test_interrupt_returns_what_it_has(monkeypatch):
    inst = generate("grid", rows=2, cols=2, horizon=12)
    calls = {"n": 0}
    real = Pricer.run

    def stop_on_third(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(Pricer, "run", stop_on_third)
    _, out = _run(inst, farley_every=0, smoothing=0.0, uniform_center=False)
    assert out.interrupted and "interrupted" in out.message
    assert out.iterations == 3 and not out.closed and out.lp_value is None


def test_time_limit_is_respected():
    inst = generate("grid", rows=3, cols=3, horizon=36)
    warm = solve(inst, "spares").schedule
    import time

    t0 = time.perf_counter()
    out = Sortie().solve(inst, fleet_bound=combinatorial_bound(inst), warm=warm, time_limit_s=0.5, progress=silent())
    assert time.perf_counter() - t0 < 0.5 + 2.0
    if out.bound is not None:
        assert out.bound <= warm.fleet


PERIODIC = [
    generate("line", n=3, horizon=8, mode="periodic"),
    generate("grid", rows=2, cols=2, horizon=8, mode="periodic"),
    uniform_instance(2, 9, 4.5, 1.5, 0.75, 0, mode="periodic"),  # Tc = 0
    uniform_instance(1, 3, 10, 1, 1, 1, mode="periodic"),  # sorties longer than the period wrap
]


@pytest.mark.parametrize("inst", PERIODIC, ids=lambda i: i.name)
def test_periodic_sortie_lp_equals_the_network_lp(inst):
    warm, out = _run(inst)
    assert out.closed and out.lp_value == pytest.approx(_network_lp(inst), abs=1e-6)
    assert out.bound is not None and out.bound <= warm.fleet
    assert out.lagrangian_bound is not None and out.lagrangian_bound <= out.lp_value + 1e-6
    assert out.chain_bound is None  # the timeline bound is horizon mode's only
    assert out.schedule is not None and verify(inst, out.schedule).ok


def test_periodic_reduced_costs_are_the_column_duals_and_the_pricing_costs():
    """Slots mod P, a row counted as often as a sortie passes it: the master's coefficients, the
    reduced cost and the pricing's cost agree, for a sortie longer than the period too."""
    inst = uniform_instance(1, 3, 10, 1, 1, 1, mode="periodic")
    long = Flight(2, 8, ((MOVE, 0, 1), *[(COVER, 1, 0)] * 5, (MOVE, 1, 0)))  # covers 3..7, busy 2..9
    flights = [*flights_of(solve(inst, "spares").schedule), long]
    m = Master(inst)
    m.add(flights)
    rows, coef = m.column_of(long)
    assert sorted(zip(rows.tolist(), coef.tolist())) == [(0, 2.0), (1, 2.0), (2, 1.0), (3, 3.0), (4, 2.0), (5, 3.0)]
    lp = m.solve_lp(math.inf)
    assert lp is not None
    _, pi, w = lp
    assert pi.shape == (2, 3) and w.shape == (3,)
    col_dual = np.asarray(m.h.getSolution().col_dual)
    for k, f in enumerate(flights):
        assert reduced_cost(inst, f, pi, w) == pytest.approx(col_dual[k + 1], abs=1e-7)
    pr = Pricer(inst).run(pi + 0.3, w, 50, per_key=3)  # duals off the optimum: sorties price out
    assert max(f.arrive for f in pr.flights) >= 2 * inst.horizon  # wrapping sorties are priced
    for f, rc in zip(pr.flights, pr.rcs, strict=True):
        assert 0 <= f.depart < inst.horizon
        assert reduced_cost(inst, f, pi + 0.3, w) == pytest.approx(rc, abs=1e-9)


def _brute_min_rc(inst: SlottedInstance, pi: np.ndarray, w: np.ndarray, max_len: int) -> float:
    """The least reduced cost over every sortie of at most ``max_len`` slots, by enumeration."""
    p, tc, eps = inst.horizon, inst.charge_slots, tolerance(inst.battery)
    best = math.inf

    def go(loc: int, b: float, t: int, cost: float, length: int) -> None:
        nonlocal best
        home = b - float(inst.move[loc, 0])
        if home >= -eps:  # fly home in slot t, then Tc charge slots
            best = min(best, cost + w[t % p] + sum(w[(t + k) % p] for k in range(1, tc + 1)))
        if length + 1 >= max_len:
            return
        if b - float(inst.cover[loc]) >= -eps:
            go(loc, b - float(inst.cover[loc]), t + 1, cost + w[t % p] - pi[loc, t % p], length + 1)
        for j in range(1, inst.subareas + 1):
            if j != loc and b - float(inst.move[loc, j]) >= -eps:
                go(j, b - float(inst.move[loc, j]), t + 1, cost + w[t % p], length + 1)

    for d in range(p):
        for j in range(1, inst.subareas + 1):
            go(j, inst.battery - float(inst.move[0, j]), d + 1, float(w[d]), 1)
    return best


@pytest.mark.parametrize(
    "inst",
    [
        SlottedInstance(2, 3, 4.0, [0, 1, 1.5], [[0, 1, 1], [1, 0, 0.5], [1, 0.5, 0]], 1, mode="periodic"),
        SlottedInstance(2, 2, 3.0, [0, 1, 1], [[0, 1, 1], [1, 0, 0], [1, 0, 0]], 1, mode="periodic"),  # free moves
    ],
    ids=["costly-moves", "free-moves"],
)
def test_periodic_pricing_is_exact_against_enumeration(inst):
    """The least reduced cost the pricing finds is the least over every sortie, also over sorties
    longer than ``sortie_length_bound`` (enumerated four slots past it)."""
    rng = np.random.default_rng(7)
    bound = sortie_length_bound(inst)
    pricer = Pricer(inst)
    for _ in range(5):
        pi = np.zeros((inst.subareas + 1, inst.horizon))
        pi[1:] = rng.uniform(-0.5, 1.5, (inst.subareas, inst.horizon))
        w = rng.uniform(0.0, 0.6, inst.horizon)
        got = pricer.run(pi, w, 10).min_rc
        assert got == pytest.approx(_brute_min_rc(inst, pi, w, bound), abs=1e-9)
        assert _brute_min_rc(inst, pi, w, bound + 4) >= got - 1e-9


def test_periodic_lp_without_a_warm_start():
    inst = uniform_instance(1, 3, 10, 1, 1, 1, mode="periodic")
    out = Sortie(stop_at_upper=False).solve(inst, fleet_bound=2, warm=None, time_limit_s=30, progress=silent())
    assert out.closed and out.lp_value == pytest.approx(1.375)
    assert out.schedule is not None and verify(inst, out.schedule).ok and out.schedule.fleet == 2


@pytest.mark.parametrize("inst", PERIODIC, ids=lambda i: i.name)
def test_periodic_decode_round_trip(inst):
    warm = solve(inst, "spares").schedule
    flights = flights_of(warm)
    assert flights and all(0 <= f.depart < inst.horizon for f in flights)
    s = decode(inst, flights)
    report = verify(inst, s)
    assert report.ok, report.violations[:3]
    assert s.fleet <= warm.fleet
    key = lambda f: (f.depart, f.actions)  # noqa: E731
    assert sorted(flights_of(s), key=key) == sorted(flights, key=key)


def test_periodic_decode_wraps_a_sortie_longer_than_the_period():
    # P = 2, one subarea: one sortie covers slots 1 and 2 (= 0 mod 2) and is busy in 0..4 with
    # its charge slot, so at slot 0 two earlier copies are still in progress (covering, charging).
    inst = uniform_instance(1, 2, 10, 1, 1, 1, mode="periodic")
    long = Flight(0, 3, ((MOVE, 0, 1), (COVER, 1, 0), (COVER, 1, 0), (MOVE, 1, 0)))
    s = decode(inst, [long])
    assert verify(inst, s).ok
    assert s.rows == s.fleet == 3  # busy slots 0, 2, 4 fall on slot 0 of the cycle
    assert s.initial is not None
    assert sorted((st.location, st.battery, st.charge_done) for st in s.initial) == [
        (0, 6.0, 0),  # home, one charge slot owed
        (0, 10.0, None),  # full at the station: it departs in slot 0
        (1, 8.0, None),  # covering
    ]
    assert flights_of(s) == [long]


def test_periodic_coverage_needs_every_slot_so_the_decode_of_too_few_flights_fails_the_verifier():
    inst = uniform_instance(1, 4, 10, 1, 1, 1, mode="periodic")
    s = decode(inst, [Flight(0, 3, ((MOVE, 0, 1), (COVER, 1, 0), (COVER, 1, 0), (MOVE, 1, 0)))])
    assert set(verify(inst, s).by_rule()) == {"coverage"}


def test_periodic_sortie_length_bound_with_free_moves():
    """Moves between subareas may cost 0: a sortie can wander as long as it likes, and the
    pricing stops at C + (C + 1)(N P - 1) actions between the move out and home (docs/formulation.md)."""
    move = [[0, 1, 1], [1, 0, 0], [1, 0, 0]]
    inst = SlottedInstance(2, 4, 3.0, [0, 1, 1], move, 1, name="free-moves", mode="periodic")
    c = sortie_cover_cap(inst)
    assert c == 1 and sortie_length_bound(inst) == 2 + c + (c + 1) * (2 * 4 - 1)
    _, out = _run(inst)
    assert out.closed and out.lp_value == pytest.approx(_network_lp(inst), abs=1e-6)
    # With positive costs the battery bounds the length: E = 10, out and home 1, covers 1 -> 8 between.
    assert sortie_length_bound(uniform_instance(2, 4, 10, 1, 1, 1, mode="periodic")) == 10


def test_periodic_instance_solved_optimal_by_the_sortie_model_agrees_with_aggregated():
    inst = generate("line", n=2, horizon=5, mode="periodic")
    assert combinatorial_bound(inst) == 3
    sortie = solve(inst, "milp", MilpParams(formulation="sortie", time_limit_s=30, threads=1))
    aggregated = solve(inst, "milp", MilpParams(formulation="aggregated", time_limit_s=30, threads=1))
    assert sortie.status == aggregated.status == "optimal"
    assert sortie.uavs == aggregated.uavs == 4 and sortie.verified
    assert sortie.bound == 4 and sortie.bound_source == "sortie_lp"  # the LP proves it, not the capacity


def test_the_master_time_limit_counts_from_now_not_from_its_first_run():
    """HiGHS sums its run time over every run of one instance; the master's limit is from now."""
    inst = generate("grid", rows=2, cols=2, horizon=12)
    m = Master(inst)
    m.add(flights_of(solve(inst, "spares").schedule))
    pricer = Pricer(inst)
    for _ in range(3):
        lp = m.solve_lp(math.inf)
        assert lp is not None
        m.add(pricer.run(lp[1], lp[2], 50).flights)
    spent = m.h.getRunTime()
    assert spent > 0
    assert m.solve_lp(5.0) is not None
    assert m.h.getOptionValue("time_limit")[1] == pytest.approx(spent + 5.0)


def test_a_time_limit_spent_before_the_first_pricing_is_an_outcome():
    inst = generate("grid", rows=3, cols=3, horizon=36)
    warm = solve(inst, "spares").schedule
    out = Sortie().solve(inst, fleet_bound=1, warm=warm, time_limit_s=1e-6, progress=silent())
    assert not out.closed and out.lp_value is None and "time limit" in out.message


def _one_subarea_max_covers(horizon: int, battery: float, cover: float, move: float, tc: int) -> int:
    """Most covers one UAV flies over the horizon on one subarea, by a plain DP over its sorties
    (depart in d, k covers in d+1..d+k, home in d+k+1, ready again in d+k+tc+2)."""
    k_max = int((battery - 2 * move) // cover)
    best = [0] * (horizon + 3)  # best[t]: most covers from slot t on, the UAV ready in t
    for d in range(horizon, -1, -1):
        best[d] = best[d + 1]
        for k in range(1, k_max + 1):
            if d + k > horizon - 1:  # covers lie in slots 1..T-1, home by slot T
                break
            best[d] = max(best[d], k + best[min(d + k + tc + 2, horizon + 2)])
    return best[0]


@pytest.mark.parametrize("horizon, battery, tc", [(8, 5, 1), (12, 6, 0), (15, 7, 2), (20, 4, 1)])
def test_timeline_pricing_finds_the_most_covers_of_one_uav(horizon, battery, tc):
    inst = uniform_instance(1, horizon, battery, 1.0, 1.0, tc, name="one")
    pi = np.zeros((2, horizon + 1))
    pi[1, 1:horizon] = 1.0
    ch = Pricer(inst).chain(pi)
    assert -ch.value == _one_subarea_max_covers(horizon, battery, 1.0, 1.0, tc)
    assert sum(len(f.covers) for f in ch.flights) == -ch.value


@pytest.mark.parametrize("inst", CASES, ids=lambda i: i.name)
def test_timeline_chains_are_one_uav_and_their_bound_is_the_lp_at_the_optimal_duals(inst):
    """The chain is a valid one-UAV timeline worth its value; the timeline bound at the uniform
    duals is at least the capacity argument; at the closed master's duals it equals the LP."""
    rng = np.random.default_rng(7)
    pi = np.zeros((inst.subareas + 1, inst.horizon + 1))
    pi[1:, 1 : inst.horizon] = rng.uniform(-0.2, 1.0, size=(inst.subareas, inst.horizon - 1))
    ch = Pricer(inst).chain(pi)
    assert ch.value == pytest.approx(-sum(pi[j, t] for f in ch.flights for j, t in f.covers), abs=1e-9)
    for f in ch.flights:
        assert flight_energy_left(inst, f) >= -tolerance(inst.battery)
    assert all(a.busy_until(inst) < b.depart for a, b in zip(ch.flights, ch.flights[1:]))
    assert decode(inst, list(ch.flights)).fleet <= 1
    _, out = _run(inst)
    lp = _network_lp(inst)
    assert out.chain_bound is not None and out.chain_bound <= lp + 1e-6
    assert out.chain_bound == pytest.approx(lp, abs=1e-6)
    n, length = inst.subareas, inst.horizon - 1
    cap = uav_cover_capacity(length, sortie_cover_cap(inst), inst.charge_slots + 2)
    assert out.chain_bound >= n * length / cap - 1e-9


def test_timeline_bound_is_19_on_the_paper_instance():
    """The issue's target: a bound of 19 on paper-4x4 from the exact-energy relaxation (every
    cover worth 1: 16 * 192 / 168 = 18.29), from one timeline pricing pass."""
    from pathlib import Path

    from uavmilp import read_instance
    from uavmilp.discretize import as_slotted
    from uavmilp.milp.highs import ceil_bound
    from uavmilp.milp.sortie import chain_bound

    inst = as_slotted(read_instance(Path(__file__).resolve().parents[2] / "instances" / "paper-4x4.json"))
    pi = np.zeros((inst.subareas + 1, inst.horizon + 1))
    pi[1:, 1 : inst.horizon] = 1.0
    ch = Pricer(inst).chain(pi)
    value = chain_bound(inst, pi, ch.value, 0.0, math.inf)
    assert value == pytest.approx(16 * 192 / 168)
    assert ceil_bound(value) == 19


def test_a_bound_meeting_the_warm_start_ends_the_generation():
    """tiny: the timeline bound at uniform duals is 10/3, so 4 = the warm start's fleet: no column
    generation, no MIP, the warm start stands (the solve layer reports it as bound-met)."""
    inst = CASES[0]
    warm = solve(inst, "spares").schedule
    out = Sortie().solve(inst, fleet_bound=combinatorial_bound(inst), warm=warm, time_limit_s=60, progress=silent())
    assert out.bound == warm.fleet == 4
    assert out.iterations == 0 and out.schedule is None and not out.closed
    assert "meets the warm start" in out.message


@pytest.mark.parametrize("inst", CASES, ids=lambda i: i.name)
def test_timeline_duals_are_dual_feasible_for_the_whole_lp(inst):
    """From any cover duals, the timeline pricing's ready costs give (π, w) with Σ w = 1 and no sortie
    of negative reduced cost (exact pricing over all sorties), worth the timeline bound Σ π / (−h)."""
    from uavmilp.milp.sortie import chain_bound, chain_duals

    rng = np.random.default_rng(11)
    pi = np.zeros((inst.subareas + 1, inst.horizon + 1))
    pi[1:, 1 : inst.horizon] = rng.uniform(-0.1, 1.0, size=(inst.subareas, inst.horizon - 1))
    pricer = Pricer(inst)
    ch = pricer.chain(pi)
    got = chain_duals(pi, ch.ready)
    assert got is not None
    pi_n, w_n = got
    assert (w_n >= 0).all() and w_n.sum() == pytest.approx(1.0)
    assert pricer.run(pi_n, w_n, limit=5).min_rc >= -1e-9
    value = float(pi_n[1:, 1 : inst.horizon].sum())
    assert value == pytest.approx(chain_bound(inst, pi, ch.value, 0.0, math.inf))
    assert value <= _network_lp(inst) + 1e-6


def _profile_bound(inst: SlottedInstance) -> float:
    from uavmilp.milp.sortie import chain_bound, time_profile_duals

    pi = time_profile_duals(inst)
    assert pi is not None and (pi >= 0).all()
    return chain_bound(inst, pi, Pricer(inst).chain(pi).value, 0.0, math.inf)


@pytest.mark.parametrize("inst", CASES, ids=lambda i: i.name)
def test_time_profile_bound_never_exceeds_the_lp(inst):
    assert _profile_bound(inst) <= _network_lp(inst) + 1e-6


@pytest.mark.parametrize("horizon, battery, tc", [(12, 5, 1), (15, 7, 2), (20, 4, 0), (30, 9, 3)])
def test_time_profile_bound_is_the_lp_on_one_subarea(horizon, battery, tc):
    """One subarea: the profile LP is the instance's own LP, and the timeline bound at its duals is it."""
    inst = uniform_instance(1, horizon, battery, 1.0, 1.0, tc, name="one")
    assert _profile_bound(inst) == pytest.approx(_network_lp(inst), abs=1e-6)


@pytest.mark.parametrize(
    "kw, bound",
    [({}, 19), ({"battery_wh": 990.0}, 19), ({"charge_min": 10.0}, 20)],
    ids=["paper-4x4", "fig4-990Wh", "fig6-10min"],
)
def test_time_profile_bound_on_the_paper_rows(kw, bound):
    """Table II and the two open rows of figs. 4 and 6: 18.37, 18.06 and 19.56, so 19, 19 and 20,
    the fleets the heuristics reach there (those rows are closed)."""
    from uavmilp import physical_from_dict
    from uavmilp.discretize import as_slotted
    from uavmilp.generate import table2
    from uavmilp.milp.highs import ceil_bound

    inst = as_slotted(physical_from_dict(table2(**kw)))
    assert ceil_bound(_profile_bound(inst)) == bound


def test_the_summary_says_when_the_sortie_bound_is_lagrangian_and_when_it_is_the_lp():
    """tiny: the timeline bound meets the warm start before pricing closes (a Lagrangian bound on the
    LP); grid-2x2 runs to the end: pricing closes and the bound is the LP's own value."""
    from uavmilp import MilpParams

    early = solve(CASES[0], "milp", MilpParams(formulation="sortie", force=True, threads=1))
    assert early.stats is not None and early.stats.lp_bound == 4
    assert early.stats.lp_model is not None and "Lagrangian bound" in early.stats.lp_model
    closed = solve(CASES[5], "milp", MilpParams(formulation="sortie", force=True, threads=1))
    assert closed.stats is not None and any("pricing closed" in n for n in closed.stats.notes)
    assert closed.stats.lp_model == "the sortie model"
