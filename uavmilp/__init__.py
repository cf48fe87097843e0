"""uavmilp: how few UAVs keep every subarea covered while they recharge.

Public API (a small one, as VRPLIB keeps it):

* data: `SlottedInstance`, `PhysicalInstance`, `Schedule`, `discretize`
* files: `read_instance`, `read_schedule`, `write_instance`, `write_schedule`
* checking: `verify`
* methods: `solve` (``sm``, ``cle``, ``milp`` ...) returning a `Result`
* errors: `InputError`
"""

from __future__ import annotations

__version__ = "0.1.0"

from .discretize import discretize
from .errors import InputError
from .instance import SlottedInstance, instance_from_dict, uniform_instance
from .io import read_instance, read_schedule, write_instance, write_schedule
from .methods import solve
from .physical import PhysicalInstance, physical_from_dict
from .result import Result
from .schedule import Schedule, schedule_from_dict
from .verify import Report, Violation, verify

__all__ = [
    "InputError",
    "PhysicalInstance",
    "Report",
    "Result",
    "Schedule",
    "SlottedInstance",
    "Violation",
    "__version__",
    "discretize",
    "instance_from_dict",
    "physical_from_dict",
    "read_instance",
    "read_schedule",
    "schedule_from_dict",
    "solve",
    "uniform_instance",
    "verify",
    "write_instance",
    "write_schedule",
]
