"""The HiGHS route: every model status has a termination, threads can change
between solves and differ between two solves at once, options go through one
funnel, a gap tolerance is never an optimum, and a Ctrl-C stops HiGHS."""

from __future__ import annotations

import _thread
import os
import sys
import threading
import time

import highspy
import numpy as np
import pytest
import scipy.sparse as sp

from uavmilp.errors import InputError
from uavmilp.generate import Energies, generate
from uavmilp.milp import highs as highs_mod
from uavmilp.milp.aggregated import matrix_from_network
from uavmilp.milp.highs import MatrixModel, ceil_bound, load, new_highs, set_options, solve_mip, termination_map
from uavmilp.milp.network import build_network
from uavmilp.progress import Clock, silent
from uavmilp.result import Termination


def test_every_model_status_is_mapped():
    statuses = [getattr(highspy.HighsModelStatus, n) for n in dir(highspy.HighsModelStatus) if n.startswith("k")]
    table = termination_map()
    assert set(statuses) <= set(table)
    assert table[highspy.HighsModelStatus.kOptimal] == Termination.OPTIMAL
    assert table[highspy.HighsModelStatus.kTimeLimit] == Termination.TIME_LIMIT
    assert table[highspy.HighsModelStatus.kInfeasible] == Termination.INFEASIBLE
    assert table[highspy.HighsModelStatus.kInterrupt] == Termination.INTERRUPTED


def _knapsack() -> MatrixModel:
    # max x0 + x1 s.t. 2 x0 + 2 x1 <= 3, integers in [0, 5]: needs branching or cuts, optimum -1
    return MatrixModel(
        cost=np.array([-1.0, -1.0]),
        a=sp.csc_array(np.array([[2.0, 2.0]])),
        col_lower=np.zeros(2),
        col_upper=np.full(2, 5.0),
        row_lower=np.array([-np.inf]),
        row_upper=np.array([3.0]),
        integral=np.ones(2, dtype=np.int32),
    )


def test_threads_may_change_between_solves():
    for threads in (1, 2, None, 1):
        options = [] if threads is None else [("threads", threads)]
        run = solve_mip(load(_knapsack(), options), Clock(10.0), None, silent())
        assert run.termination == Termination.OPTIMAL and run.objective == -1.0


