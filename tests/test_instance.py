from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmilp import InputError, SlottedInstance, discretize, instance_from_dict, read_instance, solve, uniform_instance
from uavmilp.io import parse_instance
from uavmilp.limits import DEFAULT_LIMITS, Limits, check_size, estimate_size

from .fixtures import TINY_INSTANCE_DATA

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


# -- hostile values and the size guard (docs/limits.md) ----------------------------

GOOD = TINY_INSTANCE_DATA


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"horizon": 5.0}, "horizon"),
        ({"subareas": True}, "subareas"),
        ({"charge_slots": False}, "charge_slots"),
        ({"max_uavs": 3.0}, "max_uavs"),
        ({"max_uavs": 2**31}, "max_uavs"),
        ({"horizon": 10**30}, "horizon"),
        ({"battery": True}, "battery"),
        ({"battery": 10**400}, "battery"),
        ({"battery": 1e16}, "battery"),
        ({"battery": 1e-310}, "battery"),  # below float64's normal range
        ({"cover_energy": [1, True]}, "cover_energy[2]"),
        ({"cover_energy": [1, "2"]}, "cover_energy[2]"),
        ({"cover_energy": [10**400, 1]}, "cover_energy[1]"),
        ({"cover_energy": [1, 1e-16]}, "cover_energy[2]"),  # below 1e-15 of the battery
        ({"cover_energy": 1e-300}, "cover_energy[1]"),
        ({"move_energy": [[0, 1, 1], [1, 0, None], [1, 1, 0]]}, "move_energy[1][2]"),
        ({"move_energy": [[0, 1, 1], [1, 0, 1e20], [1, 1, 0]]}, "move_energy[1][2]"),
        ({"move_energy": [[0, 1, 1], [1, 0, 1e-16], [1, 1, 0]]}, "move_energy[1][2]"),
        ({"move_energy": 10**400}, "move_energy"),
        ({"mode": ["horizon"]}, "mode"),
        ({"name": ""}, "name"),
        ({"name": "\ud800"}, "name"),
        ({"name": "a\x00b"}, "name"),
        ({"battery": 1e12, "cover_energy": 1e-6}, "cover_energy[1]"),  # 1e18 slots on one charge
    ],
)
def test_hostile_values_name_their_field(change, field):
    with pytest.raises(InputError) as err:
        instance_from_dict(GOOD | change)
    assert err.value.field == field


def test_ints_are_accepted_where_numbers_are_and_zero_moves_too():
    inst = instance_from_dict(GOOD | {"battery": 5, "move_energy": [[0, 0, 1], [0.0, 0, 2], [1, 2, 0]]})
    assert inst.battery == 5.0 and inst.move[0, 1] == 0.0 and inst.move[1, 2] == 2.0


def test_limits_must_be_positive_integers():
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InputError, match=r"limits\.max_cells"):
            Limits(max_cells=bad)


def test_size_guard_refuses_before_building_and_can_be_raised():
    long = GOOD | {"horizon": 300_000}
    with pytest.raises(InputError) as err:
        instance_from_dict(long)
    assert err.value.field == "horizon" and "Limits.max_slots" in err.value.why and "300,001 slots" in err.value.why
    assert instance_from_dict(long, Limits(max_slots=400_000)).horizon == 300_000
    with pytest.raises(InputError) as err:
        instance_from_dict(GOOD | {"subareas": 2001})  # refused before the 2002 x 2002 matrix exists
    assert err.value.field == "subareas" and "Limits.max_subareas" in err.value.why
    with pytest.raises(InputError) as err:
        instance_from_dict(GOOD | {"horizon": 8, "charge_slots": 10**9})
    assert err.value.field == "charge_slots"


def test_periodic_instances_count_fourteen_periods():
    p = GOOD | {"mode": "periodic", "horizon": 15_000}  # 210,002 slots simulated
    with pytest.raises(InputError, match="14 periods") as err:
        instance_from_dict(p)
    assert err.value.field == "horizon"
    assert instance_from_dict(GOOD | {"horizon": 15_000}).horizon == 15_000  # horizon mode: 15,001 slots


