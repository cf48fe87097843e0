"""InputError names the field and the value, briefly, whatever the value."""

from __future__ import annotations

import time

from uavmilp import InputError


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
