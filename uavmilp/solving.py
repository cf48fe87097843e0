"""The solve layer: one way in for every method, and the one place a Result is built.

:func:`solve` runs a heuristic from :data:`~uavmilp.heuristics.HEURISTICS`
or the exact MILP (``"milp"``) on a slotted or physical instance. This module
is the only one that knows both sides: it holds the warm-start policy (which
heuristics feed the MILP), proves infeasibility and lower bounds the same way
for every method, verifies every schedule, and turns what a method found into
a :class:`~uavmilp.result.Result` by one status rule (see uavmilp.result).

A physical instance is discretised once here and the slotted instance passed
on. A Ctrl-C (``KeyboardInterrupt``) during a solve ends it with status
``interrupted``, the best verified schedule and the best proven bound, raised
as :class:`Interrupted` with that result attached (docs/choices.md).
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
from .limits import estimate_size
from .milp.params import MilpParams
from .milp.solve import MilpOutcome, WarmStart, run_milp
from .physical import PhysicalInstance
from .progress import Clock, Progress
from .result import BoundSource, Certificate, MilpStats, Result, Stats, Status, Termination
from .schedule import Schedule
from .verify import Report, verify

EXACT = "milp"
WARM_START_SHARE = 0.25  # a warm-start heuristic runs only if its estimated time fits this share of the time left


def methods() -> tuple[str, ...]:
    """Every method name: the registered heuristics, then ``"milp"``."""
    return (*HEURISTICS, EXACT)


_NO_SCHEDULE = {
    Termination.TIME_LIMIT,
    Termination.ITERATION_LIMIT,
    Termination.GAP_LIMIT,
    Termination.INTERRUPTED,
    Termination.MEMORY_LIMIT,
    Termination.TOO_LARGE,
    Termination.UNSUPPORTED,
    Termination.CUTOFF,
}


class Interrupted(KeyboardInterrupt):
    """A solve stopped by Ctrl-C (or SIGTERM on the command line).

    ``result`` is what the run had when it stopped: status ``interrupted``,
    the best verified schedule (if any) and the best proven bound.
    """

    def __init__(self, result: Result) -> None:
        super().__init__(result)
        self.result = result

    def __str__(self) -> str:
        return f"the solve was interrupted: {self.result.uavs} UAVs (verified), bound {self.result.bound}"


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
        A slotted or a physical instance (physical ones are discretized once;
        SM and CLE find their cycles in continuous time on them).
    method
        ``"sm"``, ``"cle"``, ``"spares"``, ``"cycles-opt"`` or ``"milp"``
        (:func:`methods`).
    params
        MILP parameters; only for ``"milp"``.
    warm_start
        A schedule to start the MILP from (it must verify); only for ``"milp"``.
    progress
        A stream for progress lines (``sys.stderr``), or None for none.
    clock
        A clock of the caller's (a shared deadline, or an interrupt flag to
        share); the run derives its own from it and never changes it.

    Returns
    -------
    Result
        ``uavs`` is the fleet of a verified schedule, or None.

    Raises
    ------
    InputError
        For an unknown method, parameters given to a heuristic, or a warm
        start that does not verify.
    Interrupted
        On Ctrl-C, with the result so far attached (``.result``).
    """
    if method == EXACT:
        return solve_milp(instance, params, warm_start, progress=progress, clock=clock)
    heuristic = HEURISTICS.get(method)
    if heuristic is None:
        raise InputError("method", method, f"must be one of {', '.join(methods())}")
    if params is not None or warm_start is not None:
        raise InputError("params", params, f"MILP parameters and warm starts apply to method {EXACT!r} only")
    own = Clock() if clock is None else clock.limited(None)
    slot = as_slotted(instance)
    try:
        answer = _heuristic_answer(heuristic, instance, slot)
    except KeyboardInterrupt:
        own.interrupt()
        answer = _Answer(heuristic.name, None, Termination.INTERRUPTED, message="interrupted")
    return _finish(instance, slot, answer, own)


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
    own = Clock(params.time_limit_s) if clock is None else clock.limited(params.time_limit_s)
    slot = as_slotted(instance)
    reporter = Progress(progress, own)
    infeasible = _proven_infeasible(slot)
    if infeasible is not None:
        return _finish(instance, slot, _Answer(EXACT, None, Termination.INFEASIBLE, infeasible=infeasible), own)
    warm = _user_warm_start(slot, warm_start) if warm_start is not None else None
    bound = combinatorial_bound(slot) or slot.subareas
    try:
        if warm is None and params.warm_start:
            with reporter.phase("warm start", "the best verified heuristic schedule"):
                warm = _best_heuristic(instance, slot, own)
        if warm is not None and warm.schedule.fleet <= bound and not params.force and params.export is None:
            msg = f"the {warm.method} schedule meets the combinatorial bound: optimal without a MILP solve"
            answer = _Answer(EXACT, warm.schedule, Termination.BOUND_MET, bound, BoundSource.COMBINATORIAL, message=msg)
            return _finish(instance, slot, answer, own, params, reporter)
        out = run_milp(slot, params, warm, bound, slot.max_uavs, own, reporter)
    except InputError:
        raise
    except KeyboardInterrupt:  # between the steps (each step catches its own)
        own.interrupt()
        out = _warm_outcome(warm, bound, Termination.INTERRUPTED, "interrupted")
    except Exception as exc:  # a solver failure is a status; the verified warm start stands
        why = f"the solver failed ({type(exc).__name__}: {exc})"
        out = _warm_outcome(warm, bound, Termination.SOLVER_ERROR, why)
    return _finish(instance, slot, _milp_answer(out, warm), own, params, reporter)


