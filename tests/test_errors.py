"""InputError names the field and the value, briefly, whatever the value."""

from __future__ import annotations

import dataclasses
import json
import pickle
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavmilp import (
    InputError,
    Limits,
    PhysicalInstance,
    Schedule,
    SlottedInstance,
    discretize,
    instance_from_dict,
    parse_instance,
    physical_from_dict,
    read_instance,
    read_schedule,
    schedule_from_dict,
    uniform_instance,
    verify,
    write_instance,
    write_schedule,
)
from uavmilp.errors import MISSING
from uavmilp.schedule import UavState

from .conftest import DATA
from .fixtures import TINY_INSTANCE_DATA


def test_message_names_field_value_and_why():
    err = InputError("battery", -5, "must be > 0")
    assert str(err) == "battery: must be > 0 (got -5)"
    assert (err.field, err.value, err.why) == ("battery", -5, "must be > 0")
    assert isinstance(err, ValueError)


def test_a_huge_value_is_shown_short_and_fast():
    huge = [[0.0] * 2000 for _ in range(2000)]  # a 2000 x 2000 matrix from a hostile file
    t = time.perf_counter()
    text = str(InputError("move_energy", huge, "must be 3x3"))
    assert time.perf_counter() - t < 0.5
    assert len(text) < 300 and text.startswith("move_energy: must be 3x3 (got [[")


def test_a_file_path_stays_whole():
    path = "/" + "/".join(["folder"] * 20) + "/instance.json"  # 146 characters
    assert path in str(InputError("instance file", path, "cannot be read"))


# -- wrong Python types at the public API: only InputError, naming the field ------------

# A table of bad calls through the public API (uavmilp.__all__, the data and file side).
# Each row: an id, the call, and the text the message must start with (the field).
PAPER = json.loads((Path(__file__).resolve().parent.parent / "instances" / "paper-4x4.json").read_text("utf-8"))
POINTS = {k: v for k, v in PAPER.items() if k != "grid"} | {"subareas_m": [[100, 100], [300, 100]]}
HORIZON_SCHEDULE = {"format": "uavmilp-schedule/1", "instance": "tiny", "actions": [["idle", "idle"]]}
STATE = {"location": 0, "battery": 5, "charge_done": None}
PERIODIC_SCHEDULE = HORIZON_SCHEDULE | {"mode": "periodic", "initial": [STATE], "successor": [0]}


def _slotted(**changes: Any) -> SlottedInstance:
    fields = dict(subareas=2, horizon=6, battery=5.0, cover_energy=(0, 1, 1), move_energy=np.ones((3, 3)))
    return SlottedInstance(**(fields | {"charge_slots": 1} | changes))


def _physical(**changes: Any) -> PhysicalInstance:
    return dataclasses.replace(physical_from_dict(POINTS), **changes)


def _schedule(**changes: Any) -> Schedule:
    fields: dict[str, Any] = dict(kind=np.zeros((1, 7), np.int8), src=np.zeros((1, 7), int), dst=np.zeros((1, 7), int))
    return Schedule(**(fields | changes))


def _instance() -> SlottedInstance:
    return instance_from_dict(TINY_INSTANCE_DATA)


def _tiny(**changes: Any) -> dict[str, Any]:
    return TINY_INSTANCE_DATA | changes


def _grid(**changes: Any) -> dict[str, Any]:
    return PAPER | {"grid": PAPER["grid"] | changes}


def _idle() -> Schedule:
    return schedule_from_dict(HORIZON_SCHEDULE | {"actions": [["idle"] * 7]})


