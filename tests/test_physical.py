from __future__ import annotations

import dataclasses
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavmilp import InputError, PhysicalInstance, discretize, physical_from_dict, read_instance
from uavmilp.io import parse_instance
from uavmilp.limits import DEFAULT_LIMITS, Limits
from uavmilp.physical import RADIO_RANGES, RANGES, Radio, slots_for, slotted_horizon


@pytest.fixture
def paper(paper_path) -> dict:
    return json.loads(paper_path.read_text(encoding="utf-8"))


def _refused(data: dict) -> InputError:
    with pytest.raises(InputError) as err:
        physical_from_dict(data)
    return err.value


TOP_LEVEL = sorted(k for k in RANGES if k != "cell_radius_m")


@pytest.mark.parametrize("key", TOP_LEVEL)
def test_each_field_outside_its_range_is_refused(paper, key):
    lo, hi = RANGES[key]
    assert _refused(paper | {key: hi * 2 + 1}).field == key
    if lo > 0:
        assert _refused(paper | {key: lo / 2}).field == key
    assert _refused(paper | {key: -1}).field == key
    unlimited = Limits(max_slots=2**62, max_cells=2**62)
    assert physical_from_dict(paper | {key: hi}, unlimited) is not None  # the ends are inclusive


@pytest.mark.parametrize("key", sorted(RADIO_RANGES))
def test_each_radio_field_outside_its_range_is_refused(paper, key):
    lo, hi = RADIO_RANGES[key]
    field = f"radio.{key}"
    assert _refused(paper | {"radio": {key: hi + abs(hi) + 1}}).field == field
    assert _refused(paper | {"radio": {key: lo - abs(lo) - 1}}).field == field
    with pytest.raises(InputError, match=field):
        Radio(**{key: hi * 10 + 1})


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"battery_wh": True}, "battery_wh"),
        ({"battery_wh": "880"}, "battery_wh"),
        ({"battery_wh": 10**400}, "battery_wh"),
        ({"battery_wh": float("nan")}, "battery_wh"),
        ({"grid": {"rows": 2.0, "cols": 2, "width_m": 10, "height_m": 10}}, "grid.rows"),
        ({"grid": {"rows": True, "cols": 2, "width_m": 10, "height_m": 10}}, "grid.rows"),
        ({"grid": {"rows": 2, "cols": 2, "width_m": 0, "height_m": 10}}, "grid.width_m"),
        ({"station_m": [0, 10**400]}, "station_m[1]"),
        ({"station_m": [0, 1e8]}, "station_m[1]"),
        ({"name": "a\tb"}, "name"),
        ({"name": "x" * 300}, "name"),
        ({"mode": ["periodic"]}, "mode"),
        ({"radio": {"cell_radius_m": -1}}, "radio.cell_radius_m"),
    ],
)
def test_types_and_values_are_checked_before_use(paper, change, field):
    assert _refused(paper | change).field == field


def test_altitude_and_radius_zero_is_refused_by_the_altitude(paper):
    err = _refused(paper | {"radio": {"altitude_m": 0, "cell_radius_m": 0}})
    assert err.field == "radio.altitude_m"
    ok = physical_from_dict(paper | {"radio": {"altitude_m": 100, "cell_radius_m": 0}})
    assert math.isfinite(ok.transmit_power_w)


def test_the_paper_instance_is_unchanged(paper_path):
    phys = read_instance(paper_path)
    assert isinstance(phys, PhysicalInstance)
    assert phys.subareas == 16 and phys.battery_wh == 880.0 and phys.radio == Radio()
    assert phys.hover_power_w == pytest.approx(710.48, abs=0.01)


def test_size_guard_refuses_large_grids_before_building_them(paper):
    big = paper | {"grid": {"rows": 100_000, "cols": 100_000, "width_m": 1000, "height_m": 1000}}
    err = _refused(big)
    assert err.field == "grid" and err.value == "100000 x 100000" and "Limits.max_subareas" in err.why
    side = paper | {"grid": {"rows": 50, "cols": 50, "width_m": 1000, "height_m": 1000}}
    assert _refused(side).field == "grid"
    assert physical_from_dict(side, Limits(max_subareas=2500)).subareas == 2500


def test_size_guard_counts_subarea_lists(paper):
    pts = paper.copy()
    del pts["grid"]
    pts["subareas_m"] = [[1, 1]] * (DEFAULT_LIMITS.max_subareas + 1)
    assert _refused(pts).field == "subareas_m"


def test_size_guard_names_the_minutes(paper):
    err = _refused(paper | {"duration_min": 1e7})
    assert err.field == "duration_min" and err.value == 1e7
    assert "4,000,002 slots" in err.why and "Limits.max_slots" in err.why
    err = _refused(paper | {"charge_min": 1e8, "duration_min": 60})
    assert err.field == "charge_min" and err.value == 1e8
    periodic = paper | {"duration_min": 50_000, "mode": "periodic"}  # 20,000 slots, 14 periods simulated
    assert physical_from_dict(paper | {"duration_min": 50_000}).mode == "horizon"
    err = _refused(periodic)
    assert err.field == "duration_min" and "14 periods" in err.why
    assert physical_from_dict(periodic, Limits(max_slots=10**6)).mode == "periodic"


def test_slot_counts():
    assert slots_for(5.0, 2.5) == 2 and slots_for(5.1, 2.5) == 3 and slots_for(0.0, 2.5) == 0
    assert slotted_horizon(480, 2.5, "horizon") == 193
    assert slotted_horizon(60, 2.5, "periodic") == 24
    assert slotted_horizon(1, 2.5, "periodic") == 2 and slotted_horizon(1, 2.5, "horizon") == 2


def test_api_construction_is_checked_too(paper_path):
    phys = read_instance(paper_path)
    with pytest.raises(InputError, match="vehicle_mass_kg"):
        dataclasses.replace(phys, vehicle_mass_kg=1e300)
    with pytest.raises(InputError, match=r"subareas_m\[1\]\[0\]"):
        dataclasses.replace(phys, centres_m=((0.0, 0.0), (float("inf"), 0.0)))


def _log_uniform(lo: float, hi: float):
    lo_ = max(lo, 1e-9)
    return st.floats(math.log10(lo_), math.log10(hi)).map(lambda e: 10.0**e)


@st.composite
def extreme_physical(draw):
    """Any values within the documented ranges, drawn log-uniformly to reach both ends."""
    values = {k: min(hi, max(lo, draw(_log_uniform(lo, hi)))) for k, (lo, hi) in RANGES.items() if k != "cell_radius_m"}
    radio = {}
    for k, (lo, hi) in RADIO_RANGES.items():
        radio[k] = draw(st.floats(lo, hi)) if lo <= 0 else min(hi, max(lo, draw(_log_uniform(lo, hi))))
    side = draw(_log_uniform(1e-3, 1e7))
    return {
        "format": "uavmilp-physical/1",
        "station_m": [0, 0],
        "grid": {"rows": draw(st.integers(1, 3)), "cols": draw(st.integers(1, 3)), "width_m": side, "height_m": side},
        "radio": radio,
        **values,
    }


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(extreme_physical())
def test_values_in_range_never_crash(data):
    """Within the ranges, reading and discretizing either work or raise InputError: no
    OverflowError, no math domain error, no traceback."""
    try:
        phys = parse_instance(json.dumps(data), Limits(max_slots=2**62, max_cells=2**62))
        assert isinstance(phys, PhysicalInstance)
        assert math.isfinite(phys.cover_power_w) and math.isfinite(phys.travel_power_w)
        discretize(phys)
    except InputError:
        pass
