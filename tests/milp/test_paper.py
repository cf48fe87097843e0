"""The paper's x/y/z model: its sets, the tolerance of its battery rows, its symmetry breakers."""

from __future__ import annotations

import numpy as np
import pytest

from uavmilp import MilpParams, SlottedInstance, schedule_from_dict, solve_milp, uniform_instance
from uavmilp.energy import REL_TOL
from uavmilp.generate import Energies, generate
from uavmilp.milp.compile import compile_model
from uavmilp.milp.paper import BREAKERS, build_paper_model, warm_start_values


def test_sparse_sets_follow_the_start_and_end_rules():
    inst = uniform_instance(2, 6, 5, 1, 1, 1)
    m = build_paper_model(inst, uavs=3)
    assert all(i == 0 for i, j, _, t in m.MOVES if t == 0)  # slot 0: only out of the station
    assert all(j == 0 for i, j, _, t in m.MOVES if t == inst.horizon)  # slot T: only home
    assert {t for _, _, t in m.COVERS} == set(range(1, inst.horizon))
    assert hasattr(m, "used_uavs_come_first") and not hasattr(
        build_paper_model(inst, 3, symmetry=False), "used_uavs_come_first"
    )


def test_battery_rows_allow_the_tolerance():
    # E = 12 - 5e-9: one UAV out, 10 covers, home uses 12 and ends at -5e-9, within eps
    inst = SlottedInstance(1, 11, 11.999999995, (0.0, 1.0), ((0.0, 1.0), (1.0, 0.0)), 2, name="edge")
    row = ["move:0>1", *["cover:1"] * 10, "move:1>0"]
    schedule = schedule_from_dict({"format": "uavmilp-schedule/1", "actions": [row]})
    matrix, keys, _ = compile_model(build_paper_model(inst, uavs=1))
    values = warm_start_values(inst, schedule, 1)
    x = np.array([values.get(k, 0.0) for k in keys])
    assert matrix.is_feasible(x, tol=REL_TOL / 10)
    b = [values[("b", (1, t))] for t in range(inst.horizon + 1)]
    assert min(b) < 0  # the battery really dips below zero, in units of E


# Issue 16, item 8: instances on which the paper model gave false proofs. Each entry: the instance and
# its optimum (verified by the aggregated model and by the heuristics meeting the combinatorial bound).
LINE3 = generate("line", n=3, horizon=8, energies=Energies(battery=16, cover=2, move_base=2, move_per_unit=1))
ONE_SHOT_8 = generate("line", n=3, horizon=8, energies=Energies(3, 1, 1, 0, 1, 10))
ONE_SHOT_10 = generate("line", n=3, horizon=10, energies=Energies(3, 1, 1, 0, 1, 10))
FALSE_PROOFS = [(LINE3, 6), (ONE_SHOT_8, 21), (ONE_SHOT_10, 27)]


@pytest.mark.parametrize("search", ["descent", "min-fleet"])
@pytest.mark.parametrize("options", [{"force": True}, {"warm_start": False}], ids=["forced", "no-warm-start"])
@pytest.mark.parametrize(("inst", "optimum"), FALSE_PROOFS, ids=lambda v: getattr(v, "name", str(v)))
def test_the_paper_model_proves_nothing_false(inst, optimum, search, options):
    r = solve_milp(inst, MilpParams(formulation="paper", search=search, time_limit_s=3.0, **options))
    assert r.status != "infeasible"
    assert r.bound is not None and r.bound <= optimum
    if r.verified:
        assert r.uavs >= optimum and (r.status == "optimal") == (r.uavs == r.bound)


def test_a_paper_proof_the_network_contradicts_is_not_taken(monkeypatch):
    """A paper model that claims "no schedule with at most k UAVs" where the network finds one:
    the weaker bound stands and the result says so."""
    from uavmilp.milp import highs

    real = highs.solve_mip

    def lying(h, clock, gap, progress, objective="fleet", options=(), others=()):
        if objective == "moves":  # the paper model's fixed-fleet steps (the network check calls HiGHS itself)
            for other in others:  # a racer of another engine is not started: the lie answers at once
                other.ask_stop()
            return highs.MipRun(highs.Termination.INFEASIBLE, "Infeasible", None, None, None, 0, 0.0)
        return real(h, clock, gap, progress, objective, options, others)

    monkeypatch.setattr("uavmilp.milp.solve.solve_mip", lying)
    r = solve_milp(LINE3, MilpParams(formulation="paper", force=True, time_limit_s=20.0))
    assert r.bound <= 6
    assert any("is not taken" in n for n in r.stats.notes)