BAD_CALLS: list[tuple[str, Callable[[Path], Any], str]] = [
    # SlottedInstance(...)
    ("slotted-subareas-none", lambda tmp: _slotted(subareas=None), "subareas"),
    ("slotted-subareas-str", lambda tmp: _slotted(subareas="2"), "subareas"),
    ("slotted-subareas-float", lambda tmp: _slotted(subareas=2.0), "subareas"),
    ("slotted-subareas-bool", lambda tmp: _slotted(subareas=True), "subareas"),
    ("slotted-horizon-none", lambda tmp: _slotted(horizon=None), "horizon"),
    ("slotted-horizon-float", lambda tmp: _slotted(horizon=6.0), "horizon"),
    ("slotted-battery-none", lambda tmp: _slotted(battery=None), "battery"),
    ("slotted-battery-str", lambda tmp: _slotted(battery="5"), "battery"),
    ("slotted-battery-list", lambda tmp: _slotted(battery=[5]), "battery"),
    ("slotted-battery-array", lambda tmp: _slotted(battery=np.array([5.0])), "battery"),
    ("slotted-cover-none", lambda tmp: _slotted(cover_energy=None), "cover_energy"),
    ("slotted-cover-str", lambda tmp: _slotted(cover_energy="abc"), "cover_energy"),
    ("slotted-cover-dict", lambda tmp: _slotted(cover_energy={"a": 1}), "cover_energy"),
    ("slotted-cover-str-list", lambda tmp: _slotted(cover_energy=["0", "1", "1"]), "cover_energy"),
    ("slotted-cover-2d", lambda tmp: _slotted(cover_energy=np.ones((1, 3))), "cover_energy"),
    ("slotted-cover-str-dtype", lambda tmp: _slotted(cover_energy=np.array(["0", "1", "1"])), "cover_energy"),
    ("slotted-cover-complex", lambda tmp: _slotted(cover_energy=np.ones(3, complex)), "cover_energy"),
    ("slotted-cover-nested", lambda tmp: _slotted(cover_energy=[0, [1], {"x": 1}]), "cover_energy"),
    ("slotted-move-none", lambda tmp: _slotted(move_energy=None), "move_energy"),
    ("slotted-move-ragged", lambda tmp: _slotted(move_energy=[[0, 1, 1], [1, 0], [1]]), "move_energy"),
    ("slotted-move-3d", lambda tmp: _slotted(move_energy=np.ones((3, 3, 1))), "move_energy"),
    ("slotted-move-object", lambda tmp: _slotted(move_energy=np.full((3, 3), None)), "move_energy"),
    ("slotted-move-bool-dtype", lambda tmp: _slotted(move_energy=np.ones((3, 3), bool)), "move_energy"),
    ("slotted-charge-float", lambda tmp: _slotted(charge_slots=1.0), "charge_slots"),
    ("slotted-charge-none", lambda tmp: _slotted(charge_slots=None), "charge_slots"),
    ("slotted-mode-none", lambda tmp: _slotted(mode=None), "mode"),
    ("slotted-mode-list", lambda tmp: _slotted(mode=["horizon"]), "mode"),
    ("slotted-max-uavs-str", lambda tmp: _slotted(max_uavs="3"), "max_uavs"),
    ("slotted-name-none", lambda tmp: _slotted(name=None), "name"),
    ("slotted-name-int", lambda tmp: _slotted(name=7), "name"),
    # uniform_instance
    ("uniform-subareas-none", lambda tmp: uniform_instance(None, 6, 5), "subareas"),
    ("uniform-horizon-str", lambda tmp: uniform_instance(2, "6", 5), "horizon"),
    ("uniform-battery-none", lambda tmp: uniform_instance(2, 6, None), "battery"),
    ("uniform-cover-str", lambda tmp: uniform_instance(2, 6, 5, cover_energy="1"), "cover_energy"),
    ("uniform-move-list", lambda tmp: uniform_instance(2, 6, 5, move_energy=[1, 1]), "move_energy"),
    ("uniform-charge-none", lambda tmp: uniform_instance(2, 6, 5, charge_slots=None), "charge_slots"),
    ("uniform-mode-list", lambda tmp: uniform_instance(2, 6, 5, mode=["horizon"]), "mode"),
    ("uniform-name-int", lambda tmp: uniform_instance(2, 6, 5, name=5), "name"),
    # instance_from_dict
    ("dict-none", lambda tmp: instance_from_dict(None), "instance"),
    ("dict-list", lambda tmp: instance_from_dict([TINY_INSTANCE_DATA]), "instance"),
    ("dict-subareas-str", lambda tmp: instance_from_dict(_tiny(subareas="2")), "subareas"),
    ("dict-cover-dict", lambda tmp: instance_from_dict(_tiny(cover_energy={"a": 1})), "cover_energy"),
    ("dict-cover-none-entry", lambda tmp: instance_from_dict(_tiny(cover_energy=[1, None])), "cover_energy[2]"),
    ("dict-cover-str-entries", lambda tmp: instance_from_dict(_tiny(cover_energy=["1", "1"])), "cover_energy[1]"),
    ("dict-move-flat-list", lambda tmp: instance_from_dict(_tiny(move_energy=[1, 2, 3])), "move_energy"),
    ("dict-move-dict", lambda tmp: instance_from_dict(_tiny(move_energy={"0": 1})), "move_energy"),
    (
        "dict-move-none-entry",
        lambda tmp: instance_from_dict(_tiny(move_energy=[[0, 1, 1]] * 2 + [[1, None, 0]])),
        "move_energy[2][1]",
    ),
    ("dict-name-none", lambda tmp: instance_from_dict(_tiny(name=None)), "name"),
    ("dict-max-uavs-float", lambda tmp: instance_from_dict(_tiny(max_uavs=2.0)), "max_uavs"),
    ("dict-mode-list", lambda tmp: instance_from_dict(_tiny(mode=["horizon"])), "mode"),
    ("dict-format-list", lambda tmp: instance_from_dict(_tiny(format=["uavmilp-instance/1"])), "format"),
    ("dict-int-keys", lambda tmp: instance_from_dict(TINY_INSTANCE_DATA | {1: 2, (3,): 4}), "instance"),
    ("dict-limits-dict", lambda tmp: instance_from_dict(TINY_INSTANCE_DATA, {"max_subareas": 5}), "limits"),
    # physical_from_dict
    ("physical-none", lambda tmp: physical_from_dict(None), "instance"),
    ("physical-station-none", lambda tmp: physical_from_dict(PAPER | {"station_m": None}), "station_m"),
    ("physical-station-dict", lambda tmp: physical_from_dict(PAPER | {"station_m": {"x": 0}}), "station_m"),
    (
        "physical-station-str-coordinate",
        lambda tmp: physical_from_dict(PAPER | {"station_m": [0, "0"]}),
        "station_m[1]",
    ),
    ("physical-battery-str", lambda tmp: physical_from_dict(PAPER | {"battery_wh": "880"}), "battery_wh"),
    (
        "physical-air-density-none",
        lambda tmp: physical_from_dict(PAPER | {"air_density_kg_m3": None}),
        "air_density_kg_m3",
    ),
    ("physical-grid-list", lambda tmp: physical_from_dict(PAPER | {"grid": [4, 4]}), "grid"),
    ("physical-grid-rows-float", lambda tmp: physical_from_dict(_grid(rows=4.0)), "grid.rows"),
    ("physical-grid-width-none", lambda tmp: physical_from_dict(_grid(width_m=None)), "grid.width_m"),
    ("physical-grid-int-keys", lambda tmp: physical_from_dict(PAPER | {"grid": {1: 2, "rows": 4}}), "grid"),
    ("physical-points-dict", lambda tmp: physical_from_dict(POINTS | {"subareas_m": {"a": 1}}), "subareas_m"),
    ("physical-point-none", lambda tmp: physical_from_dict(POINTS | {"subareas_m": [[0, 0], None]}), "subareas_m[1]"),
    ("physical-point-3d", lambda tmp: physical_from_dict(POINTS | {"subareas_m": [[0, 0, 0]]}), "subareas_m[0]"),
    ("physical-radio-list", lambda tmp: physical_from_dict(PAPER | {"radio": []}), "radio"),
    ("physical-radio-str-alpha", lambda tmp: physical_from_dict(PAPER | {"radio": {"alpha": "9"}}), "radio.alpha"),
    ("physical-radio-mixed-keys", lambda tmp: physical_from_dict(PAPER | {"radio": {1: 2, (1,): 3}}), "radio"),
    ("physical-name-none", lambda tmp: physical_from_dict(PAPER | {"name": None}), "name"),
    ("physical-mode-int", lambda tmp: physical_from_dict(PAPER | {"mode": 1}), "mode"),
    ("physical-format-dict", lambda tmp: physical_from_dict(PAPER | {"format": {}}), "format"),
    # PhysicalInstance(...)
    ("physical-centres-int", lambda tmp: _physical(centres_m=5), "subareas_m"),
    ("physical-centres-none", lambda tmp: _physical(centres_m=None), "subareas_m"),
    ("physical-station-point-none", lambda tmp: _physical(station_m=None), "station_m"),
    ("physical-battery-str-field", lambda tmp: _physical(battery_wh="880"), "battery_wh"),
    ("physical-radius-none", lambda tmp: _physical(cell_radius_m=None), "cell_radius_m"),
    ("physical-radio-str", lambda tmp: _physical(radio="urban"), "radio"),
    ("physical-radio-dict", lambda tmp: _physical(radio={"alpha": 9.61}), "radio"),
    ("physical-name-int", lambda tmp: _physical(name=3), "name"),
    ("physical-mode-none", lambda tmp: _physical(mode=None), "mode"),
    # Schedule(...)
    ("schedule-kind-none", lambda tmp: _schedule(kind=None), "kind"),
    ("schedule-kind-1d", lambda tmp: _schedule(kind=np.zeros(7, np.int8)), "kind"),
    ("schedule-kind-float", lambda tmp: _schedule(kind=np.full((1, 7), 0.5)), "kind"),
    ("schedule-kind-str", lambda tmp: _schedule(kind=[["idle"] * 7]), "kind"),
    ("schedule-kind-out-of-range", lambda tmp: _schedule(kind=np.full((1, 7), 9)), "kind"),
    ("schedule-kind-negative", lambda tmp: _schedule(kind=np.full((1, 7), -1)), "kind"),
    ("schedule-src-2-40", lambda tmp: _schedule(src=np.full((1, 7), 2**40)), "src"),
    ("schedule-src-python-2-40", lambda tmp: _schedule(src=[[2**40] * 7]), "src"),
    ("schedule-dst-shape", lambda tmp: _schedule(dst=np.zeros((2, 3))), "dst"),
    ("schedule-dst-bool", lambda tmp: _schedule(dst=np.zeros((1, 7), bool)), "dst"),
    ("schedule-instance-none", lambda tmp: _schedule(instance=None), "instance"),
    ("schedule-mode-none", lambda tmp: _schedule(mode=None), "mode"),
    ("schedule-initial-dicts", lambda tmp: _schedule(mode="periodic", initial=[STATE], successor=(0,)), "initial"),
    ("schedule-initial-int", lambda tmp: _schedule(mode="periodic", initial=5, successor=(0,)), "initial"),
    (
        "schedule-successor-int",
        lambda tmp: _schedule(mode="periodic", initial=(UavState(0, 5.0),), successor=5),
        "successor",
    ),
    (
        "schedule-successor-float",
        lambda tmp: _schedule(mode="periodic", initial=(UavState(0, 5.0),), successor=(0.0,)),
        "successor",
    ),
    ("state-location-str", lambda tmp: UavState("0", 5.0), "location"),
    ("state-battery-none", lambda tmp: UavState(0, None), "battery"),
    ("state-charge-done-float", lambda tmp: UavState(0, 5.0, 1.0), "charge_done"),
    # schedule_from_dict
    ("sdict-none", lambda tmp: schedule_from_dict(None), "schedule"),
    ("sdict-list", lambda tmp: schedule_from_dict([HORIZON_SCHEDULE]), "schedule"),
    ("sdict-actions-dict", lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {"actions": {"a": 1}}), "actions"),
    (
        "sdict-action-none",
        lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {"actions": [["idle", None]]}),
        "actions[0][1]",
    ),
    (
        "sdict-action-list",
        lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {"actions": [[["idle"], "idle"]]}),
        "actions[0][0]",
    ),
    ("sdict-row-str", lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {"actions": [["idle"], "idle"]}), "actions"),
    ("sdict-instance-int", lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {"instance": 5}), "instance"),
    ("sdict-mode-none", lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {"mode": None}), "mode"),
    ("sdict-initial-dict", lambda tmp: schedule_from_dict(PERIODIC_SCHEDULE | {"initial": {"a": 1}}), "initial"),
    (
        "sdict-location-str",
        lambda tmp: schedule_from_dict(PERIODIC_SCHEDULE | {"initial": [STATE | {"location": "0"}]}),
        "initial[0].location",
    ),
    (
        "sdict-battery-none",
        lambda tmp: schedule_from_dict(PERIODIC_SCHEDULE | {"initial": [STATE | {"battery": None}]}),
        "initial[0].battery",
    ),
    (
        "sdict-state-int-keys",
        lambda tmp: schedule_from_dict(PERIODIC_SCHEDULE | {"initial": [{1: 2, (1,): 3}]}),
        "initial[0]",
    ),
    ("sdict-successor-float", lambda tmp: schedule_from_dict(PERIODIC_SCHEDULE | {"successor": [0.0]}), "successor[0]"),
    ("sdict-successor-str", lambda tmp: schedule_from_dict(PERIODIC_SCHEDULE | {"successor": "0"}), "successor"),
    ("sdict-mixed-keys", lambda tmp: schedule_from_dict(HORIZON_SCHEDULE | {1: 2, (1,): 3}), "schedule"),
    ("sdict-format-missing", lambda tmp: schedule_from_dict({"actions": []}), "format"),
    ("sdict-limits-int", lambda tmp: schedule_from_dict(HORIZON_SCHEDULE, 5), "limits"),
    # read_* / write_* / parse_instance
    ("read-instance-none", lambda tmp: read_instance(None), "instance file"),
    ("read-instance-int", lambda tmp: read_instance(0), "instance file"),
    ("read-instance-list", lambda tmp: read_instance(["a.json"]), "instance file"),
    ("read-instance-limits-str", lambda tmp: read_instance(DATA / "good-uniform-2.json", "big"), "limits"),
    ("read-schedule-none", lambda tmp: read_schedule(None), "schedule file"),
    ("parse-instance-none", lambda tmp: parse_instance(None), "instance"),
    ("parse-instance-bytes", lambda tmp: parse_instance(json.dumps(TINY_INSTANCE_DATA).encode()), "instance"),
    ("parse-instance-dict", lambda tmp: parse_instance(TINY_INSTANCE_DATA), "instance"),
    ("parse-instance-limits-none", lambda tmp: parse_instance(json.dumps(TINY_INSTANCE_DATA), None), "limits"),
    ("write-instance-none", lambda tmp: write_instance(tmp / "i.json", None), "instance"),
    ("write-instance-physical", lambda tmp: write_instance(tmp / "i.json", physical_from_dict(PAPER)), "instance"),
    ("write-instance-path-none", lambda tmp: write_instance(None, _instance()), "output file"),
    ("write-instance-path-int", lambda tmp: write_instance(7, _instance()), "output file"),
    ("write-schedule-str", lambda tmp: write_schedule(tmp / "s.json", "idle"), "schedule"),
    ("write-schedule-dict", lambda tmp: write_schedule(tmp / "s.json", HORIZON_SCHEDULE), "schedule"),
    # verify / discretize / Limits
    ("verify-instance-none", lambda tmp: verify(None, _idle()), "instance"),
    ("verify-instance-dict", lambda tmp: verify(TINY_INSTANCE_DATA, _idle()), "instance"),
    ("verify-schedule-none", lambda tmp: verify(_instance(), None), "schedule"),
    ("verify-schedule-dict", lambda tmp: verify(_instance(), HORIZON_SCHEDULE), "schedule"),
    ("discretize-none", lambda tmp: discretize(None), "physical"),
    ("discretize-slotted", lambda tmp: discretize(_instance()), "physical"),
    ("discretize-dict", lambda tmp: discretize(PAPER), "physical"),
    ("discretize-limits-int", lambda tmp: discretize(physical_from_dict(PAPER), 5), "limits"),
    ("limits-none", lambda tmp: Limits(max_file_bytes=None), "limits.max_file_bytes"),
    ("limits-float", lambda tmp: Limits(max_slots=1.5), "limits.max_slots"),
    ("limits-str", lambda tmp: Limits(max_cells="9"), "limits.max_cells"),
    ("limits-bool", lambda tmp: Limits(max_subareas=True), "limits.max_subareas"),
]


