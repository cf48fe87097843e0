"""The solve layer: Pyomo model -> HiGHS, warm start, status, back to a schedule.

Route: Pyomo's ``LinearStandardFormCompiler`` turns the ConcreteModel into
sparse matrices, which go to highspy with ``passModel``; the warm start goes in
with ``setSolution``. This route was measured against ``appsi_highs`` in
``benchmarks/handoff.py``. No Pyomo object leaves this module: results carry
plain numbers and a verified :class:`~uavmilp.schedule.Schedule`.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass
from typing import IO, Any

import highspy
import numpy as np
from pyomo.repn.plugins.standard_form import LinearStandardFormCompiler

try:  # Pyomo >= 6.11 names the row format; 6.10 has the mixed_form flag
    from pyomo.repn.plugins.standard_form import StandardFormFormat

    _MIXED: dict[str, Any] = {"format": StandardFormFormat.MIXED_STANDARD_FORM}
except ImportError:  # pragma: no cover
    _MIXED = {"mixed_form": True}

from .bounds import combinatorial_bound
from .errors import InputError
from .instance import SlottedInstance
from .milp import aggregated, paper
from .milp.highs import new_highs
from .network import NetworkTooLarge, build_network, decompose
from .result import Result, Status
from .schedule import Schedule
from .verify import Report, verify

_INT_TOL = 1e-6
FORMULATIONS = ("aggregated", "paper")


@dataclass(frozen=True)
class WarmStart:
    method: str
    schedule: Schedule
    report: Report


def best_heuristic_schedule(instance: SlottedInstance, only: str | None = None) -> WarmStart | None:
    """The smallest verified heuristic schedule (spares, cycles-opt, CLE, SM), or None.

    ``only`` restricts the warm start to one method (for ablations)."""
    from .methods import solve as run_method  # the heuristics need no solver layer

    methods = ["spares", "cle", "sm"]
    if instance.subareas <= 12:
        methods.insert(1, "cycles-opt")
    if only is not None:
        methods = [only]
    best: WarmStart | None = None
    for method in methods:
        try:
            r = run_method(instance, method)
        except (InputError, RuntimeError):
            continue
        if r.schedule is None or r.report is None or not r.verified:
            continue
        if best is None or r.schedule.fleet < best.schedule.fleet:
            best = WarmStart(method, r.schedule, r.report)
    return best


@dataclass
class _Compiled:
    highs: highspy.Highs
    keys: list[tuple[str, Any]]
    columns: int
    rows: int
    cut_rows: list[int]


def _compile(model: Any, verbose: bool) -> tuple[_Compiled, Any]:
    info = LinearStandardFormCompiler().write(model, **_MIXED)
    a = info.A.tocsc()
    ncol, nrow = len(info.columns), len(info.rows)
    lower = np.array([-math.inf if v.lb is None else v.lb for v in info.columns], dtype=float)
    upper = np.array([math.inf if v.ub is None else v.ub for v in info.columns], dtype=float)
    integral = np.array([1 if v.is_integer() else 0 for v in info.columns], dtype=np.int32)
    rhs = np.asarray(info.rhs, dtype=float)
    kinds = np.array([int(r.bound_type) for r in info.rows])
    row_lo = np.where(kinds <= 0, rhs, -math.inf)  # LOWER (-1) and EQUALITY (0) bound below
    row_hi = np.where(kinds >= 0, rhs, math.inf)  # UPPER (1) and EQUALITY (0) bound above
    cost = np.asarray(info.c.todense()).ravel() if info.c.shape[0] else np.zeros(ncol)
    offset = float(info.c_offset[0]) if len(info.c_offset) else 0.0
    h = new_highs()
    h.setOptionValue("output_flag", bool(verbose))
    h.passModel(
        ncol,
        nrow,
        int(a.nnz),
        int(highspy.MatrixFormat.kColwise),
        int(highspy.ObjSense.kMinimize),
        offset,
        cost,
        lower,
        upper,
        row_lo,
        row_hi,
        a.indptr.astype(np.int32),
        a.indices.astype(np.int32),
        a.data.astype(float),
        integral,
    )
    keys = [(v.parent_component().local_name, v.index()) for v in info.columns]
    cut_rows = [
        i for i, r in enumerate(info.rows) if r.constraint.parent_component().local_name == "fleet_at_least_bound"
    ]
    return _Compiled(h, keys, ncol, nrow, cut_rows), info


def _lp_bound(compiled: _Compiled, time_limit: float | None) -> int | None:
    """The LP relaxation's optimum (without the bound cut), rounded up: a proven bound."""
    relax = new_highs()
    relax.passModel(compiled.highs.getModel())
    for row in compiled.cut_rows:
        relax.changeRowBounds(row, -math.inf, math.inf)
    relax.setOptionValue("solve_relaxation", True)
    if time_limit is not None:
        relax.setOptionValue("time_limit", float(time_limit))
    relax.run()
    if relax.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    return math.ceil(relax.getInfo().objective_function_value - _INT_TOL)