# Symmetry breakers (docs/formulation.md, "Symmetry between identical UAVs").
SPARES_2 = [  # a verified 4-UAV schedule of uniform_instance(2, 6, 5, 1, 1, 1), rows not in departure order
    ["idle", "idle", "idle", "move:0>1", "cover:1", "cover:1", "move:1>0"],
    ["move:0>2", "cover:2", "cover:2", "move:2>0", "charge", "idle", "idle"],
    ["idle", "idle", "move:0>2", "cover:2", "cover:2", "cover:2", "move:2>0"],
    ["move:0>1", "cover:1", "cover:1", "cover:1", "move:1>0", "charge", "idle"],
]


def _matrix_and_values(breakers):
    inst = uniform_instance(2, 6, 5, 1, 1, 1)
    schedule = schedule_from_dict({"format": "uavmilp-schedule/1", "actions": SPARES_2})
    matrix, keys, _ = compile_model(build_paper_model(inst, uavs=5, breakers=breakers))
    return matrix, keys, warm_start_values(inst, schedule, 5)


def _vector(keys, values, swap=None):
    """The values as a vector over ``keys``; ``swap`` = (m1, m2) exchanges two UAVs' labels."""
    rename = {} if swap is None else {swap[0]: swap[1], swap[1]: swap[0]}

    def key(name, idx):
        if name == "x":
            return name, rename.get(idx, idx)
        if name == "y":
            return name, (*idx[:2], rename.get(idx[2], idx[2]), idx[3])
        if name == "z":
            return name, (idx[0], rename.get(idx[1], idx[1]), idx[2])
        return name, (rename.get(idx[0], idx[0]), idx[1])

    moved = {key(n, i): v for (n, i), v in values.items()}
    return np.array([moved.get(k, 0.0) for k in keys])


def test_the_warm_start_labelling_satisfies_every_breaker_at_once():
    matrix, keys, values = _matrix_and_values(BREAKERS)
    assert matrix.is_feasible(_vector(keys, values))
    departures = [min((t, j) for (name, (i, j, m, t)) in _moves(values) if i == 0 and m == u) for u in range(1, 5)]
    assert departures == sorted(departures) == [(0, 1), (0, 2), (2, 2), (3, 1)]
    assert values[("x", 5)] == 0.0


def _moves(values):
    return [(name, idx) for (name, idx), v in values.items() if name == "y" and v == 1.0]


@pytest.mark.parametrize("breaker", BREAKERS[1:])
def test_a_departure_breaker_cuts_the_swapped_labelling_only(breaker):
    """UAVs 1 (departs to 1 in slot 0) and 3 (to 2 in slot 2) swapped: both used, so ordered use
    still holds; the departure orders do not."""
    matrix, keys, values = _matrix_and_values(("used_uavs_come_first", breaker))
    assert matrix.is_feasible(_vector(keys, values))
    assert not matrix.is_feasible(_vector(keys, values, swap=(1, 3)))
    loose, loose_keys, _ = _matrix_and_values(("used_uavs_come_first",))
    assert loose.is_feasible(_vector(loose_keys, values, swap=(1, 3)))


def test_lexicographic_breaker_orders_ties_in_slot_by_subarea():
    """UAVs 1 (to subarea 1 in slot 0) and 2 (to subarea 2 in slot 0) swapped: same slot, so only
    the lexicographic order tells them apart."""
    index, index_keys, values = _matrix_and_values(("first_departures_in_index_order",))
    lex, lex_keys, _ = _matrix_and_values(("first_departures_in_lexicographic_order",))
    assert index.is_feasible(_vector(index_keys, values, swap=(1, 2)))
    assert not lex.is_feasible(_vector(lex_keys, values, swap=(1, 2)))


def test_an_unknown_breaker_is_refused():
    with pytest.raises(ValueError, match="unknown symmetry breakers"):
        build_paper_model(uniform_instance(1, 4, 4), 2, breakers=("fastest_first",))


TINY = [uniform_instance(2, 6, 5, 1, 1, 1), uniform_instance(1, 8, 4, 1, 1, 1), generate("line", n=2, horizon=7)]


@pytest.mark.parametrize("breakers", [BREAKERS[1:2], BREAKERS[2:3], BREAKERS], ids=["index", "lexicographic", "all"])
@pytest.mark.parametrize("inst", TINY, ids=lambda i: i.name)
def test_no_breaker_cuts_off_the_optimum(inst, breakers, monkeypatch):
    """Without a warm start (N (T-1) candidate UAVs) the model must find the optimum itself."""
    from uavmilp.milp import FORMULATIONS
    from uavmilp.milp.paper import Paper

    optimum = solve_milp(inst, MilpParams(warm_start=False, threads=1))
    assert optimum.status == "optimal"
    monkeypatch.setitem(FORMULATIONS, "paper", Paper(breakers=breakers))
    r = solve_milp(inst, MilpParams(formulation="paper", warm_start=False, threads=1, time_limit_s=20.0))
    assert r.status == "optimal" and r.verified and r.uavs == optimum.uavs
