"""uavmilp: how few UAVs keep every subarea covered while they recharge.

It solves the continuous coverage problem of Shakhatreh et al. ("On the
Continuous Coverage Problem for a Swarm of UAVs") exactly, with a MILP in
Pyomo solved by HiGHS, and with heuristics (the paper's SM and CLE, and the
stronger ``spares`` and ``cycles-opt``). Every schedule any method returns is
checked by an independent verifier; ``Result.uavs`` is always the fleet of a
verified schedule.

Typical use::

    import uavmilp

    inst = uavmilp.read_instance("instances/paper-4x4.json")
    cle = uavmilp.solve(inst, "cle")                     # the paper's heuristic
    exact = uavmilp.solve(inst, "milp", uavmilp.MilpParams(time_limit_s=60), warm_start=cle.schedule)
    print(exact.status, exact.uavs, exact.bound, exact.gap)
    uavmilp.gantt(inst, exact.schedule)

Public API
----------
Data
    SlottedInstance, PhysicalInstance, Schedule, uniform_instance, discretize
Files
    read_instance, read_schedule, write_instance, write_schedule,
    parse_instance, instance_from_dict, physical_from_dict, schedule_from_dict
Checking
    verify -> Report (violations as Violation)
Solving
    solve, solve_milp, methods, HEURISTICS, FORMULATIONS, MilpParams,
    Result, Status, Termination, Interrupted (a Ctrl-C, with the result so far)
Plots (matplotlib; each takes ``ax=``)
    gantt, cycle_map, sweep_figure
Errors and limits
    InputError, the one exception for bad input; Limits (the size guard's
    policy limits, docs/limits.md)
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.14.0"

from .discretize import discretize
from .errors import InputError
from .instance import SlottedInstance, instance_from_dict, uniform_instance
from .io import parse_instance, read_instance, read_schedule, write_instance, write_schedule
from .limits import DEFAULT_LIMITS, Limits
from .physical import PhysicalInstance, physical_from_dict
from .schedule import Schedule, schedule_from_dict
from .verify import Report, Violation, verify

# The solving and plotting names load their modules on first use, so that
# importing the data types or the verifier never imports a solver (or
# matplotlib).
_LAZY = {
    "solve": "solving",
    "solve_milp": "solving",
    "methods": "solving",
    "Interrupted": "solving",
    "HEURISTICS": "heuristics",
    "FORMULATIONS": "milp",
    "MilpParams": "milp.params",
    "Result": "result",
    "Status": "result",
    "Termination": "result",
    "gantt": "plot",
    "cycle_map": "plot",
    "sweep_figure": "plot",
}

__all__ = [
    "DEFAULT_LIMITS",
    "FORMULATIONS",
    "HEURISTICS",
    "InputError",
    "Interrupted",
    "Limits",
    "MilpParams",
    "PhysicalInstance",
    "Report",
    "Result",
    "Schedule",
    "SlottedInstance",
    "Status",
    "Termination",
    "Violation",
    "__version__",
    "cycle_map",
    "discretize",
    "gantt",
    "instance_from_dict",
    "methods",
    "parse_instance",
    "physical_from_dict",
    "read_instance",
    "read_schedule",
    "schedule_from_dict",
    "solve",
    "solve_milp",
    "sweep_figure",
    "uniform_instance",
    "verify",
    "write_instance",
    "write_schedule",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'uavmilp' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
