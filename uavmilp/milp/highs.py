"""The one route from a model in matrix form to HiGHS (highspy).

* :class:`MatrixModel` is a MILP as sparse matrices (what a formulation builds,
  directly or by compiling its Pyomo model);
* :func:`new_highs` makes a quiet Highs instance; every option goes through
  :func:`set_options`, the one funnel (the user's ``MilpParams.highs_options``
  included), which refuses an option HiGHS does not know;
* :func:`run` runs HiGHS in a thread of its own and waits for it. The wait is
  where a Ctrl-C (``KeyboardInterrupt``) arrives: it stops HiGHS through its
  interrupt callbacks within a second or so and marks the run's clock
  interrupted, and a deadline that HiGHS overruns is enforced the same way.
  A thread per run also gives each run its own HiGHS task scheduler, so runs
  with different ``threads`` options, or two runs in two threads of one
  process, do not disturb each other (there is no process-wide state here);
* :func:`termination_of` maps every ``HighsModelStatus`` to a
  :class:`~uavmilp.result.Termination`, as linopy's ``Highs`` class does;
* :func:`lp_bound` and :func:`solve_mip` return plain numbers.

highspy is imported on first use, so importing this module (and the CLI)
stays cheap.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..progress import HIGHS_THREAD, Clock, Progress
from ..result import Termination

INT_TOL = 1e-6  # an objective within this of an integer counts as that integer
OVERRUN_S = 1.0  # past the deadline by this much, HiGHS is stopped by its interrupt callback

Option = tuple[str, bool | int | float | str]


def _highspy() -> Any:
    import highspy

    return highspy


@functools.cache
def termination_map() -> dict[Any, Termination]:
    """Every ``HighsModelStatus`` and the :class:`Termination` it means."""
    ms = _highspy().HighsModelStatus
    table = {
        "kNotset": Termination.SOLVER_ERROR,
        "kLoadError": Termination.SOLVER_ERROR,
        "kModelError": Termination.SOLVER_ERROR,
        "kPresolveError": Termination.SOLVER_ERROR,
        "kSolveError": Termination.SOLVER_ERROR,
        "kPostsolveError": Termination.SOLVER_ERROR,
        "kModelEmpty": Termination.SOLVER_ERROR,
        "kMemoryLimit": Termination.MEMORY_LIMIT,
        "kOptimal": Termination.OPTIMAL,
        "kInfeasible": Termination.INFEASIBLE,
        "kUnboundedOrInfeasible": Termination.SOLVER_ERROR,  # a fleet is never unbounded
        "kUnbounded": Termination.SOLVER_ERROR,
        "kObjectiveBound": Termination.CUTOFF,  # proven: nothing better than the objective bound
        "kObjectiveTarget": Termination.SOLVER_ERROR,  # uavmilp never sets a target
        "kTimeLimit": Termination.TIME_LIMIT,
        "kIterationLimit": Termination.ITERATION_LIMIT,
        "kSolutionLimit": Termination.ITERATION_LIMIT,
        "kInterrupt": Termination.INTERRUPTED,
        "kHighsInterrupt": Termination.INTERRUPTED,
        "kUnknown": Termination.SOLVER_ERROR,
    }
    return {getattr(ms, name): term for name, term in table.items() if hasattr(ms, name)}


@functools.cache
def version() -> str:
    """HiGHS's version, as the proof log names the engine."""
    return str(_highspy().Highs().version())


def termination_of(status: Any) -> Termination:
    """The termination a ``HighsModelStatus`` means (solver error if unknown)."""
    return termination_map().get(status, Termination.SOLVER_ERROR)


