"""The one route from a model in matrix form to HiGHS (highspy).

* :class:`MatrixModel` is a MILP as sparse matrices (what a formulation builds,
  directly or by compiling its Pyomo model);
* :func:`new_highs` makes a quiet Highs instance with the thread count set
  before anything starts HiGHS's global scheduler (HiGHS fixes the thread
  count of its scheduler at the first run of a process; a later, different
  ``threads`` option makes every solve fail, so the scheduler is reset when
  the count changes);
* :data:`TERMINATION` maps every ``HighsModelStatus`` to a
  :class:`~uavmilp.result.Termination`, as linopy's ``Highs`` class does;
* :func:`lp_bound` and :func:`solve_mip` run HiGHS and return plain numbers.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Any

import highspy
import numpy as np
import scipy.sparse as sp

from ..progress import Progress
from ..result import Termination

INT_TOL = 1e-6  # an objective within this of an integer counts as that integer

_MS = highspy.HighsModelStatus
TERMINATION: dict[highspy.HighsModelStatus, Termination] = {
    _MS.kNotset: Termination.SOLVER_ERROR,
    _MS.kLoadError: Termination.SOLVER_ERROR,
    _MS.kModelError: Termination.SOLVER_ERROR,
    _MS.kPresolveError: Termination.SOLVER_ERROR,
    _MS.kSolveError: Termination.SOLVER_ERROR,
    _MS.kPostsolveError: Termination.SOLVER_ERROR,
    _MS.kModelEmpty: Termination.SOLVER_ERROR,
    _MS.kMemoryLimit: Termination.MEMORY_LIMIT,
    _MS.kOptimal: Termination.OPTIMAL,
    _MS.kInfeasible: Termination.INFEASIBLE,
    _MS.kUnboundedOrInfeasible: Termination.SOLVER_ERROR,  # a fleet is never unbounded
    _MS.kUnbounded: Termination.SOLVER_ERROR,
    _MS.kObjectiveBound: Termination.CUTOFF,  # proven: nothing better than the objective bound
    _MS.kObjectiveTarget: Termination.BOUND_MET,  # the target is only ever set to a proven bound
    _MS.kTimeLimit: Termination.TIME_LIMIT,
    _MS.kIterationLimit: Termination.ITERATION_LIMIT,
    _MS.kSolutionLimit: Termination.ITERATION_LIMIT,
    _MS.kInterrupt: Termination.INTERRUPTED,
    _MS.kHighsInterrupt: Termination.INTERRUPTED,  # type: ignore[attr-defined]
    _MS.kUnknown: Termination.SOLVER_ERROR,
}


@dataclass(frozen=True)
class MatrixModel:
    """min cost·x s.t. row_lower <= A x <= row_upper, col_lower <= x <= col_upper,
    x integral where ``integral``.

    ``fleet_cut_row`` is the row ``F >= bound`` (its lower side is raised when
    a better bound is proven).
    """

    cost: np.ndarray
    a: sp.csc_array
    col_lower: np.ndarray
    col_upper: np.ndarray
    row_lower: np.ndarray
    row_upper: np.ndarray
    integral: np.ndarray
    fleet_cut_row: int | None = None

    @property
    def columns(self) -> int:
        return int(self.a.shape[1])

    @property
    def rows(self) -> int:
        return int(self.a.shape[0])

    def is_feasible(self, x: np.ndarray, tol: float = 1e-6) -> bool:
        """True when ``x`` satisfies every bound, row and integrality."""
        ax = self.a @ x
        ok = (
            np.all(x >= self.col_lower - tol)
            and np.all(x <= self.col_upper + tol)
            and np.all(ax >= self.row_lower - tol)
            and np.all(ax <= self.row_upper + tol)
        )
        frac = np.abs(x - np.rint(x))[self.integral.astype(bool)]
        return bool(ok and (frac.size == 0 or frac.max() <= tol))


_scheduler_threads = 0  # HiGHS's default option value: "choose"


def new_highs(threads: int | None = None, verbose: bool = False) -> highspy.Highs:
    """A Highs instance, quiet unless ``verbose``, with ``threads`` set safely.

    HiGHS prints a banner on stdout when the first instance of a process is
    made, which would spoil ``--json``, so file descriptor 1 points at
    /dev/null meanwhile.
    """
    global _scheduler_threads
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        h = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    h.setOptionValue("output_flag", bool(verbose))
    h.setOptionValue("log_to_console", bool(verbose))
    want = 0 if threads is None else int(threads)
    if want != _scheduler_threads:
        highspy.Highs.resetGlobalScheduler(True)
        _scheduler_threads = want
    h.setOptionValue("threads", want)
    return h


def load(model: MatrixModel, threads: int | None = None, verbose: bool = False) -> highspy.Highs:
    """A Highs instance holding ``model``."""
    h = new_highs(threads, verbose)
    a = model.a.tocsc()
    h.passModel(
        model.columns,
        model.rows,
        int(a.nnz),
        int(highspy.MatrixFormat.kColwise),
        int(highspy.ObjSense.kMinimize),
        0.0,
        np.ascontiguousarray(model.cost, dtype=float),
        np.ascontiguousarray(model.col_lower, dtype=float),
        np.ascontiguousarray(model.col_upper, dtype=float),
        np.ascontiguousarray(model.row_lower, dtype=float),
        np.ascontiguousarray(model.row_upper, dtype=float),
        a.indptr.astype(np.int32),
        a.indices.astype(np.int32),
        a.data.astype(float),
        np.ascontiguousarray(model.integral, dtype=np.int32),
    )
    return h


def set_start(h: highspy.Highs, x: np.ndarray) -> None:
    """Hand a complete MIP start to HiGHS."""
    n = len(x)
    h.setSolution(n, np.arange(n, dtype=np.int32), np.ascontiguousarray(x, dtype=float))


def lp_bound(
    model: MatrixModel, time_limit_s: float, threads: int | None, progress: Progress, without_cut: bool = True
) -> float | None:
    """The LP relaxation's optimum (by default without the fleet cut), or None
    if it did not finish."""
    h = load(model, threads)
    if without_cut and model.fleet_cut_row is not None:
        h.changeRowBounds(model.fleet_cut_row, -math.inf, math.inf)
    h.setOptionValue("solve_relaxation", True)
    # The flow LP is highly degenerate: the dual simplex crawls where an interior point method with
    # crossover takes a second (benchmarks/exact_scale.py); crossover makes the optimum a vertex.
    h.setOptionValue("solver", "ipm")
    h.setOptionValue("run_crossover", "on")
    if math.isfinite(time_limit_s):
        h.setOptionValue("time_limit", max(1e-3, float(time_limit_s)))
    _interrupt_on_heartbeat(h, progress, "LP")
    h.run()
    if h.getModelStatus() != _MS.kOptimal:
        return None
    return float(h.getInfo().objective_function_value)


@dataclass(frozen=True)
class MipRun:
    """What a MIP search ended with."""

    termination: Termination
    highs_status: str
    x: np.ndarray | None  # the best solution found, if any
    objective: float | None
    dual_bound: float | None
    nodes: int


def solve_mip(
    h: highspy.Highs, time_limit_s: float, gap: float | None, progress: Progress, objective: str = "fleet"
) -> MipRun:
    """Run the search in ``h`` with incumbent / bound progress lines (of ``objective``)."""
    if math.isfinite(time_limit_s):
        h.setOptionValue("time_limit", max(1e-3, float(time_limit_s)))
    if gap is not None:
        h.setOptionValue("mip_rel_gap", float(gap))
    last = [-math.inf]

    def report(e: Any) -> None:
        out = e.data_out
        improving = e.callback_type == highspy.cb.HighsCallbackType.kCallbackMipImprovingSolution
        now = time.perf_counter()
        if improving or now - last[0] >= 2.0:
            last[0] = now
            inc = "-" if not math.isfinite(out.mip_primal_bound) else f"{out.mip_primal_bound:g}"
            bnd = "-" if not math.isfinite(out.mip_dual_bound) else f"{out.mip_dual_bound:.3f}"
            progress.say(f"{objective}: incumbent {inc}  bound {bnd}  nodes {out.mip_node_count}")

    h.cbMipImprovingSolution.subscribe(report)
    h.cbMipInterrupt.subscribe(report)
    h.run()
    status = h.getModelStatus()
    info = h.getInfo()
    has_x = info.primal_solution_status == highspy.SolutionStatus.kSolutionStatusFeasible
    x = np.asarray(h.getSolution().col_value, dtype=float) if has_x else None
    dual = info.mip_dual_bound
    return MipRun(
        TERMINATION.get(status, Termination.SOLVER_ERROR),
        h.modelStatusToString(status),
        x,
        float(info.objective_function_value) if has_x else None,
        float(dual) if math.isfinite(dual) else None,
        int(info.mip_node_count),
    )


def _interrupt_on_heartbeat(h: highspy.Highs, progress: Progress, what: str) -> None:
    """Progress lines from inside a long simplex run."""

    def beat(e: Any) -> None:
        progress.maybe(f"{what} still running", every_s=Progress.heartbeat_s)

    h.cbSimplexInterrupt.subscribe(beat)


def ceil_bound(value: float | None) -> int | None:
    """A proven fractional lower bound on an integer fleet, rounded up."""
    if value is None or not math.isfinite(value):
        return None
    return math.ceil(value - INT_TOL)
