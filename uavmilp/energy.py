"""The one energy tolerance (the energy rule of docs/formats.md) and the comparisons built on it.

A battery may end an action as low as ``-tolerance(E)``, with
``tolerance(E) = REL_TOL * E``. The verifier, every bound, the state network and
both models compare energy through this module, so a schedule that the verifier
accepts is never cut off by a model, and a bound holds for every schedule that
the verifier accepts.

Counting how many slots of a given energy fit in a budget is where floating
point can tip a comparison either way. Bounds must never count fewer slots
than a verified schedule can hold, so they use :func:`slots_upper`, which errs
upwards; planners (whose schedules are verified anyway) use :func:`slots_safe`,
which errs downwards. The two differ only on the knife edge.
"""

from __future__ import annotations

import math

import numpy as np

REL_TOL = 1e-9
"""ε / E: the relative energy tolerance of the energy rule of docs/formats.md."""

_FLOAT_SLACK = 1e-12  # relative slack for floating point in slot counts


def tolerance(battery: float) -> float:
    """ε = ``REL_TOL`` · E, the most a battery may dip below zero."""
    return REL_TOL * float(battery)


def fits(remaining: float | np.ndarray, battery: float) -> bool | np.ndarray:
    """True where a battery level is allowed after an action: ``remaining >= -ε``."""
    return remaining >= -tolerance(battery)  # type: ignore[no-any-return]


def slots_upper(budget: float, per_slot: float, battery: float) -> int:
    """An upper bound on the slots of ``per_slot`` energy that fit in ``budget``
    within the tolerance: never below the true count (for bounds)."""
    if per_slot <= 0:
        raise ValueError("per_slot must be > 0")
    room = budget + tolerance(battery)
    if room < 0:
        return -1 if room < -_FLOAT_SLACK * max(1.0, abs(battery)) else 0
    return math.floor(room / per_slot * (1 + _FLOAT_SLACK) + _FLOAT_SLACK)


def slots_safe(budget: float, per_slot: float, battery: float) -> int:
    """The slots of ``per_slot`` energy that surely fit in ``budget`` within the
    tolerance: never above the true count (for planners, whose schedules the
    verifier checks anyway). -1 when not even the budget itself fits."""
    if per_slot <= 0:
        raise ValueError("per_slot must be > 0")
    tol = tolerance(battery)
    if budget < -tol:
        return -1
    k = max(0, math.floor((budget + tol) / per_slot * (1 - _FLOAT_SLACK)))
    # The floor above may still sit on the wrong side of the edge: step back.
    while k > 0 and budget - k * per_slot < -tol:
        k -= 1
    return k


__all__ = ["REL_TOL", "fits", "slots_safe", "slots_upper", "tolerance"]
