"""Pyomo model -> matrices: bounds, integrality, row sides and the cut row survive."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pyo

from uavmilp.milp.compile import compile_model


def test_a_small_model_compiles_to_its_matrices():
    m = pyo.ConcreteModel()
    m.x = pyo.Var(domain=pyo.NonNegativeIntegers, bounds=(0, 5))
    m.y = pyo.Var(bounds=(1, None))
    m.obj = pyo.Objective(expr=2 * m.x + m.y, sense=pyo.minimize)
    m.cap = pyo.Constraint(expr=m.x + m.y <= 7)
    m.fleet_at_least_bound = pyo.Constraint(expr=m.x >= 2)
    m.tie = pyo.Constraint(expr=m.x - m.y == 0)
    matrix, keys, names = compile_model(m)
    assert keys == [("x", None), ("y", None)]
    assert matrix.cost.tolist() == [2.0, 1.0] and matrix.integral.tolist() == [1, 0]
    assert matrix.col_lower.tolist() == [0.0, 1.0] and matrix.col_upper[0] == 5 and np.isinf(matrix.col_upper[1])
    cut = matrix.fleet_cut_row
    assert names[cut] == "fleet_at_least_bound" and matrix.row_lower[cut] == 2 and np.isinf(matrix.row_upper[cut])
    assert matrix.is_feasible(np.array([3.0, 3.0])) and not matrix.is_feasible(np.array([1.0, 1.0]))
