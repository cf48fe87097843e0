"""MilpParams validates itself, and the CLI flags come from its fields."""

from __future__ import annotations

import dataclasses
import math

import pytest

from uavmilp import InputError, MilpParams


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_limit_s", 0),
        ("time_limit_s", -5),
        ("time_limit_s", math.nan),
        ("time_limit_s", math.inf),
        ("time_limit_s", True),
        ("gap", 1.0),
        ("gap", -0.1),
        ("threads", 0),
        ("threads", 1.5),
        ("resolution", 0.0),
        ("memory_limit_gb", -1),
        ("force", "yes"),
    ],
)
def test_bad_values_name_the_field(field, value):
    with pytest.raises(InputError) as err:
        MilpParams(**{field: value})
    assert err.value.field == field


def test_every_field_has_a_flag_and_help():
    for f in dataclasses.fields(MilpParams):
        assert f.metadata["flag"].startswith("--") and f.metadata["help"]
    assert MilpParams.flag("time_limit_s") == "--time-limit"


def test_defaults():
    p = MilpParams()
    assert p.formulation == "aggregated" and p.warm_start and p.time_limit_s is None
