from __future__ import annotations

import json

import pytest

from uavmilp import InputError, SlottedInstance, instance_from_dict, read_instance, uniform_instance
from uavmilp.io import parse_instance

# One bad file per flaw, and the field its error must name.
BAD_FILES = {
    "bad-missing-key.json": "subareas",
    "bad-unknown-key.json": "colour",
    "bad-wrong-type.json": "subareas",
    "bad-nonfinite.json": "battery",
    "bad-negative.json": "cover_energy",
    "bad-matrix-shape.json": "move_energy",
    "bad-list-shape.json": "cover_energy",
    "bad-horizon.json": "horizon",
    "bad-battery.json": "battery",
    "bad-format.json": "format",
    "bad-mode.json": "mode",
    "bad-charge-slots.json": "charge_slots",
    "bad-not-json.json": "instance",
    "bad-physical-missing-battery.json": "battery_wh",
}


@pytest.mark.parametrize(("name", "field"), sorted(BAD_FILES.items()))
def test_each_bad_file_names_its_field(data_dir, name, field):
    with pytest.raises(InputError) as err:
        read_instance(data_dir / name)
    assert err.value.field == field
    assert field in str(err.value)


def test_every_bad_file_has_a_test(data_dir):
    on_disk = {p.name for p in data_dir.glob("bad-*.json")} - {"bad-physical-slow-move.json"}
    assert on_disk == set(BAD_FILES)


def test_good_matrix_instance_round_trips(data_dir):
    inst = read_instance(data_dir / "good-matrix-2.json")
    assert isinstance(inst, SlottedInstance)
    assert inst.cover.tolist() == [0.0, 1.0, 1.5]
    assert inst.move[0, 2] == 2.0
    assert inst.max_uavs == 6
    again = parse_instance(json.dumps(inst.to_dict()))
    assert again == inst


def test_uniform_scalars_written_as_scalars():
    inst = uniform_instance(3, 10, 8, 1, 2, 1)
    d = inst.to_dict()
    assert d["cover_energy"] == 1 and d["move_energy"] == 2
    assert instance_from_dict(d) == inst
    assert inst.is_uniform
    assert inst.slots == 11


def test_direct_cover_slots():
    inst = uniform_instance(1, 10, 7.5, 1, 2, 0)
    # (7.5 - 2 - 2) / 1 = 3.5 -> 3 slots
    assert inst.direct_cover_slots(1) == 3


def test_validation_at_construction():
    with pytest.raises(InputError, match="move_energy"):
        SlottedInstance(1, 5, 3.0, (0.0, 1.0), ((0.0,),), 0)
    with pytest.raises(InputError, match="max_uavs"):
        uniform_instance(1, 5, 3).with_changes(max_uavs=0)