class _Progress:
    """Incumbent and bound lines on a stream, at most one line per second."""

    def __init__(self, stream: IO[str] | None) -> None:
        self.stream = stream
        self.last = -math.inf
        self.seen: tuple[float, float] | None = None

    def __call__(self, e: Any) -> None:
        if self.stream is None:
            return
        out = e.data_out
        state = (round(out.mip_primal_bound, 6), round(out.mip_dual_bound, 6))
        now = time.perf_counter()
        if state == self.seen or (
            now - self.last < 1.0 and e.callback_type != highspy.cb.HighsCallbackType.kCallbackMipImprovingSolution
        ):
            return
        self.seen, self.last = state, now
        inc = "-" if not math.isfinite(out.mip_primal_bound) else f"{out.mip_primal_bound:g}"
        bnd = "-" if not math.isfinite(out.mip_dual_bound) else f"{out.mip_dual_bound:.3f}"
        print(
            f"[milp] {out.running_time:7.1f}s  incumbent {inc}  bound {bnd}  nodes {out.mip_node_count}",
            file=self.stream,
        )


def solve_milp(
    instance: SlottedInstance,
    *,
    formulation: str = "aggregated",
    resolution: float | None = None,
    time_limit: float | None = None,
    gap: float | None = None,
    threads: int | None = None,
    warm_start: bool | str = True,
    symmetry: bool = True,
    verbose: bool = False,
    progress: IO[str] | None = None,
    uavs: int | None = None,
    force: bool = False,
) -> Result:
    """Solve the instance exactly; never raises for solver trouble.

    When the warm start's fleet already equals the combinatorial bound it is
    optimal and no MILP is built, unless ``force`` is set."""
    start = time.perf_counter()
    extras: dict[str, Any] = {"formulation": formulation}
    cheap = combinatorial_bound(instance)
    if isinstance(warm_start, str):
        warm = best_heuristic_schedule(instance, only=warm_start)
    else:
        warm = best_heuristic_schedule(instance) if warm_start else None
    cap = instance.max_uavs
    if warm is not None and cap is not None and warm.schedule.fleet > cap:
        extras["warm_start_note"] = f"the {warm.method} schedule needs {warm.schedule.fleet} > max_uavs = {cap}"
        warm = None
    if cap is not None and cheap is not None and cheap > cap:
        extras["bound_source"] = "combinatorial"
        return _infeasible(instance, start, extras, f"the lower bound {cheap} exceeds max_uavs = {cap}")
    if warm is not None and cheap is not None and warm.schedule.fleet <= cheap and not force:
        extras.update(warm_start_method=warm.method, warm_start_uavs=warm.schedule.fleet, bound_source="combinatorial")
        return _finish(
            instance,
            warm.schedule,
            warm.report,
            cheap,
            start,
            extras,
            f"the {warm.method} schedule meets the combinatorial bound: optimal without a MILP solve",
        )
    try:
        return _solve(
            instance,
            formulation,
            resolution,
            time_limit,
            gap,
            threads,
            warm,
            symmetry,
            verbose,
            progress,
            uavs,
            cheap,
            extras,
            start,
            force,
        )
    except InputError:
        raise
    except Exception as exc:  # a solver failure becomes a status, never a crash
        return _result(instance, "error", None, cheap, start, False, extras, message=f"{type(exc).__name__}: {exc}")


def _infeasible(instance: SlottedInstance, start: float, extras: dict[str, Any], message: str) -> Result:
    """A proven infeasibility: no schedule, no bound."""
    return _result(instance, "infeasible", None, None, start, False, extras, message=message)


def _no_solution(
    instance: SlottedInstance, start: float, extras: dict[str, Any], bound: int | None, message: str
) -> Result:
    """No schedule found (and none proven impossible); the bound still holds."""
    return _result(instance, "no_solution", None, bound, start, False, extras, message=message)


def _result(
    instance: SlottedInstance,
    status: Status,
    schedule: Schedule | None,
    bound: int | None,
    start: float,
    verified: bool,
    extras: dict[str, Any],
    message: str = "",
    report: Report | None = None,
) -> Result:
    if report is None and schedule is not None:
        report = verify(instance, schedule)
    return Result(
        instance=instance.name,
        method="milp",
        status=status,
        uavs=None if schedule is None else schedule.fleet,
        subareas=instance.subareas,
        bound=bound,
        time_s=time.perf_counter() - start,
        verified=verified and report is not None and report.ok,
        schedule=schedule,
        report=report,
        message=message,
        extras=extras,
    )