def _warm_outcome(warm: WarmStart | None, bound: int, term: Termination, why: str) -> MilpOutcome:
    schedule = None if warm is None else warm.schedule
    return MilpOutcome(schedule, False, bound, BoundSource.COMBINATORIAL, term, None, why, None)


def _milp_answer(out: MilpOutcome, warm: WarmStart | None) -> _Answer:
    message = out.message
    if not out.from_model and out.schedule is not None and warm is not None and out.schedule is warm.schedule:
        message = f"{message}; the verified {warm.method} schedule stands" if message else message
    term, bound, source = out.termination, out.bound, out.bound_source
    return _Answer(EXACT, out.schedule, term, bound, source, out.infeasible, message, out.stats)


def _finish(
    instance: AnyInstance,
    slot: SlottedInstance,
    answer: _Answer,
    clock: Clock,
    params: MilpParams | None = None,
    reporter: Progress | None = None,
) -> Result:
    """The Result, with a certificate when ``params.certify``; on an interrupted run,
    raised as :class:`Interrupted`."""
    if clock.interrupted and answer.termination != Termination.INTERRUPTED:
        answer = _Answer(**{**answer.__dict__, "termination": Termination.INTERRUPTED})
    certificate = None
    if params is not None and params.certify and answer.termination != Termination.INTERRUPTED:
        certificate = _certify(slot, answer, params, reporter)
    result = _make_result(instance, slot, answer, clock, certificate)
    if result.status == Status.INTERRUPTED:
        raise Interrupted(result)
    return result


def _heuristic_answer(heuristic: Heuristic, instance: AnyInstance, slot: SlottedInstance) -> _Answer:
    infeasible = _proven_infeasible(slot)
    if infeasible is not None:
        return _Answer(heuristic.name, None, Termination.INFEASIBLE, infeasible=infeasible)
    try:
        run = heuristic.run(instance, slot)
    except HeuristicFailed as exc:
        return _Answer(heuristic.name, None, Termination.UNSUPPORTED, message=f"{heuristic.name}: {exc}")
    return _Answer(heuristic.name, run.schedule, Termination.COMPLETED, stats=run.stats)


def warm_start_candidates(slot: SlottedInstance) -> list[Heuristic]:
    """The heuristics whose schedules may start the MILP on this instance."""
    n = slot.subareas
    return [h for h in HEURISTICS.values() if h.warm_start_max_subareas is None or n <= h.warm_start_max_subareas]


def _best_heuristic(instance: AnyInstance, slot: SlottedInstance, clock: Clock) -> WarmStart | None:
    """The smallest verified heuristic schedule within ``max_uavs``, or None.

    A heuristic runs only while its estimated run time (uavmilp.limits) fits
    a share of the time left, so the warm start never eats a short time limit.
    """
    best: WarmStart | None = None
    need_s = estimate_size(slot).seconds
    for h in warm_start_candidates(slot):
        if clock.expired() or need_s > WARM_START_SHARE * clock.left():
            break
        try:
            schedule = h.run(instance, slot).schedule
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


def _certify(
    slot: SlottedInstance, answer: _Answer, params: MilpParams, reporter: Progress | None
) -> Certificate | None:
    """A second engine's answer on the result's bound (uavmilp.milp.certify), or None without a bound.

    The check has a clock of its own: its own time limit, and a Ctrl-C during it
    ends the check only (the certificate says so), never the result."""
    from .milp.certify import certify

    bound, _ = _best_bound(slot, answer)
    if bound is None or answer.infeasible is not None:
        return None
    limit = params.certify_time_limit_s if params.certify_time_limit_s is not None else params.time_limit_s
    formulation = answer.stats.formulation if isinstance(answer.stats, MilpStats) else None
    clock = Clock(limit)
    progress = Progress(None if reporter is None else reporter.stream, clock)
    return certify(
        slot,
        bound,
        memory_limit_gb=params.memory_limit_gb,
        threads=params.threads,
        avoid_model=formulation,
        progress=progress,
        clock=clock,
    )


def _make_result(
    instance: AnyInstance, slot: SlottedInstance, answer: _Answer, clock: Clock, certificate: Certificate | None = None
) -> Result:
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
        time_s=clock.elapsed() - (0.0 if certificate is None else certificate.seconds),  # the solve alone
        verified=uavs is not None,
        schedule=schedule,
        report=report,
        message=message,
        stats=answer.stats,
        continuous_bound=continuous,
        certificate=certificate,
    )


def _judge(
    slot: SlottedInstance, answer: _Answer, bound: int | None
) -> tuple[Status, int | None, Schedule | None, Report | None, str]:
    """The status rule: (status, verified fleet, schedule, report, message)."""
    message = answer.message
    interrupted = answer.termination == Termination.INTERRUPTED
    if answer.infeasible is not None:
        return Status.INFEASIBLE, None, None, None, message or answer.infeasible
    schedule = answer.schedule
    if schedule is None:
        status = Status.NO_SOLUTION if answer.termination in _NO_SCHEDULE else Status.ERROR
        return (Status.INTERRUPTED if interrupted else status), None, None, None, message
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
    return (Status.INTERRUPTED if interrupted else status), report.fleet, schedule, report, message


def _best_bound(slot: SlottedInstance, answer: _Answer) -> tuple[int | None, BoundSource | None]:
    """The largest proven lower bound: the method's own or the combinatorial one."""
    cheap = combinatorial_bound(slot)
    if answer.bound is not None and (cheap is None or answer.bound > cheap):
        return answer.bound, answer.bound_source
    return cheap, None if cheap is None else BoundSource.COMBINATORIAL


__all__ = ["EXACT", "Interrupted", "methods", "solve", "solve_milp", "warm_start_candidates"]