def test_the_table_is_large_and_its_ids_unique():
    ids = [row[0] for row in BAD_CALLS]
    assert len(ids) >= 40 and len(set(ids)) == len(ids)


@pytest.mark.parametrize(("call", "field"), [row[1:] for row in BAD_CALLS], ids=[row[0] for row in BAD_CALLS])
def test_a_wrong_type_raises_input_error_naming_the_field(tmp_path, call, field):
    try:
        call(tmp_path)
    except InputError as exc:
        assert exc.field == field or exc.field.startswith(f"{field}["), str(exc)
        assert str(exc).startswith(f"{exc.field}: ")
    else:
        pytest.fail("no InputError")
    assert list(tmp_path.iterdir()) == []  # nothing written


# Calls of the Python API with values no JSON file holds, which must keep working.
GOOD_CALLS: list[tuple[str, Callable[[], Any]]] = [
    ("numpy-integers", lambda: _slotted(subareas=np.int64(2), horizon=np.int32(6), charge_slots=np.uint8(1))),
    ("numpy-float-battery", lambda: _slotted(battery=np.float32(5.0))),
    ("tuple-energies", lambda: _slotted(cover_energy=(0, 1, 1), move_energy=((0, 1, 1),) * 3)),
    ("int-arrays", lambda: _slotted(cover_energy=np.array([0, 1, 1]), move_energy=np.ones((3, 3), np.int64))),
    ("schedule-lists", lambda: Schedule([[0] * 7], [[0] * 7], [[0] * 7])),
    ("schedule-empty", lambda: Schedule(np.zeros((0, 7)), np.zeros((0, 7)), np.zeros((0, 7)))),
    ("schedule-list-successor", lambda: _schedule(mode="periodic", initial=[UavState(0, 5.0)], successor=[0])),
    ("state-numpy", lambda: UavState(np.int64(0), np.float64(5.0), np.int32(0))),
]


