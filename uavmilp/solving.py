"""The solve layer: one way in for every method, and the one place a Result is built.

:func:`solve` runs a heuristic from :data:`~uavmilp.heuristics.HEURISTICS`
or the exact MILP (``"milp"``) on a slotted or physical instance. This module
is the only one that knows both sides: it holds the warm-start policy (which
heuristics feed the MILP), proves infeasibility and lower bounds the same way
for every method, verifies every schedule, and turns what a method found into
a :class:`~uavmilp.result.Result` by one status rule (see uavmilp.result).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import IO

import numpy as np

from .bounds import combinatorial_bound, continuous_bound
from .discretize import as_slotted
from .energy import tolerance
from .errors import InputError
from .heuristics import HEURISTICS, Heuristic, HeuristicFailed
from .heuristics.base import AnyInstance
from .instance import SlottedInstance
from .milp.params import MilpParams
from .milp.solve import WarmStart, run_milp
from .physical import PhysicalInstance
from .progress import Clock, Progress
from .result import BoundSource, Result, Stats, Status, Termination
from .schedule import Schedule
from .verify import Report, verify

EXACT = "milp"


def methods() -> tuple[str, ...]:
    """Every method name: the registered heuristics, then ``"milp"``."""
    return (*HEURISTICS, EXACT)


METHODS: tuple[str, ...] = methods()
_NO_SCHEDULE = {
    Termination.TIME_LIMIT,
    Termination.ITERATION_LIMIT,
    Termination.INTERRUPTED,
    Termination.MEMORY_LIMIT,
    Termination.TOO_LARGE,
    Termination.UNSUPPORTED,
    Termination.CUTOFF,
}


@dataclass(frozen=True)
class _Answer:
    """What a method found, before the verifier and the status rule."""

    method: str
    schedule: Schedule | None
    termination: Termination
    bound: int | None = None
    bound_source: BoundSource | None = None
    infeasible: str | None = None
    message: str = ""
    stats: Stats | None = None


def solve(
    instance: AnyInstance,
    method: str,
    params: MilpParams | None = None,
    warm_start: Schedule | None = None,
    *,
    progress: IO[str] | None = None,
    clock: Clock | None = None,
) -> Result:
    """Run ``method`` on ``instance`` and verify its schedule.

    Parameters
    ----------
    instance
        A slotted or a physical instance (physical ones are discretized; SM and
        CLE find their cycles in continuous time on them).
    method
        ``"sm"``, ``"cle"``, ``"spares"``, ``"cycles-opt"`` or ``"milp"``
        (:data:`METHODS`).
    params
        MILP parameters; only for ``"milp"``.
    warm_start
        A schedule to start the MILP from (it must verify); only for ``"milp"``.
    progress
        A stream for progress lines (``sys.stderr``), or None for none.
    clock
        The run's clock, when the run started before this call (the CLI
        starts it before reading the instance).

    Returns
    -------
    Result
        ``uavs`` is the fleet of a verified schedule, or None.

    Raises
    ------
    InputError
        For an unknown method, parameters given to a heuristic, or a warm
        start that does not verify.
    """
    if method == EXACT:
        return solve_milp(instance, params, warm_start, progress=progress, clock=clock)
    heuristic = HEURISTICS.get(method)
    if heuristic is None:
        raise InputError("method", method, f"must be one of {', '.join(methods())}")
    if params is not None or warm_start is not None:
        raise InputError("params", params, f"MILP parameters and warm starts apply to method {EXACT!r} only")
    clock = clock or Clock()
    slot = as_slotted(instance)
    return _make_result(instance, slot, _heuristic_answer(heuristic, instance, slot), clock)


def solve_milp(
    instance: AnyInstance,
    params: MilpParams | None = None,
    warm_start: Schedule | None = None,
    *,
    progress: IO[str] | None = None,
    clock: Clock | None = None,
) -> Result:
    """Solve ``instance`` exactly (see :func:`solve`); never raises for solver trouble."""
    params = params or MilpParams()
    clock = clock or Clock(params.time_limit_s)
    clock.limit_s = params.time_limit_s
    slot = as_slotted(instance)
    reporter = Progress(progress, clock)
    infeasible = _proven_infeasible(slot)
    if infeasible is not None:
        return _make_result(instance, slot, _Answer(EXACT, None, Termination.INFEASIBLE, infeasible=infeasible), clock)
    warm = _user_warm_start(slot, warm_start) if warm_start is not None else None
    if warm is None and params.warm_start:
        with reporter.phase("warm start", "best verified heuristic schedule"):
            warm = _best_heuristic(instance, slot, clock)
    bound = combinatorial_bound(slot) or slot.subareas
    if warm is not None and warm.schedule.fleet <= bound and not params.force and params.export is None:
        msg = f"the {warm.method} schedule meets the combinatorial bound: optimal without a MILP solve"
        answer = _Answer(EXACT, warm.schedule, Termination.BOUND_MET, bound, BoundSource.COMBINATORIAL, message=msg)
        return _make_result(instance, slot, answer, clock)
    try:
        out = run_milp(slot, params, warm, bound, slot.max_uavs, clock, reporter)
    except InputError:
        raise
    except Exception as exc:  # a solver failure is a status; the verified warm start stands
        why = f"the solver failed ({type(exc).__name__}: {exc})"
        term = Termination.SOLVER_ERROR
        answer = _Answer(
            EXACT, None if warm is None else warm.schedule, term, bound, BoundSource.COMBINATORIAL, message=why
        )
        return _make_result(instance, slot, answer, clock)
    answer = _Answer(
        EXACT, out.schedule, out.termination, out.bound, out.bound_source, out.infeasible, out.message, out.stats
    )
    return _make_result(instance, slot, answer, clock)


def _heuristic_answer(heuristic: Heuristic, instance: AnyInstance, slot: SlottedInstance) -> _Answer:
    infeasible = _proven_infeasible(slot)
    if infeasible is not None:
        return _Answer(heuristic.name, None, Termination.INFEASIBLE, infeasible=infeasible)
    try:
        run = heuristic.run(instance)
    except HeuristicFailed as exc:
        return _Answer(heuristic.name, None, Termination.UNSUPPORTED, message=f"{heuristic.name}: {exc}")
    return _Answer(heuristic.name, run.schedule, Termination.COMPLETED, stats=run.stats)


def warm_start_candidates(slot: SlottedInstance) -> list[Heuristic]:
    """The heuristics whose schedules may start the MILP on this instance."""
    n = slot.subareas
    return [h for h in HEURISTICS.values() if h.warm_start_max_subareas is None or n <= h.warm_start_max_subareas]


def _best_heuristic(instance: AnyInstance, slot: SlottedInstance, clock: Clock) -> WarmStart | None:
    """The smallest verified heuristic schedule within ``max_uavs``, or None."""
    best: WarmStart | None = None
    for h in warm_start_candidates(slot):
        if best is not None and clock.expired():
            break
        try:
            schedule = h.run(instance).schedule
        except Exception:  # HeuristicFailed, or a heuristic's bug: the MILP does without it
            continue
        if not verify(slot, schedule).ok:
            continue  # a heuristic bug; the heuristic's own result reports it
        if slot.max_uavs is not None and schedule.fleet > slot.max_uavs:
            continue
        if best is None or schedule.fleet < best.schedule.fleet:
            best = WarmStart(h.name, schedule)
    return best


def _user_warm_start(slot: SlottedInstance, schedule: Schedule) -> WarmStart:
    report = verify(slot, schedule)
    if not report.ok:
        raise InputError("warm_start", schedule.instance, f"the verifier rejects it: {report.violations[0]}")
    return WarmStart("user", schedule)


def _proven_infeasible(slot: SlottedInstance) -> str | None:
    """A proof that no schedule exists (within ``max_uavs``), or None.

    Every UAV that covers subarea j arrives by some move into j and leaves by
    some move out of j (home eventually, to recharge), so if the cheapest move
    in, one cover slot and the cheapest move out exceed E + ε, nobody can cover j.
    """
    e, mv, n = slot.battery, slot.move, slot.subareas
    off = mv + np.diag(np.full(n + 1, np.inf))
    need = off[:, 1:].min(axis=0) + slot.cover[1:] + off[1:, :].min(axis=1)
    bad = np.nonzero(need > e + tolerance(e))[0]
    if bad.size:
        j = int(bad[0]) + 1
        return (
            f"subarea {j} cannot be covered: the cheapest move in, one cover slot and the cheapest move out "
            f"need {need[j - 1]:.6g}, more than the battery {e:.6g}"
        )
    bound = combinatorial_bound(slot)
    if bound is None:
        return "no sortie can cover a single slot: every UAV's battery is too small"
    if slot.max_uavs is not None and bound > slot.max_uavs:
        return f"the proven lower bound {bound} exceeds max_uavs = {slot.max_uavs}"
    return None


def _make_result(instance: AnyInstance, slot: SlottedInstance, answer: _Answer, clock: Clock) -> Result:
    """The one place a Result is built: verify, combine bounds, apply the status rule."""
    continuous = continuous_bound(instance) if isinstance(instance, PhysicalInstance) else None
    bound, source = _best_bound(slot, answer)
    if answer.infeasible is not None:
        bound, source = None, None
    status, uavs, schedule, report, message = _judge(slot, answer, bound)
    return Result(
        instance=slot.name,
        method=answer.method,
        status=status,
        termination=answer.termination,
        uavs=uavs,
        subareas=slot.subareas,
        bound=bound,
        bound_source=source,
        time_s=clock.elapsed(),
        verified=uavs is not None,
        schedule=schedule,
        report=report,
        message=message,
        stats=answer.stats,
        continuous_bound=continuous,
    )


def _judge(
    slot: SlottedInstance, answer: _Answer, bound: int | None
) -> tuple[Status, int | None, Schedule | None, Report | None, str]:
    """The status rule: (status, verified fleet, schedule, report, message)."""
    message = answer.message
    if answer.infeasible is not None:
        return Status.INFEASIBLE, None, None, None, message or answer.infeasible
    schedule = answer.schedule
    if schedule is None:
        return (Status.NO_SOLUTION if answer.termination in _NO_SCHEDULE else Status.ERROR), None, None, None, message
    try:
        report = verify(slot, schedule)
    except InputError as exc:  # a method made a schedule of the wrong shape: a bug, not bad input
        return Status.ERROR, None, None, None, f"BUG: the {answer.method} schedule is malformed ({exc})"
    if not report.ok:
        rules = ", ".join(sorted(report.by_rule()))
        return Status.ERROR, None, schedule, report, f"BUG: the verifier rejects the {answer.method} schedule ({rules})"
    if slot.max_uavs is not None and report.fleet > slot.max_uavs:
        why = f"the {answer.method} schedule needs {report.fleet} UAVs, more than max_uavs = {slot.max_uavs}"
        return Status.NO_SOLUTION, None, None, report, why
    status = Status.OPTIMAL if bound is not None and bound >= report.fleet else Status.FEASIBLE
    return status, report.fleet, schedule, report, message


def _best_bound(slot: SlottedInstance, answer: _Answer) -> tuple[int | None, BoundSource | None]:
    """The largest proven lower bound: the method's own or the combinatorial one."""
    cheap = combinatorial_bound(slot)
    if answer.bound is not None and (cheap is None or answer.bound > cheap):
        return answer.bound, answer.bound_source
    return cheap, None if cheap is None else BoundSource.COMBINATORIAL


__all__ = ["EXACT", "METHODS", "methods", "solve", "solve_milp", "warm_start_candidates"]
