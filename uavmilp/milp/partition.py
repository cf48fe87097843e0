"""Set partitioning in HiGHS: choose columns (subsets) covering every item once
at least total cost. Used by ``cycles-opt``; it talks to highspy directly."""

from __future__ import annotations

from collections.abc import Sequence

import highspy
import numpy as np

from .highs import new_highs


def solve_partition(items: int, columns: Sequence[Sequence[int]], costs: Sequence[float]) -> list[int]:
    """Indices of the chosen columns; items are 1..items. Raises if infeasible."""
    ncol = len(columns)
    starts = np.zeros(ncol + 1, dtype=np.int32)
    index: list[int] = []
    for c, col in enumerate(columns):
        index.extend(j - 1 for j in col)
        starts[c + 1] = len(index)
    h = new_highs()
    h.passModel(
        ncol,
        items,
        len(index),
        int(highspy.MatrixFormat.kColwise),
        int(highspy.ObjSense.kMinimize),
        0.0,
        np.asarray(costs, dtype=float),
        np.zeros(ncol),
        np.ones(ncol),
        np.ones(items),
        np.ones(items),
        starts,
        np.asarray(index, dtype=np.int32),
        np.ones(len(index)),
        np.ones(ncol, dtype=np.int32),
    )
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        raise RuntimeError(f"set partitioning ended with {h.modelStatusToString(h.getModelStatus())}")
    x = np.asarray(h.getSolution().col_value)
    return [c for c in range(ncol) if x[c] > 0.5]