@pytest.mark.parametrize("call", [row[1] for row in GOOD_CALLS], ids=[row[0] for row in GOOD_CALLS])
def test_python_values_beyond_json_are_accepted(call):
    assert call() is not None


def test_numpy_integers_are_stored_as_ints():
    inst = _slotted(subareas=np.int64(2), horizon=np.int32(6))
    assert type(inst.subareas) is int and type(inst.horizon) is int
    assert _schedule(mode="periodic", initial=[UavState(0, 5.0)], successor=[np.int64(0)]).successor == (0,)


def test_schedule_refuses_an_index_beyond_int32_instead_of_wrapping():
    with pytest.raises(InputError) as err:
        _schedule(src=np.full((1, 7), 2**40, dtype=np.int64))
    assert err.value.field == "src[0][0]" and err.value.value == 2**40
    assert "must be an integer in -2,147,483,648..2,147,483,647" in str(err.value)


# -- a missing value prints no "(got ...)" -------------------------------------------


def test_a_missing_value_prints_no_got():
    assert str(InputError("battery", MISSING, "is required")) == "battery: is required"
    assert str(InputError("battery", None, "must be a number")) == "battery: must be a number (got None)"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: instance_from_dict({k: v for k, v in TINY_INSTANCE_DATA.items() if k != "battery"}),
            "battery: is required",
        ),
        (lambda: physical_from_dict({k: v for k, v in PAPER.items() if k != "slot_min"}), "slot_min: is required"),
        (lambda: physical_from_dict({k: v for k, v in PAPER.items() if k != "grid"}), "grid: give exactly one of"),
        (lambda: schedule_from_dict({"actions": []}), "format: is required"),
        (lambda: schedule_from_dict({"format": "uavmilp-schedule/1"}), "actions: is required"),
        (
            lambda: schedule_from_dict(PERIODIC_SCHEDULE | {"initial": [{"battery": 5}]}),
            "initial[0].location: is required",
        ),
        (
            lambda: schedule_from_dict({k: v for k, v in PERIODIC_SCHEDULE.items() if k != "successor"}),
            "successor: is required",
        ),
    ],
)
def test_a_missing_key_is_required_not_none(call, message):
    with pytest.raises(InputError) as err:
        call()
    assert str(err.value).startswith(message)
    assert err.value.value is MISSING and "(got" not in str(err.value)


