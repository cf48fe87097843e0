"""One entry point for every method: ``solve(instance, method, ...)``.

Physical instances are discretized first; the paper's heuristics run in
continuous time on them (SPEC §5) and their cycles become slotted schedules.
Every schedule goes through the verifier before a Result reports its fleet.
The MILP layer is imported only when a MILP method is asked for.
"""

from __future__ import annotations

import time
from typing import Any

from .bounds import combinatorial_bound
from .builder import BuiltSchedule, build_cycles
from .discretize import discretize
from .errors import InputError
from .heuristics import cycles as cyc
from .heuristics import spares
from .instance import SlottedInstance
from .periodic import periodize
from .physical import PhysicalInstance
from .result import Result
from .schedule import Schedule
from .verify import Report, verify

HEURISTICS = ("sm", "cle", "spares", "cycles-opt")
METHODS = (*HEURISTICS, "milp")


def slotted(instance: SlottedInstance | PhysicalInstance) -> SlottedInstance:
    return discretize(instance) if isinstance(instance, PhysicalInstance) else instance


def run_cycle_heuristic(method: str, instance: SlottedInstance | PhysicalInstance) -> Result:
    """SM or CLE: cycles (continuous on physical input), then a verified schedule."""
    start = time.perf_counter()
    solution = cyc.run(method, instance)
    slot_inst = slotted(instance)
    paths = [c.subareas for c in solution.cycles]
    if slot_inst.mode == "periodic":
        period = slot_inst.horizon
        holder: list[BuiltSchedule] = []

        def long_run(long: SlottedInstance) -> Schedule:
            holder.append(build_cycles(long, paths, period=period))
            return holder[-1].schedule

        schedule = periodize(slot_inst, long_run)
        built = holder[-1]
        report = verify(slot_inst, schedule)
    else:
        built = build_cycles(slot_inst, paths)
        schedule, report = built.schedule, built.report
    elapsed = time.perf_counter() - start
    cycles = [
        {
            "subareas": list(c.subareas),
            "spares": c.spares,
            "slotted_spares": b.spares,
            "dwell_slots": b.dwell_slots,
            "coverage_per_subarea": round(c.coverage_per_subarea, 6),
        }
        for c, b in zip(solution.cycles, built.cycles)
    ]
    extras: dict[str, Any] = {
        "cycles": cycles,
        "paper_uavs": solution.paper_uavs,
        "paper_additional_uavs": solution.paper_uavs - slot_inst.subareas,
        "setting": "continuous" if isinstance(instance, PhysicalInstance) else "slotted",
    }
    if built.notes:
        extras["notes"] = list(built.notes)
    return _result(method, slot_inst, schedule, elapsed, extras, report)


def _result(
    method: str,
    inst: SlottedInstance,
    schedule: Schedule,
    elapsed: float,
    extras: dict[str, Any],
    report: Report | None = None,
) -> Result:
    """A heuristic's Result: the verifier recomputes the fleet; a cheap bound may certify it."""
    if report is None:
        report = verify(inst, schedule)
    bound = combinatorial_bound(inst)
    fleet = report.fleet
    return Result(
        instance=inst.name,
        method=method,
        status="optimal" if report.ok and bound is not None and bound >= fleet else "feasible",
        uavs=fleet if report.ok else None,
        subareas=inst.subareas,
        bound=bound,
        time_s=elapsed,
        verified=report.ok,
        schedule=schedule,
        report=report,
        message="" if report.ok else f"BUG: the verifier rejects the {method} schedule",
        extras=extras,
    )


def run_spares(instance: SlottedInstance | PhysicalInstance) -> Result:
    start = time.perf_counter()
    inst = slotted(instance)
    if inst.mode == "periodic":
        p, schedule = spares.build_periodic(inst)
    else:
        p = spares.plan(inst)
        schedule = spares.build(inst, p)
    extras = {"predicted_uavs": inst.subareas + p.peak, "max_dwell_slots": max(p.dwell[1:])}
    return _result("spares", inst, schedule, time.perf_counter() - start, extras)


def run_cycles_opt(instance: SlottedInstance | PhysicalInstance) -> Result:
    start = time.perf_counter()
    from .heuristics import cycles_opt  # its set partitioning runs in HiGHS

    inst = slotted(instance)
    out = cycles_opt.run(inst)
    extras: dict[str, Any] = {
        "cycles": [
            {"subareas": list(b.subareas), "spares": b.spares, "slotted_spares": b.spares, "dwell_slots": b.dwell_slots}
            for b in out.built.cycles
        ],
        "candidates": out.candidates,
        "optimal_among": ("all cycle partitions" if out.exhaustive else "the generated candidate cycles")
        + (" (rotations whose dwell divides the period)" if inst.mode == "periodic" else ""),
    }
    if out.built.notes:
        extras["notes"] = list(out.built.notes)
    return _result("cycles-opt", inst, out.built.schedule, time.perf_counter() - start, extras)


def solve(instance: SlottedInstance | PhysicalInstance, method: str, **options: Any) -> Result:
    """Run ``method`` on ``instance``; see the CLI for the options."""
    if method in ("sm", "cle"):
        return run_cycle_heuristic(method, instance)
    if method == "spares":
        return run_spares(instance)
    if method == "cycles-opt":
        return run_cycles_opt(instance)
    if method == "milp":
        from .solver import solve_milp  # the solver layer is imported only here

        return solve_milp(slotted(instance), **options)
    raise InputError("method", method, f"must be one of {', '.join(METHODS)}")
