"""The HiGHS route: every model status has a termination, threads can change
between solves, and bounds are rounded up safely."""

from __future__ import annotations

import highspy
import numpy as np
import scipy.sparse as sp

from uavmilp.milp.highs import TERMINATION, MatrixModel, ceil_bound, load, solve_mip
from uavmilp.progress import Clock, silent
from uavmilp.result import Termination


def test_every_model_status_is_mapped():
    statuses = [getattr(highspy.HighsModelStatus, n) for n in dir(highspy.HighsModelStatus) if n.startswith("k")]
    assert set(statuses) <= set(TERMINATION)
    assert TERMINATION[highspy.HighsModelStatus.kOptimal] == Termination.OPTIMAL
    assert TERMINATION[highspy.HighsModelStatus.kTimeLimit] == Termination.TIME_LIMIT
    assert TERMINATION[highspy.HighsModelStatus.kInfeasible] == Termination.INFEASIBLE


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
        run = solve_mip(load(_knapsack(), threads), 10.0, None, silent(Clock()))
        assert run.termination == Termination.OPTIMAL and run.objective == -1.0


def test_feasibility_check():
    m = _knapsack()
    assert m.is_feasible(np.array([1.0, 0.0]))
    assert not m.is_feasible(np.array([1.0, 1.0]))  # 4 > 3
    assert not m.is_feasible(np.array([0.5, 0.0]))  # not integral


def test_ceil_bound():
    assert ceil_bound(5.0000000001) == 5  # solver noise above an integer
    assert ceil_bound(5.2) == 6
    assert ceil_bound(None) is None and ceil_bound(float("inf")) is None