@dataclass(frozen=True)
class MatrixModel:
    """min cost·x s.t. row_lower <= A x <= row_upper, col_lower <= x <= col_upper,
    x integral where ``integral``.

    ``fleet_cut_row`` is the row ``bound <= F <= cap`` (its sides move as bounds
    are proven and fleets are tried).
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


def set_options(h: Any, options: Iterable[Option]) -> None:
    """Set HiGHS options, refusing one that HiGHS does not take (the one funnel for options).

    Raises
    ------
    InputError
        Naming the option, when HiGHS refuses its name or value.
    """
    ok = _highspy().HighsStatus.kOk
    for name, value in options:
        if h.setOptionValue(str(name), value) != ok:
            raise InputError("highs_options", f"{name}={value!r}", "HiGHS does not take this option or this value")


def new_highs(options: Iterable[Option] = (), verbose: bool = False) -> Any:
    """A quiet Highs instance with ``options`` set.

    ``verbose`` sends HiGHS's own log to stderr (through its logging callback,
    so that stdout stays clean for ``--json``).
    """
    h = _highspy().Highs()
    set_options(h, [("output_flag", bool(verbose)), ("log_to_console", False)])
    if verbose:
        h.cbLogging.subscribe(lambda e: print(e.message, end="", file=sys.stderr, flush=True))
    set_options(h, options)
    return h


def load(model: MatrixModel, options: Iterable[Option] = (), verbose: bool = False) -> Any:
    """A Highs instance holding ``model``."""
    hs = _highspy()
    h = new_highs(options, verbose)
    a = model.a.tocsc()
    h.passModel(
        model.columns,
        model.rows,
        int(a.nnz),
        int(hs.MatrixFormat.kColwise),
        int(hs.ObjSense.kMinimize),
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


def set_start(h: Any, x: np.ndarray) -> None:
    """Hand a complete MIP start to HiGHS."""
    n = len(x)
    h.setSolution(n, np.arange(n, dtype=np.int32), np.ascontiguousarray(x, dtype=float))


def _time_limit(seconds: float) -> list[Option]:
    return [("time_limit", max(1e-3, float(seconds)))] if math.isfinite(seconds) else [("time_limit", math.inf)]


@dataclass
class _Watch:
    """What the callbacks of one run saw: the last incumbent and dual bound (valid
    when HiGHS had to be abandoned), and whether the run is over for the caller."""

    x: np.ndarray | None = None
    objective: float | None = None
    dual_bound: float | None = None
    nodes: int = 0
    abandoned: bool = False


def run(h: Any, clock: Clock, watch: _Watch | None = None) -> bool:
    """``h.run()`` in a thread of its own, stopped by Ctrl-C or an overrun deadline.

    A ``KeyboardInterrupt`` that arrives while waiting marks ``clock``
    interrupted (every later step of the run sees it as expired) and asks
    HiGHS to stop through its interrupt callbacks; a deadline overrun by
    ``OVERRUN_S`` does the same. HiGHS checks them often during its search
    but not everywhere (not in the root LP of a MIP, nor in its sub-MIP
    heuristics): if it has not stopped ``GRACE_S`` later, the run is
    abandoned, returns False, and the HiGHS thread ends on its own at its
    next check (its callbacks do nothing from then on). Further Ctrl-Cs while
    HiGHS stops are absorbed.
    """
    return race([h], clock, [watch or _Watch()])[0]


def run_here(h: Any, clock: Clock) -> bool:
    """``h.run()`` in the calling thread, without interrupt callbacks: for the short LPs of a
    search, where a Python callback at HiGHS's every check would wait for the GIL while another
    worker prices (docs/formulation.md, "Column management and direct LP runs"). HiGHS releases the
    GIL while it runs; its time limit ends the run, and a Ctrl-C takes effect when it returns.

    HiGHS's thread scheduler belongs to the thread: one set up for another thread count by an
    earlier run in this thread refuses the run (an error before any solve, which leaves the model
    status of the instance's previous run in place). Any run that errs goes to a thread of its own
    instead (:func:`run`): a refused one then runs, a failed one fails again."""
    if h.run() == _highspy().HighsStatus.kError:
        return run(h, clock)
    return True


def race(
    hs: list[Any],
    clock: Clock,
    watches: list[_Watch],
    decisive: Callable[[Any], bool] | None = None,
    others: Sequence[Racer] = (),
) -> list[bool]:
    """Run every Highs instance of ``hs`` at once, each in a thread of its own.

    When one ends and ``decisive`` says its answer settles the question (by
    default any ending does), the others are asked to stop: a portfolio on
    the same question, first answer wins. Ctrl-C and an overrun deadline
    stop them all, as in :func:`run`. Returns, per instance, whether its run
    ended (False: abandoned ``GRACE_S`` after it was asked to stop, and
    marked so in its watch; its thread ends at HiGHS's next check, and the
    instance must not be used again). ``others`` are racers of other engines
    (:class:`Racer`, e.g. :class:`uavmilp.milp.scip.ScipRacer`) on the same
    question: they settle it by their own ``settled()``.
    """
    decisive = decisive or (lambda h: True)
    any_done = threading.Event()
    racers = [_Racer(h, any_done) for h in hs]
    for other in others:
        other.start(any_done)
    everyone: list[Any] = [*racers, *others]
    asked = math.inf
    # Wait on an event, not on Thread.join: a KeyboardInterrupt inside join(timeout) can mark a
    # running thread as finished (CPython's bpo-45274 handling), and HiGHS would be read mid-run.
    while not all(r.done.is_set() for r in everyone):
        try:
            any_done.wait(0.1)
        except KeyboardInterrupt:
            clock.interrupt()
        any_done.clear()
        settled = any(r.done.is_set() and decisive(r.h) for r in racers) or any(o.settled() for o in others)
        timed_out = clock.interrupted or (clock.left() <= 0 and clock.overrun() > OVERRUN_S)
        if math.isinf(asked) and (settled or timed_out):
            asked = time.perf_counter()
        if math.isfinite(asked):
            for r in everyone:
                r.ask_stop()  # again on every turn: a request before a run began may be lost
        if time.perf_counter() - asked > GRACE_S:
            break
    ended = []
    for r, w in zip(racers, watches):
        if r.done.is_set():
            r.release()
        else:
            w.abandoned = True  # the callbacks stay subscribed: they keep asking HiGHS to stop
            r.demote()
        ended.append(r.done.is_set())
    return ended


class Racer(Protocol):
    """A run of another engine in a race: started with the race's event, set when it ends."""

    done: threading.Event

    def start(self, any_done: threading.Event) -> None: ...

    def ask_stop(self) -> None: ...

    def settled(self) -> bool: ...

    def result(self) -> MipRun: ...


class _Racer:
    """One HiGHS run in its own thread, with an interrupt flag its callbacks read."""

    def __init__(self, h: Any, any_done: threading.Event) -> None:
        self.h, self.any_done = h, any_done
        self.stop, self.done = threading.Event(), threading.Event()
        self.callbacks = (h.cbSimplexInterrupt, h.cbIpmInterrupt, h.cbMipInterrupt)
        for cb in self.callbacks:
            cb.subscribe(self._check)
        self.thread = threading.Thread(target=self._main, name=HIGHS_THREAD, daemon=True)
        self.thread.start()

    def _check(self, e: Any) -> None:
        if self.stop.is_set():
            e.interrupt()

    def ask_stop(self) -> None:
        self.stop.set()

    def _main(self) -> None:
        try:
            self.h.run()
        finally:
            self.done.set()
            self.any_done.set()

    def release(self) -> None:
        for cb in self.callbacks:
            cb.unsubscribe(self._check)

    def demote(self) -> None:
        """Give an abandoned run's thread the lowest CPU priority, where the system allows one
        thread its own (Linux): until HiGHS ends it at its next check or at its time limit, it takes
        only idle CPU from what runs next in the process (a sweep's next row, a notebook's next
        solve). A root node that does not look at the interrupt callback can run on for tens of
        seconds (docs/choices.md, "Abandoned HiGHS runs")."""
        demote_thread(self.thread)


GRACE_S = 1.5  # after asking HiGHS to stop, how long to wait before abandoning its thread


LOWEST_PRIORITY = 19  # the largest nice value


def demote_thread(thread: threading.Thread) -> bool:
    """Set ``thread``'s nice value to the lowest priority; False where that cannot be done.

    Only on Linux, where a thread's id names that thread alone in ``setpriority`` (elsewhere it
    would name a process)."""
    tid = thread.native_id
    if not sys.platform.startswith("linux") or tid is None or not thread.is_alive():
        return False
    with contextlib.suppress(OSError):  # the thread ended in between
        os.setpriority(os.PRIO_PROCESS, tid, LOWEST_PRIORITY)
        return True
    return False


def lp_bound(
    model: MatrixModel,
    clock: Clock,
    progress: Progress,
    options: Iterable[Option] = (),
    without_cut: bool = True,
) -> float | None:
    """The LP relaxation's optimum (by default without the fleet cut), or None
    if it did not finish within the clock."""
    h = load(model, options)
    if without_cut and model.fleet_cut_row is not None:
        h.changeRowBounds(model.fleet_cut_row, -math.inf, math.inf)
    # The flow LP is highly degenerate: the dual simplex crawls where an interior point method with
    # crossover takes a second (benchmarks/exact_scale.py); crossover makes the optimum a vertex.
    lp_options: list[Option] = [("solve_relaxation", True), ("solver", "ipm"), ("run_crossover", "on")]
    set_options(h, [*lp_options, *_time_limit(clock.left()), *options])

    def beat(e: Any) -> None:
        progress.maybe("the LP is still running", every_s=Progress.heartbeat_s)

    h.cbSimplexInterrupt.subscribe(beat)
    h.cbIpmInterrupt.subscribe(beat)
    if not run(h, clock) or h.getModelStatus() != _highspy().HighsModelStatus.kOptimal:
        return None
    return float(h.getInfo().objective_function_value)


@dataclass(frozen=True)
class MipRun:
    """What a MIP search ended with.

    ``dual_bound`` is HiGHS's proven dual bound (never its objective: at a gap
    tolerance HiGHS says "optimal" with an objective above the bound). In a
    portfolio, the answer is the winner's (``racer``, its index) and the dual
    bound the best any racer proved on the same model; ``nodes`` are the
    winner's.
    """

    termination: Termination
    highs_status: str
    x: np.ndarray | None  # the best solution found, if any
    objective: float | None
    dual_bound: float | None
    nodes: int
    seconds: float
    racer: int = 0
    racers: int = 1
    abandoned: tuple[int, ...] = ()  # racers that did not stop in time: their instances are not to be reused


# A race is settled by an answer, not by a limit: the others are stopped then.
_SETTLED = ("kOptimal", "kInfeasible", "kSolutionLimit", "kObjectiveBound")


def solve_mip(
    h: Any | list[Any],
    clock: Clock,
    gap: float | None,
    progress: Progress,
    objective: str = "fleet",
    options: Iterable[Option] = (),
    others: Sequence[Racer] = (),
) -> MipRun:
    """Run the search in ``h`` within ``clock``, with incumbent / bound progress lines.

    ``h`` may be a list of Highs instances holding the same model (a
    portfolio, differing in seeds or starts): they run at once, the first to
    settle the question wins and the others are stopped (:func:`race`).
    ``others`` race beside them on the same question (another engine); their
    answers count as HiGHS's do, after the HiGHS runs in ``racer`` numbering.
    ``objective`` names what the lines report (the fleet, or the moves of a
    fixed-fleet step, which is at least 0).
    """
    hs_ = _highspy()
    racers = h if isinstance(h, list) else [h]
    extra: list[Option] = [] if gap is None else [("mip_rel_gap", float(gap))]
    for one in racers:
        set_options(one, [*_time_limit(clock.left()), *extra, *options])
    last = [-math.inf]
    floor = 0.0 if objective == "moves" else -math.inf
    watches = [_Watch() for _ in racers]
    columns = int(racers[0].getNumCol())
    lock = threading.Lock()

    def reporter(watch: _Watch) -> Callable[[Any], None]:
        def report(e: Any) -> None:
            if watch.abandoned:
                return
            out = e.data_out
            improving = e.callback_type == hs_.cb.HighsCallbackType.kCallbackMipImprovingSolution
            with lock:
                if math.isfinite(out.mip_dual_bound):
                    watch.dual_bound = float(out.mip_dual_bound)
                watch.nodes = int(out.mip_node_count)
                if improving and len(out.mip_solution) == columns:
                    watch.x, watch.objective = (
                        np.array(out.mip_solution, dtype=float),
                        float(out.objective_function_value),
                    )
                now = time.perf_counter()
                if improving or now - last[0] >= 2.0:
                    last[0] = now
                    progress.say(_line(watches, objective, floor))

        return report

    reports = [reporter(w) for w in watches]
    for one, report in zip(racers, reports):
        one.cbMipImprovingSolution.subscribe(report)
        one.cbMipInterrupt.subscribe(report)
    settled = {getattr(hs_.HighsModelStatus, name) for name in _SETTLED}
    t0 = time.perf_counter()
    ended = race(racers, clock, watches, decisive=lambda one: one.getModelStatus() in settled, others=others)
    seconds = time.perf_counter() - t0
    for one, report, done in zip(racers, reports, ended):
        if done:
            one.cbMipImprovingSolution.unsubscribe(report)
            one.cbMipInterrupt.unsubscribe(report)
    runs = [
        _mip_run(one, seconds) if done else _abandoned(w, clock, seconds)
        for one, w, done in zip(racers, watches, ended)
    ]
    runs += [other.result() for other in others]
    if not clock.interrupted:
        # Nobody pressed Ctrl-C: a run the race stopped (its deadline overrun, or another racer's
        # answer) reached a limit, and must not read as the user's interrupt.
        stopped = Termination.INTERRUPTED
        runs = [
            dataclasses.replace(r, termination=Termination.TIME_LIMIT) if r.termination == stopped else r for r in runs
        ]
    return _winner(runs, settled={termination_of(s) for s in settled} | {Termination.GAP_LIMIT})


def _line(watches: list[_Watch], objective: str, floor: float) -> str:
    """One progress line over a portfolio: the best incumbent and bound of any racer, and all nodes."""
    incs = [w.objective for w in watches if w.objective is not None]
    duals = [w.dual_bound for w in watches if w.dual_bound is not None]
    inc = "none yet" if not incs else f"{min(incs):g}"
    bnd = "-" if not duals else f"{max(floor, max(duals)):.3f}"
    return f"best {objective} {inc}, bound {bnd}, {sum(w.nodes for w in watches)} nodes"


def _abandoned(watch: _Watch, clock: Clock, seconds: float) -> MipRun:
    """A run that did not stop in time: what its callbacks last saw."""
    term = Termination.INTERRUPTED if clock.interrupted else Termination.TIME_LIMIT
    what = "abandoned after an interrupt" if clock.interrupted else "abandoned past the time limit"
    return MipRun(term, what, watch.x, watch.objective, watch.dual_bound, watch.nodes, seconds)


def _winner(runs: list[MipRun], settled: set[Termination]) -> MipRun:
    """The racer whose answer stands: the first that settled the question (else the best
    incumbent), with the best dual bound of all (each is proven on the same model)."""
    answered = [i for i, r in enumerate(runs) if r.termination in settled]
    with_x = [i for i, r in enumerate(runs) if r.objective is not None]
    if answered:
        i = answered[0]
    elif with_x:
        i = min(with_x, key=lambda j: runs[j].objective or 0.0)
    else:
        i = 0
    duals = [r.dual_bound for r in runs if r.dual_bound is not None]
    best = max(duals) if duals else None
    gone = tuple(j for j, r in enumerate(runs) if r.highs_status.startswith("abandoned"))
    return dataclasses.replace(runs[i], dual_bound=best, racer=i, racers=len(runs), abandoned=gone)


def _mip_run(h: Any, seconds: float) -> MipRun:
    hs = _highspy()
    status = h.getModelStatus()
    info = h.getInfo()
    has_x = info.primal_solution_status == hs.SolutionStatus.kSolutionStatusFeasible
    x = np.asarray(h.getSolution().col_value, dtype=float) if has_x else None
    dual = float(info.mip_dual_bound) if math.isfinite(info.mip_dual_bound) else None
    objective = float(info.objective_function_value) if has_x else None
    term = termination_of(status)
    proven = ceil_bound(dual)
    if term == Termination.OPTIMAL and objective is not None and (proven is None or proven < round(objective)):
        term = Termination.GAP_LIMIT  # HiGHS stopped at its gap tolerance: optimal it is not
    return MipRun(term, h.modelStatusToString(status), x, objective, dual, int(info.mip_node_count), seconds)


def ceil_bound(value: float | None) -> int | None:
    """A proven fractional lower bound on an integer fleet, rounded up."""
    if value is None or not math.isfinite(value):
        return None
    return math.ceil(value - INT_TOL)
