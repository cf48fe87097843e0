"""The aggregated flow model: the vectorised matrix equals the Pyomo model's,
and a verified schedule is a feasible point of it."""

from __future__ import annotations

import numpy as np
import pytest

from uavmilp import solve, uniform_instance
from uavmilp.generate import generate
from uavmilp.milp.aggregated import build_aggregated_model, matrix_from_network
from uavmilp.milp.compile import compile_model
from uavmilp.milp.network import build_network, schedule_flow

CASES = [
    uniform_instance(2, 8, 5, 1, 1, 1),
    uniform_instance(1, 6, 4, 1, 1, 0, mode="periodic"),
    generate("line", n=3, horizon=12),
]


def _canonical_rows(a, lo, hi, column_of):
    """Rows as (sorted (column, coefficient) pairs, lower, upper), signs normalised."""
    a = a.tocsr()
    rows = set()
    for r in range(a.shape[0]):
        cols, vals = a.indices[a.indptr[r] : a.indptr[r + 1]], a.data[a.indptr[r] : a.indptr[r + 1]]
        pairs = sorted((column_of[int(c)], float(v)) for c, v in zip(cols, vals) if v != 0)
        low, up = float(lo[r]), float(hi[r])
        if pairs and pairs[0][1] < 0 and low == up:  # an equality may be stored either way round
            pairs = [(c, -v) for c, v in pairs]
            low, up = -up, -low
        rows.add((tuple(pairs), low, up))
    return rows


@pytest.mark.parametrize("inst", CASES, ids=lambda i: f"{i.name}-{i.mode}")
def test_direct_matrix_equals_the_pyomo_model(inst):
    net = build_network(inst)
    direct = matrix_from_network(net, fleet_bound=2, max_fleet=7)
    compiled, keys, _ = compile_model(build_aggregated_model(net, fleet_bound=2, max_fleet=7))
    name = {k: (net.arcs if k[0] == "F" else int(k[1])) for k in keys}
    column_of = {i: name[k] for i, k in enumerate(keys)}
    assert compiled.columns == direct.columns and compiled.rows == direct.rows
    order = np.array([column_of[i] for i in range(compiled.columns)])
    for field in ("cost", "col_lower", "col_upper", "integral"):
        got = np.empty(direct.columns)
        got[order] = getattr(compiled, field)
        assert np.array_equal(got, getattr(direct, field)), field
    same = {i: i for i in range(direct.columns)}
    assert _canonical_rows(compiled.a, compiled.row_lower, compiled.row_upper, column_of) == _canonical_rows(
        direct.a, direct.row_lower, direct.row_upper, same
    )


@pytest.mark.parametrize("inst", CASES, ids=lambda i: f"{i.name}-{i.mode}")
def test_a_verified_schedule_is_a_feasible_point(inst):
    r = solve(inst, "spares")
    net = build_network(inst)
    flow = schedule_flow(net, r.schedule)
    assert flow is not None
    x = np.append(flow, float(r.schedule.rows if inst.mode == "periodic" else r.uavs))
    assert matrix_from_network(net, fleet_bound=1, max_fleet=None).is_feasible(x)
    # ... and not below its own fleet: the cut F >= fleet + 1 cuts it off
    assert not matrix_from_network(net, fleet_bound=int(x[-1]) + 1, max_fleet=None).is_feasible(x)