def test_estimate_bounds_the_rows_the_heuristics_use():
    inst = uniform_instance(2, 200, 10, 1, 1, 50)
    est = estimate_size(inst)
    # D = 10 - 2 = 8 slots per sortie: 1 + ceil(52 / 8) = 8 rows per subarea
    assert est.rows == 16 and est.cells == 16 * 201 and est.timeline_slots == 251
    for method in ("sm", "cle", "spares"):
        assert solve(inst, method).schedule.rows <= est.rows


def test_cells_guard_names_the_horizon_or_the_battery():
    wide = GOOD | {"subareas": 2000, "horizon": 100_000, "battery": 3, "charge_slots": 0}
    with pytest.raises(InputError) as err:
        instance_from_dict(wide)
    assert err.value.field == "horizon" and "Limits.max_cells" in err.value.why
    table = GOOD | {"battery": 1e6, "cover_energy": [1, 2], "horizon": 1000}
    with pytest.raises(InputError) as err:
        instance_from_dict(table)
    assert err.value.field == "battery" and "spares heuristic" in err.value.why
    assert instance_from_dict(GOOD | {"battery": 1e6, "horizon": 1000}).battery == 1e6  # equal dwells: no table
    roomy = Limits(max_cells=2 * 10**9)
    assert check_size(instance_from_dict(table, roomy), roomy).cells > 10**9


def test_api_instances_meet_the_hard_limits():
    with pytest.raises(InputError, match="battery"):
        uniform_instance(1, 5, 1e300)
    with pytest.raises(InputError, match="cover_energy"):
        uniform_instance(1, 5, 3, cover_energy=10**400)
    with pytest.raises(InputError, match="horizon"):
        uniform_instance(1, 2**31, 3)
    # the policy guard does not apply to instances built in Python
    assert uniform_instance(1, 10**6, 3).horizon == 10**6


_JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**40), 10**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=4),
    st.lists(st.integers(-3, 3), max_size=4),
    st.lists(st.lists(st.floats(-1, 3), max_size=4), max_size=4),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from([*sorted(GOOD), "mode", "max_uavs"]), _JUNK)
def test_any_value_is_accepted_or_refused_cleanly(key, value):
    """Parsing never raises anything but InputError, whatever a field holds."""
    try:
        inst = instance_from_dict(GOOD | {key: value})
    except InputError as exc:
        assert exc.field.split("[")[0] in (key, "battery")
        return
    assert estimate_size(inst).cells <= DEFAULT_LIMITS.max_cells


def test_every_shipped_instance_is_within_the_default_limits(data_dir, paper_path):
    files = sorted(paper_path.parent.glob("**/*.json")) + sorted(data_dir.glob("good-*.json"))
    assert len(files) >= 17
    for path in files:
        inst = read_instance(path)
        slotted = inst if isinstance(inst, SlottedInstance) else discretize(inst)
        assert check_size(slotted).cells <= DEFAULT_LIMITS.max_cells


# -- the lower end of the energy range is inclusive (docs/limits.md) ------------------

ABOVE_SLACK = 2.0**-47  # relative: past the rounding slack (2**-50) that the boundary allows


@pytest.mark.parametrize("battery", [6, 1, 3, 7, 0.1, 880.0, 1e15, 1e-290])
def test_battery_over_cover_of_exactly_1e15_is_accepted(battery):
    # the documented maximum MAX_COVER_SLOTS = ENERGY_REL_MIN^-1 = 1e15, written either way round
    for cover in {battery * 1e-15, battery / 1e15}:
        inst = uniform_instance(1, 3, battery, cover, 0)
        assert inst.cover[1] == cover
        above = uniform_instance(1, 3, battery, cover * (1 + ABOVE_SLACK), 0)  # just inside: more energy
        assert above.cover[1] > cover
        with pytest.raises(InputError) as err:  # just past: a charge would cover more than 1e15 slots
            uniform_instance(1, 3, battery, cover * (1 - ABOVE_SLACK), 0)
        assert err.value.field == "cover_energy[1]"