def test_two_solves_in_two_threads_with_different_thread_counts():
    out: dict[int, Termination] = {}

    def go(threads: int) -> None:
        out[threads] = solve_mip(load(_knapsack(), [("threads", threads)]), Clock(10.0), None, silent()).termination

    workers = [threading.Thread(target=go, args=(k,)) for k in (1, 2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(30)
    assert out == {1: Termination.OPTIMAL, 2: Termination.OPTIMAL}


def test_an_unknown_option_is_bad_input_naming_it():
    with pytest.raises(InputError, match="no_such_option"):
        set_options(new_highs(), [("no_such_option", 1)])
    with pytest.raises(InputError, match="threads"):
        set_options(new_highs(), [("threads", "many")])


def _slow_model() -> MatrixModel:
    # the line of 6 at T = 36: HiGHS needs minutes to close its gap of one UAV
    inst = generate("line", n=6, horizon=36, energies=Energies())
    return matrix_from_network(build_network(inst), 11, None)


def test_a_keyboard_interrupt_stops_highs_within_seconds_and_keeps_its_bound():
    h = load(_slow_model(), [("threads", 1)])
    clock = Clock()
    timer = threading.Timer(2.0, _thread.interrupt_main)  # what a Ctrl-C does to the main thread
    timer.start()
    t0 = time.perf_counter()
    run = solve_mip(h, clock, None, silent())
    took = time.perf_counter() - t0
    timer.join()
    assert run.termination == Termination.INTERRUPTED and clock.interrupted
    assert took < 10.0
    # Stopped through its callbacks, HiGHS reports its bound; abandoned in its root LP (where it checks
    # for no interrupt), no bound was seen yet, and the caller keeps the bounds it had before.
    assert run.highs_status == "abandoned after an interrupt" or run.dual_bound >= 10.8
    # HiGHS is left in a state to solve again
    again = solve_mip(load(_knapsack()), Clock(10.0), None, silent())
    assert again.termination == Termination.OPTIMAL


def test_a_gap_tolerance_is_a_gap_limit_not_an_optimum():
    h = load(_slow_model(), [("threads", 1)])
    run = solve_mip(h, Clock(60.0), 0.2, silent())
    assert run.x is not None and run.dual_bound is not None
    # "optimal" only with a proof: the rounded-up dual bound meets the objective; else it is a gap limit
    proven = ceil_bound(run.dual_bound) >= round(run.objective)
    assert run.termination == (Termination.OPTIMAL if proven else Termination.GAP_LIMIT)


def test_feasibility_check():
    m = _knapsack()
    assert m.is_feasible(np.array([1.0, 0.0]))
    assert not m.is_feasible(np.array([1.0, 1.0]))  # 4 > 3
    assert not m.is_feasible(np.array([0.5, 0.0]))  # not integral


def test_ceil_bound():
    assert ceil_bound(5.0000000001) == 5  # solver noise above an integer
    assert ceil_bound(5.2) == 6
    assert ceil_bound(None) is None and ceil_bound(float("inf")) is None


def test_a_deadline_overrun_stopped_by_the_race_is_a_time_limit_not_an_interrupt(monkeypatch):
    """HiGHS does not always stop at its own time_limit (its root LP and sub-MIPs check it rarely);
    the race then stops it through its callbacks, and HiGHS says "interrupted". That is the
    deadline, not a Ctrl-C: line-6-T36 with HiGHS's own limit out of the way, stopped by the race."""
    monkeypatch.setattr(highs_mod, "OVERRUN_S", 0.0)
    monkeypatch.setattr(highs_mod, "GRACE_S", 60.0)  # never abandoned: stopped through its callbacks
    h = load(_slow_model(), [("threads", 1)])
    clock = Clock(1.0)
    run = solve_mip(h, clock, None, silent(), options=[("time_limit", 1e6)])
    assert not clock.interrupted and run.highs_status == "Interrupted by user"
    assert run.termination == Termination.TIME_LIMIT


class _DeafHighs:
    """A stand-in for a Highs instance whose run does not look at its interrupt callbacks (as
    HiGHS's root node does not): it ends only when the test lets it."""

    class _Callback:
        def subscribe(self, f):
            pass

        def unsubscribe(self, f):
            pass

    def __init__(self) -> None:
        self.cbSimplexInterrupt = self.cbIpmInterrupt = self.cbMipInterrupt = self._Callback()
        self.release, self.started = threading.Event(), threading.Event()
        self.tid: int | None = None

    def run(self) -> None:
        self.tid = threading.get_native_id()
        self.started.set()
        self.release.wait(30.0)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a thread's own priority is Linux's")
def test_an_abandoned_run_goes_on_at_the_lowest_cpu_priority(monkeypatch):
    """A run the race has to abandon keeps its thread until HiGHS stops on its own: that thread
    must not take CPU from what the process runs next, so it is demoted to nice 19."""
    monkeypatch.setattr(highs_mod, "GRACE_S", 0.05)
    deaf = _DeafHighs()
    clock = Clock(10.0)
    clock.cancel()  # the question is settled elsewhere: the race asks the run to stop at once
    mine = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
    try:
        ended = highs_mod.race([deaf], clock, [highs_mod._Watch()])
        assert deaf.started.wait(5.0) and deaf.tid is not None
        assert ended == [False]
        assert os.getpriority(os.PRIO_PROCESS, deaf.tid) == highs_mod.LOWEST_PRIORITY
        assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == mine  # the caller keeps its own
    finally:
        deaf.release.set()


def _tiny_lp(threads: int):
    """min x0 + x1 with x0 + x1 >= 1: optimum 1."""
    h = new_highs([("threads", threads)])
    h.addCols(
        2, np.ones(2), np.zeros(2), np.full(2, np.inf), 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0)
    )
    h.addRow(1.0, np.inf, 2, np.array([0, 1], np.int32), np.ones(2))
    return h


def test_run_here_solves_even_where_this_threads_scheduler_has_another_thread_count():
    """HiGHS refuses a run whose thread count differs from the scheduler the thread already set
    up; run_here then solves it in a thread of its own."""
    box = []

    def work() -> None:  # a fresh thread, so no earlier test's scheduler is in the way
        first = _tiny_lp(2)
        first.run()
        second = _tiny_lp(1)
        refused = second.run() == highspy.HighsStatus.kError  # the clash run_here works around
        box.append((refused, highs_mod.run_here(second, Clock()), second.getModelStatus()))

    t = threading.Thread(target=work)
    t.start()
    t.join()
    refused, finished, status = box[0]
    assert refused and finished and status == highspy.HighsModelStatus.kOptimal


def test_run_here_solves_a_refused_run_of_an_instance_that_has_run_before():
    """The refusal leaves the status of the instance's previous run in place (here an iteration
    limit): run_here must still solve it, not take that stale status for an answer."""
    second = _tiny_lp(1)
    box = []

    def stopped() -> None:  # an earlier run of the same instance, stopped at once
        highs_mod.set_options(second, [("presolve", "off"), ("simplex_iteration_limit", 0)])
        second.run()
        box.append(second.getModelStatus())

    def work() -> None:
        first = _tiny_lp(2)
        first.run()  # this thread's scheduler now has another thread count than second's
        highs_mod.set_options(second, [("simplex_iteration_limit", 2**31 - 1)])
        box.append(highs_mod.run_here(second, Clock()))
        box.append(second.getModelStatus())

    for target in (stopped, work):
        t = threading.Thread(target=target)
        t.start()
        t.join()
    assert box[0] == highspy.HighsModelStatus.kIterationLimit
    assert box[1] is True and box[2] == highspy.HighsModelStatus.kOptimal
