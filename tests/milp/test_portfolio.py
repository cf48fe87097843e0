"""The portfolio: every question of the descent raced by several HiGHS runs that differ in
their seed, the first answer wins and stops the others; the proof log says who answered."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import scipy.sparse as sp

from uavmilp import MilpParams, solve
from uavmilp.generate import generate
from uavmilp.milp import solve as milp_solve
from uavmilp.milp.certify import scip_available
from uavmilp.milp.highs import MatrixModel, MipRun, _Watch, _winner, load, race, set_options, solve_mip
from uavmilp.progress import Clock, silent
from uavmilp.result import ProofStep, Termination


def _market_split(rows: int = 4, cols: int = 32, seed: int = 5) -> MatrixModel:
    """Cornuéjols–Dawande market split: a tiny 0/1 system that branch and bound takes ages on."""
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 100, size=(rows, cols)).astype(float)
    rhs = np.floor(a.sum(axis=1) / 2)
    return MatrixModel(
        cost=np.zeros(cols),
        a=sp.csc_array(a),
        col_lower=np.zeros(cols),
        col_upper=np.ones(cols),
        row_lower=rhs,
        row_upper=rhs,
        integral=np.ones(cols, dtype=np.int32),
    )


def _infeasible() -> MatrixModel:
    # 2 x = 1 with x integer in [0, 3]: infeasible at once
    return MatrixModel(
        cost=np.zeros(1),
        a=sp.csc_array(np.array([[2.0]])),
        col_lower=np.zeros(1),
        col_upper=np.full(1, 3.0),
        row_lower=np.array([1.0]),
        row_upper=np.array([1.0]),
        integral=np.ones(1, dtype=np.int32),
    )


def test_the_first_answer_stops_the_other_racer():
    slow, quick = load(_market_split()), load(_infeasible())
    for h in (slow, quick):
        set_options(h, [("threads", 1), ("time_limit", 60.0)])
    t0 = time.perf_counter()
    run = solve_mip([slow, quick], Clock(60.0), None, silent())
    assert time.perf_counter() - t0 < 20  # the market split alone runs far longer
    assert run.termination == Termination.INFEASIBLE and run.racer == 1 and run.racers == 2
    assert slow.modelStatusToString(slow.getModelStatus()) == "Interrupted by user"


def test_a_limit_is_not_an_answer():
    """Both racers run to the deadline when neither settles the question."""
    a, b = load(_market_split(seed=1)), load(_market_split(seed=1))
    for h in (a, b):
        set_options(h, [("threads", 1), ("time_limit", 1.0)])
    t0 = time.perf_counter()
    ended = race([a, b], Clock(30.0), [_Watch(), _Watch()], decisive=lambda h: False)
    assert ended == [True, True] and time.perf_counter() - t0 >= 1.0
    assert {h.modelStatusToString(h.getModelStatus()) for h in (a, b)} == {"Time limit reached"}


def _run(term: Termination, dual: float | None, objective: float | None = None) -> MipRun:
    return MipRun(term, str(term), None, objective, dual, 3, 1.0)


def test_the_winner_is_the_first_to_answer_and_the_bound_the_best_of_all():
    w = _winner(
        [_run(Termination.TIME_LIMIT, 11.2), _run(Termination.INFEASIBLE, 10.0), _run(Termination.OPTIMAL, 9.0)],
        settled={Termination.INFEASIBLE, Termination.OPTIMAL},
    )
    assert (w.racer, w.racers, w.termination, w.dual_bound) == (1, 3, Termination.INFEASIBLE, 11.2)
    # no answer: the racer with the best incumbent
    w = _winner(
        [_run(Termination.TIME_LIMIT, None, 14.0), _run(Termination.TIME_LIMIT, 12.5, 13.0)],
        settled={Termination.INFEASIBLE},
    )
    assert (w.racer, w.objective, w.dual_bound) == (1, 13.0, 12.5)


def test_racers_are_the_cores_the_run_may_use(monkeypatch):
    monkeypatch.setattr(milp_solve, "available_cores", lambda: 4)
    assert milp_solve.racers(MilpParams()) == 4
    assert milp_solve.racers(MilpParams(threads=1)) == 1
    assert milp_solve.racers(MilpParams(threads=3)) == 3
    assert milp_solve.racers(MilpParams(threads=64)) == 4
    monkeypatch.setattr(milp_solve, "available_cores", lambda: 64)
    assert milp_solve.racers(MilpParams()) == milp_solve.MAX_RACERS


@pytest.mark.parametrize("threads", [1, 2])
def test_a_raced_descent_proves_the_same_optimum_and_logs_its_proof(monkeypatch, threads):
    """line-4-T36, forced: the LP bound meets the optimum 7, and the descent's one question
    (a schedule with at most 7 UAVs?) is answered by one racer of the portfolio (HiGHS seeds only:
    SCIP's place in it is tested below, the sortie racer's in tests/milp/test_sortie_branch.py)."""
    monkeypatch.setattr(milp_solve, "available_cores", lambda: 2)
    inst = generate("line", n=4, horizon=36)
    params = MilpParams(threads=threads, time_limit_s=60.0, force=True, scip=False, sortie_racer=False)
    r = solve(inst, "milp", params)
    assert r.status == "optimal" and r.uavs == 7 and r.bound == 7
    steps = r.stats.descent
    assert steps and all(isinstance(s, ProofStep) for s in steps)
    assert all(s.racers == threads and 0 <= s.racer < threads for s in steps if s.nodes is not None)
    assert all(s.engine.startswith("HiGHS ") and s.model == "the aggregated model" for s in steps)
    logged = r.to_dict()["descent"]
    assert logged[0]["fleet"] == 7 and logged[0]["outcome"] == "found" and logged[0]["racers"] == threads


def test_a_proof_step_reads_as_a_sentence():
    step = ProofStep(11, "infeasible", "HiGHS 1.16.1", "the aggregated model", 76, 287.0, 1, 2)
    assert step.describe() == "at most 11 UAVs: infeasible (76 nodes, 287 s, racer 1 of 2)"
    assert step.to_dict()["nodes"] == 76 and "racer" in step.to_dict()
    assert ProofStep(5, "network check: agrees").describe() == "at most 5 UAVs: network check: agrees"


# -- SCIP in the portfolio -----------------------------------------------------------------------------

needs_scip = pytest.mark.skipif(not scip_available(), reason="pyscipopt is not installed")


@needs_scip
def test_scip_answers_a_question_and_stops_a_slower_highs():
    """SCIP proves 2 x = 1 infeasible at once; the HiGHS run on a market split is stopped."""
    from uavmilp.milp.scip import ScipRacer

    slow = load(_market_split())
    set_options(slow, [("threads", 1), ("time_limit", 60.0)])
    clock = Clock(60.0)
    t0 = time.perf_counter()
    run = solve_mip([slow], clock, None, silent(), others=[ScipRacer(_infeasible(), 1.0, clock)])
    assert time.perf_counter() - t0 < 20
    assert run.termination == Termination.INFEASIBLE and run.racer == 1 and run.racers == 2
    assert run.highs_status == "SCIP infeasible"


@needs_scip
def test_a_scip_solution_is_a_full_vector_of_the_matrix():
    from uavmilp.milp.scip import ScipRacer

    m = MatrixModel(
        cost=np.array([1.0, 1.0]),
        a=sp.csc_array(np.array([[1.0, 1.0]])),
        col_lower=np.zeros(2),
        col_upper=np.full(2, 3.0),
        row_lower=np.array([2.0]),
        row_upper=np.array([np.inf]),
        integral=np.ones(2, dtype=np.int32),
    )
    clock = Clock(10.0)
    racer = ScipRacer(m, 1.0, clock)
    racer.start(threading.Event())
    assert racer.done.wait(10.0) and racer.settled()
    run = racer.result()
    assert run.x is not None and m.is_feasible(run.x) and run.x.sum() >= 2


@needs_scip
def test_a_descent_with_scip_logs_which_engine_answered(monkeypatch):
    monkeypatch.setattr(milp_solve, "available_cores", lambda: 2)
    inst = generate("line", n=4, horizon=36)
    r = solve(inst, "milp", MilpParams(time_limit_s=60.0, force=True))
    assert r.status == "optimal" and r.uavs == 7
    step = r.stats.descent[0]
    assert step.racers == 2 and (step.engine.startswith("SCIP ") == (step.racer == 1))
    off = solve(inst, "milp", MilpParams(time_limit_s=60.0, force=True, scip=False))
    assert all(s.engine.startswith("HiGHS ") for s in off.stats.descent) and off.uavs == 7


def test_without_scip_the_portfolio_is_highs_alone(monkeypatch):
    from uavmilp.milp import certify

    monkeypatch.setattr(milp_solve, "available_cores", lambda: 2)
    monkeypatch.setattr(certify, "scip_available", lambda: False)
    r = solve(generate("line", n=4, horizon=36), "milp", MilpParams(time_limit_s=60.0, force=True))
    assert r.uavs == 7 and all(s.engine.startswith("HiGHS ") and s.racers == 2 for s in r.stats.descent)