def test_input_error_survives_pickling():
    # the sweep's worker processes send errors back pickled
    for value in (MISSING, 5, "x"):
        again = pickle.loads(pickle.dumps(InputError("battery", value, "must be > 0")))
        assert (again.field, again.value, again.why, str(again)) == (
            "battery",
            value,
            "must be > 0",
            str(InputError("battery", value, "must be > 0")),
        )


# -- random JSON-like garbage: only InputError comes out -----------------------------

_SCALARS = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8)
_JSON = st.recursive(
    _SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12,
)


def _garbled(base: dict[str, Any]) -> st.SearchStrategy[Any]:
    """A valid mapping with some values replaced by garbage, keys dropped or added; or plain garbage."""
    keys = sorted(base)
    replaced = st.dictionaries(st.sampled_from(keys), _JSON, max_size=4).map(lambda bad: base | bad)
    dropped = st.sets(st.sampled_from(keys), max_size=3).map(
        lambda gone: {k: v for k, v in base.items() if k not in gone}
    )
    extra = st.dictionaries(st.text(max_size=6), _JSON, max_size=2).map(lambda more: more | base)
    return replaced | dropped | extra | _JSON


@pytest.mark.parametrize(
    ("parse", "base"),
    [
        (instance_from_dict, TINY_INSTANCE_DATA),
        (physical_from_dict, PAPER),
        (physical_from_dict, POINTS | {"radio": {"alpha": 9.61, "cell_radius_m": 50}}),
        (schedule_from_dict, HORIZON_SCHEDULE),
        (schedule_from_dict, PERIODIC_SCHEDULE),
    ],
    ids=["slotted", "physical-grid", "physical-points", "schedule", "schedule-periodic"],
)
def test_garbage_raises_only_input_error(parse, base):
    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(_garbled(base))
    def check(data: Any) -> None:
        try:
            parse(data)
        except InputError as exc:
            assert exc.field and str(exc).startswith(exc.field)

    check()
