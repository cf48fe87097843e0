"""The paper's x/y/z model: its sets, the tolerance of its battery rows, its symmetry breakers."""

from __future__ import annotations

import numpy as np
import pytest

from uavmilp import MilpParams, SlottedInstance, schedule_from_dict, solve_milp, uniform_instance
from uavmilp.energy import REL_TOL
from uavmilp.generate import Energies, generate
from uavmilp.milp.compile import compile_model
from uavmilp.milp.paper import build_paper_model, warm_start_values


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

    def lying(h, clock, gap, progress, objective="fleet", options=()):
        if objective == "moves":  # the paper model's fixed-fleet steps (the network check calls HiGHS itself)
            return highs.MipRun(highs.Termination.INFEASIBLE, "Infeasible", None, None, None, 0, 0.0)
        return real(h, clock, gap, progress, objective, options)

    monkeypatch.setattr("uavmilp.milp.solve.solve_mip", lying)
    r = solve_milp(LINE3, MilpParams(formulation="paper", force=True, time_limit_s=20.0))
    assert r.bound <= 6
    assert any("is not taken" in n for n in r.stats.notes)
