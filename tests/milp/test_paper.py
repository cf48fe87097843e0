"""The paper's x/y/z model: its sets, the tolerance of its battery rows, its symmetry breakers."""

from __future__ import annotations

import numpy as np

from uavmilp import SlottedInstance, schedule_from_dict, uniform_instance
from uavmilp.energy import REL_TOL
from uavmilp.milp.compile import compile_model
from uavmilp.milp.paper import build_paper_model, warm_start_values


def test_sparse_sets_follow_the_start_and_end_rules():
    inst = uniform_instance(2, 6, 5, 1, 1, 1)
    m = build_paper_model(inst, uavs=3)
    assert all(i == 0 for i, j, _, t in m.Y if t == 0)  # slot 0: only out of the station
    assert all(j == 0 for i, j, _, t in m.Y if t == inst.horizon)  # slot T: only home
    assert {t for _, _, t in m.Z} == set(range(1, inst.horizon))
    assert hasattr(m, "used_uavs_come_first") and not hasattr(
        build_paper_model(inst, 3, symmetry=False), "used_uavs_come_first"
    )


def test_battery_rows_allow_the_tolerance():
    # E = 12 - 5e-9: one UAV out, 10 covers, home uses 12 and ends at -5e-9, within eps
    inst = SlottedInstance(1, 11, 11.999999995, (0.0, 1.0), ((0.0, 1.0), (1.0, 0.0)), 2, name="edge")
    row = ["move:0>1", *["cover:1"] * 10, "move:1>0"]
    schedule = schedule_from_dict({"format": "uavmilp-schedule/1", "actions": [row]})
    matrix, keys, _ = compile_model(build_paper_model(inst, uavs=1))
    values = warm_start_values(inst, schedule, 1)
    x = np.array([values.get(k, 0.0) for k in keys])
    assert matrix.is_feasible(x, tol=REL_TOL / 10)
    b = [values[("b", (1, t))] for t in range(inst.horizon + 1)]
    assert min(b) < 0  # the battery really dips below zero, in units of E
