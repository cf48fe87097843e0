from __future__ import annotations

import json

import numpy as np
import pytest

from uavmilp import InputError, Schedule, schedule_from_dict
from uavmilp.limits import Limits
from uavmilp.schedule import CHARGE, COVER, IDLE, MOVE, format_action, parse_action

HORIZON = {
    "format": "uavmilp-schedule/1",
    "instance": "tiny",
    "actions": [["move:0>1", "cover:1", "move:1>0", "charge", "idle"], ["idle"] * 5],
}
STATE = {"location": 0, "battery": 5, "charge_done": None}
PERIODIC = {
    "format": "uavmilp-schedule/1",
    "instance": "tiny",
    "mode": "periodic",
    "actions": [["idle", "idle"], ["idle", "idle"], ["idle", "idle"]],
    "initial": [STATE, STATE, STATE],
    "successor": [1, 2, 0],
}


@pytest.mark.parametrize(
    ("text", "parsed"),
    [
        ("idle", (IDLE, 0, 0)),
        ("charge", (CHARGE, 0, 0)),
        ("cover:1", (COVER, 1, 0)),
        ("cover:10", (COVER, 10, 0)),
        ("cover:999999999", (COVER, 999_999_999, 0)),
        ("move:0>1", (MOVE, 0, 1)),
        ("move:12>0", (MOVE, 12, 0)),
        ("move:3>20", (MOVE, 3, 20)),
    ],
)
def test_exact_spellings_parse_and_format_back(text, parsed):
    assert parse_action(text, "a") == parsed
    assert format_action(*parsed) == text


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("cover: 1", "must be exactly"),
        (" cover:1", "must be exactly"),
        ("cover:+1", "must be exactly"),
        ("cover:1_0", "must be exactly"),
        ("cover:007", "must be exactly"),  # one spelling: no leading zeros
        ("cover:01", "must be exactly"),
        ("cover:\u0661", "must be exactly"),  # int() takes Arabic-Indic digits
        ("cover:1\n", "must be exactly"),
        ("cover:1000000000", "must be exactly"),  # 10 digits: beyond what int32 surely holds
        ("cover:99999999999", "must be exactly"),
        ("cover:", "must be exactly"),
        ("cover:0", "subarea j >= 1"),
        ("cover:-1", "must be exactly"),
        ("move:0>1 ", "must be exactly"),
        ("move:0 >1", "must be exactly"),
        ("move:1>-0", "must be exactly"),
        ("move:00>1", "must be exactly"),
        ("move:0>", "must be exactly"),
        ("move:0>1>2", "must be exactly"),
        ("move:0>0", "two different locations"),
        ("move:7>7", "two different locations"),
        ("Idle", "must be exactly"),
        ("idle ", "must be exactly"),
        ("", "must be exactly"),
    ],
)
def test_other_spellings_are_bad_input(text, why):
    with pytest.raises(InputError) as err:
        parse_action(text, "actions[0][3]")
    assert err.value.field == "actions[0][3]" and err.value.value == text
    assert why in err.value.why


@pytest.mark.parametrize("value", [1, None, ["cover:1"], {"cover": 1}, True])
def test_an_action_must_be_a_string(value):
    with pytest.raises(InputError, match="must be a string"):
        parse_action(value, "actions[0][0]")


def test_schedule_round_trips_and_repeated_actions_share_one_parse():
    s = schedule_from_dict(HORIZON)
    assert s.kind.tolist() == [[MOVE, COVER, MOVE, CHARGE, IDLE], [IDLE] * 5]
    assert s.src[0].tolist() == [0, 1, 1, 0, 0] and s.dst[0].tolist() == [1, 0, 0, 0, 0]
    again = schedule_from_dict(json.loads(json.dumps(s.to_dict())))
    for a, b in ((s.kind, again.kind), (s.src, again.src), (s.dst, again.dst)):
        assert np.array_equal(a, b)
    assert again.kind.dtype == np.int8 and again.src.dtype == np.int32


def test_the_bad_action_is_located():
    data = json.loads(json.dumps(HORIZON))
    data["actions"][1][4] = "cover:1_0"
    with pytest.raises(InputError) as err:
        schedule_from_dict(data)
    assert err.value.field == "actions[1][4]"


def test_empty_schedule():
    s = schedule_from_dict({"format": "uavmilp-schedule/1", "actions": []})
    assert isinstance(s, Schedule) and s.rows == 0


@pytest.mark.parametrize(
    ("successor", "field"),
    [
        ([False, True, 2], "successor[0]"),
        ([0, "a", 2], "successor[1]"),
        ([0, 1, 2.0], "successor[2]"),
        ([0, 1, 3], "successor[2]"),
        ([0, -1, 2], "successor[1]"),
        ([0, 0, 1], "successor"),
        ([0, 1], "successor"),
        ("012", "successor"),
    ],
)
def test_successor_must_be_a_permutation_of_row_indices(successor, field):
    with pytest.raises(InputError) as err:
        schedule_from_dict(PERIODIC | {"successor": successor})
    assert err.value.field == field


def test_periodic_schedule_parses():
    s = schedule_from_dict(PERIODIC)
    assert s.successor == (1, 2, 0) and s.initial is not None and s.initial[0].battery == 5.0


@pytest.mark.parametrize(
    ("state", "field"),
    [
        ({"location": True, "battery": 5, "charge_done": None}, "initial[1].location"),
        ({"location": 10**20, "battery": 5, "charge_done": None}, "initial[1].location"),
        ({"location": 0, "battery": 10**400, "charge_done": None}, "initial[1].battery"),
        ({"location": 0, "battery": float("inf"), "charge_done": None}, "initial[1].battery"),
        ({"location": 0, "battery": "-1", "charge_done": None}, "initial[1].battery"),
        ({"location": 0, "battery": 5, "charge_done": 1.0}, "initial[1].charge_done"),
        ({"location": 0, "battery": 5, "charge_done": False}, "initial[1].charge_done"),
        ({"location": 0, "battery": 5, "spare": 1}, "initial[1]"),
    ],
)
def test_initial_states_are_checked(state, field):
    with pytest.raises(InputError) as err:
        schedule_from_dict(PERIODIC | {"initial": [STATE, state, STATE]})
    assert err.value.field == field


def test_instance_name_is_printable():
    with pytest.raises(InputError) as err:
        schedule_from_dict(HORIZON | {"instance": "a\x1b[2Jb"})
    assert err.value.field == "instance"
    assert schedule_from_dict(HORIZON | {"instance": ""}).instance == ""


def test_size_limits_refuse_before_parsing_actions():
    # The bad action would be reported if the actions were parsed; the size comes first.
    data = {"format": "uavmilp-schedule/1", "actions": [["cover:0"] * 10] * 10}
    with pytest.raises(InputError, match=r"Limits\.max_cells"):
        schedule_from_dict(data, Limits(max_cells=99))
    with pytest.raises(InputError, match=r"actions\[0\]\[0\]"):
        schedule_from_dict(data, Limits(max_cells=100))