def _solve(
    instance: SlottedInstance,
    formulation: str,
    resolution: float | None,
    time_limit: float | None,
    gap: float | None,
    threads: int | None,
    warm: WarmStart | None,
    symmetry: bool,
    verbose: bool,
    progress: IO[str] | None,
    uavs: int | None,
    cheap: int | None,
    extras: dict[str, Any],
    start: float,
    force: bool = False,
) -> Result:
    if formulation not in FORMULATIONS:
        raise InputError("formulation", formulation, f"must be one of {', '.join(FORMULATIONS)}")
    if formulation == "paper" and instance.mode != "horizon":
        raise InputError("mode", instance.mode, "the paper formulation solves horizon-mode instances")
    if cheap is None:
        extras["bound_source"] = "combinatorial"
        return _infeasible(
            instance, start, extras, "no sortie can cover a single slot: every UAV's battery is too small"
        )
    if warm is not None:
        extras["warm_start_method"] = warm.method
        extras["warm_start_uavs"] = warm.schedule.fleet
    cap = instance.max_uavs
    t0 = time.perf_counter()
    if formulation == "paper":
        # The UAV index set: the warm start's fleet (an upper bound), else a safe cap.
        if uavs is None:
            if warm is not None:
                uavs = warm.schedule.fleet if cap is None else min(cap, warm.schedule.fleet)
            else:
                # A minimal schedule has no UAV that never covers, so F <= N (T-1).
                uavs = cap if cap is not None else instance.subareas * (instance.horizon - 1)
        extras["uavs_in_model"] = uavs
        model = paper.build_paper_model(instance, uavs, symmetry=symmetry, fleet_bound=cheap)
        model_uavs = uavs

        def warm_values(schedule: Schedule) -> dict[tuple[str, Any], float] | None:
            return paper.warm_start_values(instance, schedule, model_uavs) if schedule.fleet <= model_uavs else None

        def decode(values: dict[tuple[str, Any], float]) -> Schedule:
            return paper.decode(instance, values, model_uavs)
    else:
        try:
            net = build_network(instance, resolution)
        except NetworkTooLarge as exc:
            hint = f"the state network is too large ({exc}); try --resolution with a coarser energy step"
            if warm is not None:  # the verified warm start stands, with the proven bound
                return _finish(
                    instance, warm.schedule, warm.report, cheap, start, extras, f"{hint}; the warm start stands"
                )
            return _no_solution(instance, start, extras, cheap, hint)
        extras["network_states"] = len(net.states)
        if resolution is not None:
            extras["resolution"] = resolution
        upper = None if warm is None else warm.schedule.fleet
        if cap is not None:
            upper = cap if upper is None else min(upper, cap)
        try:
            model = aggregated.build_aggregated_model(net, fleet_bound=cheap, max_fleet=upper)
        except aggregated.NoCoverArc as exc:
            extras["bound_source"] = "network"
            if resolution is not None:  # rounding made it infeasible; that proves nothing
                return _no_solution(
                    instance, start, extras, cheap, f"{exc} at resolution {resolution}; try a finer one"
                )
            return _infeasible(instance, start, extras, str(exc))

        def warm_values(schedule: Schedule) -> dict[tuple[str, Any], float] | None:
            return aggregated.warm_start_values(net, schedule)

        def decode(values: dict[tuple[str, Any], float]) -> Schedule:
            return decompose(net, aggregated.flows_from_values(net, values))

    t1 = time.perf_counter()
    compiled, _ = _compile(model, verbose)
    h = compiled.highs
    if time_limit is not None:
        h.setOptionValue("time_limit", float(time_limit))
    if gap is not None:
        h.setOptionValue("mip_rel_gap", float(gap))
    if threads is not None:
        h.setOptionValue("threads", int(threads))
    accepted = None
    if warm is not None:
        values = warm_values(warm.schedule)
        if values is None:
            extras["warm_start_accepted"] = False
            extras["warm_start_note"] = "the warm start does not fit this model (resolution or fleet cap)"
        else:
            vec = np.array([values.get(k, 0.0) for k in compiled.keys], dtype=float)
            missing = sum(1 for k in compiled.keys if k not in values)
            set_status = h.setSolution(compiled.columns, np.arange(compiled.columns, dtype=np.int32), vec)
            accepted = set_status == highspy.HighsStatus.kOk and missing == 0
            extras["warm_start_accepted"] = bool(accepted)
    t2 = time.perf_counter()
    extras.update(
        variables=compiled.columns,
        constraints=compiled.rows,
        build_s=round(t1 - t0, 4),
        handoff_s=round(t2 - t1, 4),
    )
    lp = _lp_bound(compiled, time_limit)
    if lp is not None:
        extras["lp_bound"] = lp
        if lp > cheap:
            cheap = lp
            for row in compiled.cut_rows:  # tighten the cut: F >= ceil(LP)
                h.changeRowBounds(row, float(lp), math.inf)
            if accepted:  # changing the model drops the MIP start: hand it over again
                h.setSolution(compiled.columns, np.arange(compiled.columns, dtype=np.int32), vec)
    if warm is not None and accepted and cheap >= warm.schedule.fleet and not force:
        extras.update(lp_s=round(time.perf_counter() - t2, 4), bound_source="lp")
        return _finish(
            instance,
            warm.schedule,
            warm.report,
            cheap,
            start,
            extras,
            f"the {warm.method} schedule meets the LP bound: optimal without branching",
        )
    log: list[str] = []
    h.cbLogging.subscribe(lambda e: log.append(e.message))
    tracker = _Progress(progress)
    h.cbMipImprovingSolution.subscribe(tracker)
    h.cbMipInterrupt.subscribe(tracker)
    if time_limit is not None:  # the LP bound's time counts against the limit
        h.setOptionValue("time_limit", max(0.0, float(time_limit) - (time.perf_counter() - start)))
    h.setOptionValue("log_to_console", bool(verbose))
    h.setOptionValue("output_flag", True)  # the logging callback needs output on
    h.run()
    t3 = time.perf_counter()
    extras["solve_s"] = round(t3 - t2, 4)
    text = "".join(log)
    if accepted is not None:
        m = re.search(r"MIP start solution is (feasible|infeasible|not feasible)", text, re.I)
        if m:
            extras["warm_start_accepted"] = bool(accepted) and m.group(1).lower() == "feasible"

    model_status = h.getModelStatus()
    info = h.getInfo()
    has_solution = info.primal_solution_status == 2  # kSolutionStatusFeasible
    dual = info.mip_dual_bound
    milp_bound = math.ceil(dual - _INT_TOL) if math.isfinite(dual) else None
    bound = max(b for b in (milp_bound, cheap) if b is not None)
    extras["milp_dual_bound"] = dual if math.isfinite(dual) else None
    if milp_bound is not None and milp_bound >= cheap:
        extras["bound_source"] = "milp"
    elif extras.get("lp_bound") == cheap:
        extras["bound_source"] = "lp"
    else:
        extras["bound_source"] = "combinatorial"
    extras["highs_status"] = h.modelStatusToString(model_status)
    MS = highspy.HighsModelStatus
    if model_status == MS.kInfeasible and resolution is not None and formulation == "aggregated":
        return _no_solution(
            instance,
            start,
            extras,
            cheap,
            f"infeasible at resolution {resolution}; that proves nothing for the instance",
        )
    if model_status == MS.kInfeasible:
        return _infeasible(
            instance,
            start,
            extras,
            "HiGHS proved the model infeasible" + (f" with {uavs} UAVs" if formulation == "paper" else ""),
        )
    if not has_solution:
        status: Status = (
            "no_solution"
            if model_status in (MS.kTimeLimit, MS.kInterrupt, MS.kIterationLimit, MS.kSolutionLimit)
            else "error"
        )
        if status == "no_solution" and warm is not None:
            # The warm start is a verified schedule even when HiGHS found nothing better.
            return _finish(
                instance,
                warm.schedule,
                warm.report,
                bound,
                start,
                extras,
                "HiGHS stopped before finding a solution; the warm start stands",
            )
        return _result(
            instance,
            status,
            None,
            bound,
            start,
            False,
            extras,
            message=f"HiGHS ended with {extras['highs_status']} and no solution",
        )
    values_arr = np.asarray(h.getSolution().col_value)
    schedule = decode(dict(zip(compiled.keys, values_arr.tolist())))
    report = verify(instance, schedule)
    if not report.ok:
        extras["violations"] = [str(v) for v in report.violations[:10]]
        return _result(
            instance,
            "error",
            schedule,
            bound,
            start,
            False,
            extras,
            message="BUG: the verifier rejects the MILP solution",
            report=report,
        )
    return _finish(instance, schedule, report, bound, start, extras, "")


def _finish(
    instance: SlottedInstance,
    schedule: Schedule,
    report: Report,
    bound: int,
    start: float,
    extras: dict[str, Any],
    message: str,
) -> Result:
    """A verified schedule: ``optimal`` when the proven bound meets it, else ``feasible``."""
    status: Status = "optimal" if bound >= schedule.fleet else "feasible"
    return _result(instance, status, schedule, bound, start, True, extras, message=message, report=report)