def test_the_issue_example_6e_15_is_accepted_and_just_below_refused_with_a_consistent_message():
    assert uniform_instance(1, 3, 6, 6e-15, 0).cover[1] == 6e-15
    assert instance_from_dict(TINY_INSTANCE_DATA | {"battery": 6, "cover_energy": 6e-15, "move_energy": 0}) is not None
    with pytest.raises(InputError) as err:
        uniform_instance(1, 3, 6, 5e-15, 0)
    text = str(err.value)
    assert text.startswith("cover_energy[1]: must be at least 1e-15 of the battery, 6e-15:")
    assert "battery / cover_energy[1] = 1.2e+15" in text and text.endswith("(got 5e-15)")
    with pytest.raises(InputError) as err:  # a hair below: the ratio is shown with all its digits
        uniform_instance(1, 3, 6, 6e-15 * (1 - ABOVE_SLACK), 0)
    assert "= 1000000000000007" in str(err.value)


def test_move_energy_boundary_is_inclusive_too():
    assert uniform_instance(1, 3, 6, 1, 6e-15).move[0, 1] == 6e-15
    with pytest.raises(InputError, match=r"^move_energy\[0\]\[1\]: must be 0 or at least 1e-15 of the battery"):
        uniform_instance(1, 3, 6, 1, 6e-15 * (1 - ABOVE_SLACK))


def test_upper_energy_boundary_is_inclusive():
    assert uniform_instance(1, 3, 1e15, 1e15, 1e15).cover[1] == 1e15
    with pytest.raises(InputError, match=r"^battery: must be <= 1e\+15"):
        uniform_instance(1, 3, 1e15 * (1 + 2**-52), 1, 1)


# -- messages say the rule they check -------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"battery": -5}, "battery: must be > 0 (got -5)"),  # was "must be >= 0", the rule is > 0
        ({"battery": 0}, "battery: must be > 0 (got 0)"),
        ({"battery": 1e-301}, "battery: must be >= 1e-300 (got 1e-301)"),
        ({"cover_energy": -1}, "cover_energy: must be > 0 (got -1)"),  # was "must be >= 0"
        ({"cover_energy": 0}, "cover_energy: must be > 0 (got 0)"),
        ({"cover_energy": [1, -1]}, "cover_energy[2]: must be > 0 (got -1.0)"),  # was "must be >= 0"
        ({"move_energy": -1}, "move_energy: must be >= 0 (got -1)"),
        ({"colour": "red"}, "colour: is not a known key (docs/formats.md lists the keys) (got 'red')"),
        ({"horizon": 1}, "horizon: must be >= 2 (got 1)"),
    ],
)
def test_each_message_states_the_rule_it_checks(changes, message):
    with pytest.raises(InputError) as err:
        instance_from_dict(TINY_INSTANCE_DATA | changes)
    assert str(err.value) == message


def test_a_cover_energy_that_is_not_positive_never_says_0_is_allowed():
    for bad in (0, -1):
        with pytest.raises(InputError) as err:
            SlottedInstance(
                subareas=1, horizon=3, battery=5, cover_energy=(0, bad), move_energy=np.ones((2, 2)), charge_slots=0
            )
        assert err.value.why == "must be > 0"


def test_the_boundary_file_is_read_shown_and_solved(data_dir, capsys):
    from uavmilp import cli

    inst = read_instance(data_dir / "good-cover-boundary.json")
    assert inst.battery / inst.cover[1] == 1e15
    assert cli.main(["show", str(data_dir / "good-cover-boundary.json")]) == 0
    assert solve(inst, "cle").report.ok
