"""Longer MILP runs, left out of CI: ``python -m pytest -q -m slow``."""

from __future__ import annotations

import pytest

from uavmilp import MilpParams, read_instance, solve, solve_milp, uniform_instance
from uavmilp.generate import Energies, generate

pytestmark = pytest.mark.slow


def test_paper_formulation_proves_the_target_instance():
    # instances/small-uniform-4.json: 4 subareas, horizon 12, battery 10 cover-slots, Tc = 2
    inst = uniform_instance(4, 12, 10, 1, 1, 2)
    cle = solve(inst, "cle").schedule
    r = solve_milp(inst, MilpParams(formulation="paper", force=True), warm_start=cle)
    assert r.status == "optimal" and r.uavs == 6 and r.verified


def test_grid_3x3_three_battery_cycles():
    en = Energies(battery=10, cover=1, move_base=0.5, move_per_unit=0.5, step=1, charge_slots=2)
    inst = generate("grid", rows=3, cols=3, horizon=36, energies=en)
    r = solve_milp(inst, MilpParams(time_limit_s=120))
    assert r.status == "optimal" and r.uavs == 16 and r.verified


def test_benchmark_periodic_grid(tmp_path):
    from pathlib import Path

    inst = read_instance(Path(__file__).parent.parent / "instances" / "bench" / "grid-3x3-P20.json")
    r = solve_milp(inst, MilpParams(time_limit_s=300))
    assert r.status == "optimal" and r.verified
