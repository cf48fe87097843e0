"""A second look at a proven bound (``uavmilp solve --certify``, docs/bounds.md).

A bound L is a proof that no schedule has at most L - 1 UAVs. :func:`certify`
asks exactly that question again, however the bound was found (combinatorial,
LP, descent, dual bound, relaxed or sortie LP), on a second engine or model:

1. SCIP (pyscipopt, the ``certify`` extra) on the exact state network: the
   aggregated formulation's matrix with the fleet row and every arc flow
   capped at L - 1 (the "at most k" of the descent), the moves as objective;
2. without SCIP, HiGHS on a second model: the paper's x/y/z model with L - 1
   candidate UAVs (horizon mode), or the state network when the bound came
   from the paper model; else no second engine, and the answer says so.

The answer is a :class:`~uavmilp.result.Certificate`: ``agrees`` when the
engine proves the question infeasible, ``disagrees`` when it finds a schedule
with at most L - 1 UAVs that the verifier accepts (the schedule comes with
it), ``undecided`` otherwise (a time limit, a Ctrl-C, a network too large, a
solution that does not verify, no second engine). Solvers are imported on use.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from typing import Any

import numpy as np

from ..instance import SlottedInstance
from ..progress import SCIP_THREAD, Clock, OutOfTime, Progress
from ..result import Certificate, Termination
from ..schedule import MOVE, Schedule
from ..verify import verify
from .formulation import NoCoverArc
from .highs import MatrixModel

NETWORK = "state network"
PAPER = "paper"
INSTALL = "pip install 'uavmilp[certify]'"

# SCIP's final status and what it means for the question "is there a schedule with at most k UAVs?"
_SCIP_STATUS = {
    "infeasible": Termination.INFEASIBLE,
    "timelimit": Termination.TIME_LIMIT,
    "userinterrupt": Termination.INTERRUPTED,
    "memlimit": Termination.MEMORY_LIMIT,
    "nodelimit": Termination.ITERATION_LIMIT,
    "totalnodelimit": Termination.ITERATION_LIMIT,
    "stallnodelimit": Termination.ITERATION_LIMIT,
}


def scip_available() -> bool:
    """True when pyscipopt (SCIP) can be imported."""
    try:
        _pyscipopt()
    except ImportError:
        return False
    return True


def _pyscipopt() -> Any:
    import pyscipopt

    return pyscipopt


def certify(
    instance: SlottedInstance,
    bound: int,
    *,
    time_limit_s: float | None = None,
    memory_limit_gb: float = 4.0,
    threads: int | None = None,
    avoid_model: str | None = None,
    progress: Progress | None = None,
    clock: Clock | None = None,
) -> Certificate:
    """Ask a second engine whether some schedule has at most ``bound - 1`` UAVs.

    Parameters
    ----------
    instance
        The slotted instance the bound is for.
    bound
        The proven lower bound L to check.
    time_limit_s
        Seconds for the check (network build included). None: no limit.
    memory_limit_gb
        Largest estimated network to build, as ``MilpParams.memory_limit_gb``.
    threads
        HiGHS threads for the fallback (SCIP runs one thread).
    avoid_model
        The formulation that found the bound (``"paper"`` makes the HiGHS
        fallback use the state network instead of the paper model).
    progress
        Progress lines, or None for none.
    clock
        A clock of the check's own (its interrupt flag is the check's);
        by default a new one with ``time_limit_s``.

    Returns
    -------
    Certificate
        The verdict; ``schedule`` is a verified schedule with at most
        ``bound - 1`` UAVs when the verdict is ``disagrees``.
    """
    clock = clock or Clock(time_limit_s)
    progress = progress or Progress(None, clock)
    k = bound - 1
    t0 = time.perf_counter()
    if k < 1:  # no UAV covers nothing: every schedule covers subarea 1 in slot 1
        detail = "a schedule needs at least one UAV to cover a subarea"
        return Certificate(k, "none", "", "agrees", Termination.INFEASIBLE, None, 0.0, detail)
    try:
        if scip_available():
            cert = _scip(instance, k, memory_limit_gb, progress, clock)
        elif avoid_model != PAPER and instance.mode == "horizon":
            cert = _highs_paper(instance, k, threads, progress, clock)
        elif avoid_model == PAPER:
            cert = _highs_network(instance, k, memory_limit_gb, threads, progress, clock)
        else:
            why = (
                f"no second engine is installed (SCIP: {INSTALL}), and HiGHS has no second model of a "
                f"{instance.mode}-mode instance"
            )
            cert = Certificate(k, "none", "", "undecided", Termination.UNSUPPORTED, None, 0.0, why)
    except KeyboardInterrupt:  # in a Python phase (the engines' own runs catch theirs)
        clock.interrupt()
        cert = Certificate(k, "none", "", "undecided", Termination.INTERRUPTED, None, 0.0, "interrupted")
    except OutOfTime as exc:
        term = Termination.INTERRUPTED if clock.interrupted else Termination.TIME_LIMIT
        cert = Certificate(k, "none", "", "undecided", term, None, 0.0, f"{exc} while building the model")
    except NoCoverArc as exc:  # the exact network has no way to cover (j, t): no schedule at all
        why = f"{exc}: no schedule exists"
        cert = Certificate(k, "none", NETWORK, "agrees", Termination.INFEASIBLE, None, 0.0, why)
    except Exception as exc:  # the check's failure is its answer; the result stands
        why = f"the check failed ({type(exc).__name__}: {exc})"
        cert = Certificate(k, "none", "", "undecided", Termination.SOLVER_ERROR, None, 0.0, why)
    return dataclasses.replace(cert, seconds=round(time.perf_counter() - t0, 4))


def _network(instance: SlottedInstance, k: int, memory_limit_gb: float, progress: Progress, clock: Clock) -> Any:
    """The exact state network, or the reason it does not fit (a string)."""
    from .aggregated import BYTES_PER_ARC
    from .network import NetworkTooLarge, build_network

    max_arcs = int(memory_limit_gb * 1e9 // BYTES_PER_ARC)

    def tick(text: str) -> None:
        progress.maybe(text, every_s=Progress.heartbeat_s)
        clock.check()

    try:
        with progress.phase("certify", "building the exact state network"):
            return build_network(instance, max_arcs=max_arcs, tick=tick)
    except NetworkTooLarge as exc:
        return (
            f"the exact state network needs about {max(exc.estimated_arcs, max_arcs + 1):,} arcs, more than "
            f"the memory limit of {memory_limit_gb:.3g} GB allows (--memory-limit)"
        )


def at_most(net: Any, k: int) -> MatrixModel:
    """The state network's matrix asking for a schedule with at most ``k`` UAVs:
    the fleet row at most k and every column (arc flows, F) capped at k.

    The objective is the number of moves, as in the descent: any schedule answers,
    but the flat objective leaves the flow LP so degenerate that SCIP took about 24 s
    instead of 6 s to prove line-5-T48 (``generate("line", n=5, horizon=48)``) at 8 UAVs
    infeasible (one run each, the root LP in both)."""
    from .aggregated import matrix_from_network

    m = matrix_from_network(net, 0, k)
    assert m.fleet_cut_row is not None
    upper = m.row_upper.copy()
    upper[m.fleet_cut_row] = float(k)
    moves = np.append((net.arc_kind == MOVE).astype(float), 0.0)
    return dataclasses.replace(m, cost=moves, row_upper=upper)


def _judge(
    instance: SlottedInstance, k: int, engine: str, model: str, schedule: Schedule, nodes: int | None
) -> Certificate:
    """A solution with at most k UAVs: 'disagrees' only when the verifier accepts it."""
    report = verify(instance, schedule)
    name = {"scip": "SCIP", "highs": "HiGHS"}.get(engine, engine)
    if report.ok and schedule.fleet <= k:
        detail = f"{name} found a schedule with {schedule.fleet} UAVs that the verifier accepts: the bound is wrong"
        return Certificate(k, engine, model, "disagrees", Termination.OPTIMAL, nodes, 0.0, detail, schedule)
    rules = ", ".join(sorted(report.by_rule())) or f"its fleet is {schedule.fleet}"
    detail = f"{name} found a solution of the {model} model that does not verify ({rules}): it decides nothing"
    return Certificate(k, engine, model, "undecided", Termination.SOLVER_ERROR, nodes, 0.0, detail)


def _scip(instance: SlottedInstance, k: int, memory_limit_gb: float, progress: Progress, clock: Clock) -> Certificate:
    """SCIP on the exact state network, capped at k UAVs."""
    from .network import decompose

    net = _network(instance, k, memory_limit_gb, progress, clock)
    if isinstance(net, str):
        return Certificate(k, "scip", NETWORK, "undecided", Termination.TOO_LARGE, None, 0.0, net)
    scip, xs = _scip_model(at_most(net, k), memory_limit_gb, clock)
    with progress.phase("certify", f"SCIP: is there a schedule with at most {k} UAVs?"):
        status, finished = _run_scip(scip, clock)
    if not finished:  # SCIP did not stop when asked: its state is not to be read
        why = "SCIP did not stop within a few seconds of being asked; left to end on its own"
        return Certificate(k, "scip", NETWORK, "undecided", Termination.INTERRUPTED, None, 0.0, why)
    nodes = int(scip.getNNodes())
    if scip.getNSols() > 0:
        sol = scip.getBestSol()
        x = np.array([scip.getSolVal(sol, v) for v in xs[: net.arcs]])
        return _judge(instance, k, "scip", NETWORK, decompose(net, x), nodes)
    term = _SCIP_STATUS.get(status, Termination.SOLVER_ERROR)
    if term == Termination.INFEASIBLE:
        detail = f"SCIP proves that no schedule has at most {k} UAVs on the exact state network"
        return Certificate(k, "scip", NETWORK, "agrees", term, nodes, 0.0, detail)
    return Certificate(k, "scip", NETWORK, "undecided", term, nodes, 0.0, _open(k, f"SCIP ({status})", term))


def _scip_model(m: MatrixModel, memory_limit_gb: float, clock: Clock) -> tuple[Any, list[Any]]:
    """The matrix as a SCIP model: one variable per column, one linear row per row."""
    scip_mod = _pyscipopt()
    scip = scip_mod.Model()
    scip.hideOutput()
    # Ctrl-C is the waiting thread's to catch (it asks SCIP to stop): SCIP must not take SIGINT.
    scip.setParam("misc/catchctrlc", False)
    scip.setParam("limits/memory", memory_limit_gb * 1024)
    xs = [
        scip.addVar(
            name=f"x{j}",
            vtype="I" if m.integral[j] else "C",
            lb=float(m.col_lower[j]),
            ub=None if math.isinf(m.col_upper[j]) else float(m.col_upper[j]),
        )
        for j in range(m.columns)
    ]
    a = m.a.tocsr()
    for r in range(m.rows):
        lo, hi = float(m.row_lower[r]), float(m.row_upper[r])
        cols, vals = a.indices[a.indptr[r] : a.indptr[r + 1]], a.data[a.indptr[r] : a.indptr[r + 1]]
        expr = scip_mod.quicksum(float(v) * xs[int(c)] for c, v in zip(cols, vals))
        if lo == hi:
            scip.addCons(expr == lo, name=f"r{r}")
        elif math.isinf(hi):
            scip.addCons(expr >= lo, name=f"r{r}")
        else:
            cons = scip.addCons(expr <= hi, name=f"r{r}")
            if not math.isinf(lo):
                scip.chgLhs(cons, lo)
        if r % 1000 == 0:
            clock.check()
    scip.setObjective(scip_mod.quicksum(float(m.cost[j]) * xs[j] for j in np.nonzero(m.cost)[0]), "minimize")
    scip.setParam("limits/solutions", 1)  # any schedule answers the question
    return scip, xs


GRACE_S = 5.0  # after asking SCIP to stop, how long to wait before giving up on it


def _run_scip(scip: Any, clock: Clock) -> tuple[str, bool]:
    """``optimizeNogil`` in a thread of its own; a Ctrl-C or an overrun deadline asks SCIP to stop.

    SCIP checks its interrupt flag often; if it has not stopped ``GRACE_S``
    after being asked, it is left to end on its own (a daemon thread, as
    uavmilp.milp.highs.run does with HiGHS): (status, finished)."""
    left = clock.left()
    if math.isfinite(left):
        scip.setParam("limits/time", max(1e-3, left))
    done = threading.Event()
    failure: list[BaseException] = []

    def work() -> None:
        try:
            scip.optimizeNogil()
        except BaseException as exc:  # re-raised in the waiting thread
            failure.append(exc)
        finally:
            done.set()

    threading.Thread(target=work, name=SCIP_THREAD, daemon=True).start()
    asked = math.inf
    while not done.is_set():
        try:
            done.wait(0.1)
        except KeyboardInterrupt:
            clock.interrupt()
        if math.isinf(asked) and (clock.interrupted or (clock.left() <= 0 and clock.overrun() > 1.0)):
            scip.interruptSolve()
            asked = time.perf_counter()
        if time.perf_counter() - asked > GRACE_S:
            return "userinterrupt", False
    if failure:
        raise failure[0]
    return str(scip.getStatus()), True


def _highs_network(
    instance: SlottedInstance, k: int, memory_limit_gb: float, threads: int | None, progress: Progress, clock: Clock
) -> Certificate:
    """HiGHS on the exact state network (the second model when the paper model found the bound)."""
    from .highs import load, solve_mip
    from .network import decompose

    net = _network(instance, k, memory_limit_gb, progress, clock)
    if isinstance(net, str):
        return Certificate(k, "highs", NETWORK, "undecided", Termination.TOO_LARGE, None, 0.0, net)
    h = load(at_most(net, k), _threads(threads))
    with progress.phase("certify", f"HiGHS on the state network: is there a schedule with at most {k} UAVs?"):
        mip = solve_mip(h, clock, None, progress, "moves", options=[("mip_max_improving_sols", 1)])
    if mip.x is not None:
        return _judge(instance, k, "highs", NETWORK, decompose(net, mip.x[: net.arcs]), mip.nodes)
    return _highs_verdict(k, NETWORK, mip.termination, mip.nodes)


def _highs_paper(
    instance: SlottedInstance, k: int, threads: int | None, progress: Progress, clock: Clock
) -> Certificate:
    """HiGHS on the paper's x/y/z model with k candidate UAVs: a second model, the same engine."""
    from .compile import compile_model
    from .highs import load, solve_mip
    from .paper import SECONDS_PER_COLUMN, build_paper_model, decode, estimated_columns

    need_s = estimated_columns(instance, k) * SECONDS_PER_COLUMN
    if need_s > clock.left():
        why = f"the paper model ({k} candidate UAVs) would take about {need_s:.0f} s to build, more than the time left"
        return Certificate(k, "highs", PAPER, "undecided", Termination.TIME_LIMIT, None, 0.0, _no_scip(why))
    with progress.phase("certify", f"building the paper model with {k} candidate UAVs"):
        matrix, keys, _ = compile_model(build_paper_model(instance, k))
    clock.check()
    h = load(matrix, _threads(threads))
    with progress.phase("certify", f"HiGHS on the paper model: is there a schedule with at most {k} UAVs?"):
        mip = solve_mip(h, clock, None, progress, options=[("mip_max_improving_sols", 1)])
    if mip.x is not None:
        schedule = decode(instance, dict(zip(keys, mip.x.tolist())), k)
        return _judge(instance, k, "highs", PAPER, schedule, mip.nodes)
    return _highs_verdict(k, PAPER, mip.termination, mip.nodes)


def _highs_verdict(k: int, model: str, term: Termination, nodes: int) -> Certificate:
    if term == Termination.INFEASIBLE:
        detail = _no_scip(f"HiGHS proves that no schedule has at most {k} UAVs on the {model} model")
        return Certificate(k, "highs", model, "agrees", term, nodes, 0.0, detail)
    return Certificate(k, "highs", model, "undecided", term, nodes, 0.0, _no_scip(_open(k, "HiGHS", term)))


def _open(k: int, engine: str, term: Termination) -> str:
    why = {
        Termination.TIME_LIMIT: "reached the check's time limit",
        Termination.INTERRUPTED: "was interrupted (Ctrl-C or SIGTERM)",
    }.get(term, f"stopped ({term})")
    return f"{engine} {why} before deciding whether some schedule has at most {k} UAVs"


def _no_scip(text: str) -> str:
    return f"{text} (a second model, the same engine: SCIP is not installed, {INSTALL})"


def _threads(threads: int | None) -> list[tuple[str, bool | int | float | str]]:
    return [] if threads is None else [("threads", threads)]


__all__ = ["NETWORK", "PAPER", "at_most", "certify", "scip_available"]
