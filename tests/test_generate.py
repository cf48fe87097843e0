"""Generated families: sizes, names and move energies on the step grid."""

from __future__ import annotations

import numpy as np
import pytest

from uavmilp import InputError
from uavmilp.generate import Energies, generate, table2
from uavmilp.physical import physical_from_dict


def test_grid_moves_are_rounded_up_to_the_step():
    inst = generate("grid", rows=2, cols=2, horizon=12, energies=Energies(move_base=0.5, move_per_unit=0.5, step=0.5))
    assert inst.subareas == 4 and inst.name == "grid-2x2-T12"
    off = inst.move[~np.eye(5, dtype=bool)]
    assert np.all(np.isclose(off / 0.5, np.round(off / 0.5)))
    assert inst.move[0, 1] == 1.0  # 0.5 + 0.5 * 0.707 = 0.85 -> 1.0


def test_random_is_seeded():
    a, b = generate("random", n=5, seed=3), generate("random", n=5, seed=3)
    assert a == b and a != generate("random", n=5, seed=4)


def test_line_and_periodic_names():
    assert generate("line", n=4, horizon=36).name == "line-4-T36"
    assert generate("uniform-grid", horizon=12, mode="periodic").name == "uniform-grid-3x3-P12"


def test_table2_defaults_to_the_papers_4x4():
    phys = physical_from_dict(table2())
    assert phys.subareas == 16


def test_unknown_family():
    with pytest.raises(InputError, match="family"):
        generate("hexagon")


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: generate("grid", rows="3"), "rows"),
        (lambda: generate("grid", mode="cyclic"), "mode"),
        (lambda: generate("random", seed=-1), "seed"),
        (lambda: generate("grid", energies={"battery": 20}), "energies"),
        (lambda: generate("grid", energies=Energies(step=0)), "step"),
        (lambda: generate(None), "family"),
        (lambda: table2(battery_wh="880"), "battery_wh"),
        (lambda: table2(charge_min=None), "charge_min"),
        (lambda: table2(mode=None), "mode"),
    ],
)
def test_bad_arguments_name_the_argument(call, field):
    with pytest.raises(InputError) as err:
        call()
    assert err.value.field == field
