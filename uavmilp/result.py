"""Result and status types, as linopy separates them: the solver's termination
and the solution's status are distinct, and every result carries a proven
bound and a gap (SPEC §7).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from .schedule import Schedule
from .verify import Report

Status = Literal["optimal", "feasible", "infeasible", "no_solution", "error"]


@dataclass(frozen=True)
class Result:
    """What every method returns.

    ``uavs`` is always the fleet of the verified schedule behind it (or None).
    ``bound`` is a proven lower bound on the optimal fleet, or None.
    ``extras`` holds method-specific fields (cycles, paper_uavs, timings ...).
    """

    instance: str
    method: str
    status: Status
    uavs: int | None
    subareas: int
    bound: int | None
    time_s: float
    verified: bool
    schedule: Schedule | None = field(default=None, repr=False)
    report: Report | None = field(default=None, repr=False)
    message: str = ""
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def additional_uavs(self) -> int | None:
        return None if self.uavs is None else self.uavs - self.subareas

    @property
    def gap(self) -> float | None:
        """(uavs - bound) / uavs; 0 when the fleet is proven optimal."""
        if not self.verified or self.uavs is None or self.bound is None or self.uavs == 0:
            return None
        return max(0.0, (self.uavs - self.bound) / self.uavs)

    @property
    def certified(self) -> bool:
        return self.verified and self.uavs is not None and self.bound is not None and self.bound >= self.uavs

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "instance": self.instance,
            "method": self.method,
            "status": self.status,
            "uavs": self.uavs,
            "additional_uavs": self.additional_uavs,
            "bound": self.bound,
            "gap": self.gap,
            "certified": self.certified,
            "time_s": round(self.time_s, 6),
            "verified": self.verified,
        }
        if self.message:
            out["message"] = self.message
        out.update(self.extras)
        return out
