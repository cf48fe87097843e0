"""Pyomo ``ConcreteModel`` -> :class:`~uavmilp.milp.highs.MatrixModel`.

Pyomo's ``LinearStandardFormCompiler`` turns the model into sparse matrices
(measured against ``appsi_highs`` in ``benchmarks/handoff.py``). No Pyomo
object leaves this module: the result is plain arrays and the column keys
``(component name, index)`` a decoder needs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.sparse as sp

from .highs import MatrixModel

Key = tuple[str, Any]


def compile_model(model: Any, cut: str = "fleet_at_least_bound") -> tuple[MatrixModel, list[Key], list[str]]:
    """The model's matrices, its column keys and its row names.

    ``cut`` names the constraint whose row becomes ``fleet_cut_row``.
    """
    from pyomo.repn.plugins.standard_form import LinearStandardFormCompiler

    try:  # Pyomo >= 6.11 names the row format; 6.10 has the mixed_form flag
        from pyomo.repn.plugins.standard_form import StandardFormFormat

        mixed: dict[str, Any] = {"format": StandardFormFormat.MIXED_STANDARD_FORM}
    except ImportError:  # pragma: no cover
        mixed = {"mixed_form": True}
    info = LinearStandardFormCompiler().write(model, **mixed)
    ncol = len(info.columns)
    lower = np.array([-math.inf if v.lb is None else v.lb for v in info.columns], dtype=float)
    upper = np.array([math.inf if v.ub is None else v.ub for v in info.columns], dtype=float)
    integral = np.array([1 if v.is_integer() else 0 for v in info.columns], dtype=np.int32)
    rhs = np.asarray(info.rhs, dtype=float)
    kinds = np.array([int(r.bound_type) for r in info.rows])
    row_lo = np.where(kinds <= 0, rhs, -math.inf)  # LOWER (-1) and EQUALITY (0) bound below
    row_hi = np.where(kinds >= 0, rhs, math.inf)  # UPPER (1) and EQUALITY (0) bound above
    cost = np.asarray(info.c.todense()).ravel() if info.c.shape[0] else np.zeros(ncol)
    names = [r.constraint.parent_component().local_name for r in info.rows]
    cut_rows = [i for i, name in enumerate(names) if name == cut]
    keys = [(v.parent_component().local_name, v.index()) for v in info.columns]
    matrix = MatrixModel(
        cost=cost,
        a=sp.csc_array(info.A),
        col_lower=lower,
        col_upper=upper,
        row_lower=row_lo,
        row_upper=row_hi,
        integral=integral,
        fleet_cut_row=cut_rows[0] if cut_rows else None,
    )
    return matrix, keys, names
