from __future__ import annotations

import codecs
import json
import os
import stat

import pytest

from uavmilp import InputError, read_instance, uniform_instance
from uavmilp import io as uio
from uavmilp.io import check_writable, parse_instance, parse_json, read_schedule, read_text, write_atomic
from uavmilp.limits import Limits

from .fixtures import TINY_INSTANCE_DATA

GOOD = TINY_INSTANCE_DATA


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def umask():
    """Set a umask for one test and restore the old one."""
    old = os.umask(0o022)
    os.umask(old)

    def set_(mask: int) -> None:
        os.umask(mask)

    yield set_
    os.umask(old)


# -- reading -------------------------------------------------------------------


def test_utf8_with_and_without_bom_is_read(tmp_path):
    text = json.dumps(GOOD | {"name": "Zürich"}, ensure_ascii=False)
    plain, bom = tmp_path / "plain.json", tmp_path / "bom.json"
    plain.write_bytes(text.encode("utf-8"))
    bom.write_bytes(codecs.BOM_UTF8 + text.encode("utf-8"))
    assert read_instance(plain).name == read_instance(bom).name == "Zürich"


@pytest.mark.parametrize(
    ("data", "why"),
    [
        (json.dumps(GOOD | {"name": "Zürich"}, ensure_ascii=False).encode("latin-1"), "not UTF-8 text (byte 0xfc"),
        (json.dumps(GOOD).encode("utf-16"), "UTF-16"),
        (json.dumps(GOOD).encode("utf-16-be"), "NUL byte"),  # no byte order mark
        (json.dumps(GOOD).encode("utf-32"), "UTF-32"),
    ],
)
def test_text_that_is_not_utf8_names_the_file(tmp_path, data, why):
    path = tmp_path / "i.json"
    path.write_bytes(data)
    with pytest.raises(InputError) as err:
        read_instance(path)
    assert err.value.field == "instance file"
    assert err.value.value == str(path)
    assert why in err.value.why


def test_file_size_limit_reads_no_more_than_the_limit(tmp_path):
    text = json.dumps(GOOD)
    path = tmp_path / "i.json"
    path.write_text(text, encoding="utf-8")
    size = len(text.encode())
    assert read_text(path, "instance file", Limits(max_file_bytes=size)) == text
    with pytest.raises(InputError, match="larger than the limit of") as err:
        read_text(path, "instance file", Limits(max_file_bytes=size - 1))
    assert err.value.field == "instance file"


def test_unreadable_path_names_the_file(tmp_path):
    with pytest.raises(InputError, match="cannot be read") as err:
        read_instance(tmp_path)  # a directory
    assert err.value.field == "instance file"


def test_duplicate_keys_are_bad_input_at_every_level():
    with pytest.raises(InputError) as err:
        parse_json('{"a": 1, "b": {"c": 1, "c": 2}}', "instance")
    assert err.value.field == "c" and err.value.value == 2 and "duplicate key" in err.value.why
    with pytest.raises(InputError) as err:
        parse_instance(json.dumps(GOOD)[:-1] + ', "horizon": 7}')
    assert err.value.field == "horizon"


def test_deep_nesting_and_huge_integer_literals_are_bad_json():
    with pytest.raises(InputError, match="nested too deeply") as err:
        parse_json("[" * 100_000 + "]" * 100_000, "schedule")
    assert err.value.field == "schedule"
    with pytest.raises(InputError, match="4300 digits") as err:
        parse_json("9" * 5000, "instance")
    assert err.value.field == "instance"
    assert parse_json("[[[[1]]]]", "instance") == [[[[1]]]]


def test_big_integers_within_python_limits_are_refused_by_range():
    text = json.dumps(GOOD).replace('"battery": 5', '"battery": ' + "9" * 4000)
    with pytest.raises(InputError, match="must be <= 1e") as err:
        parse_instance(text)
    assert err.value.field == "battery"


def test_limits_reach_the_schedule_reader(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"format": "uavmilp-schedule/1", "actions": [["idle"] * 5] * 4}), encoding="utf-8")
    assert read_schedule(path).rows == 4
    with pytest.raises(InputError, match=r"Limits\.max_cells") as err:
        read_schedule(path, Limits(max_cells=19))
    assert err.value.field == "actions"
    with pytest.raises(InputError, match=r"Limits\.max_slots"):
        read_schedule(path, Limits(max_slots=4))


# -- writing -------------------------------------------------------------------


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_new_files_honour_the_umask(tmp_path, umask, mask):
    umask(mask)
    target = tmp_path / "out.json"
    write_atomic(target, "{}\n")
    assert _mode(target) == 0o666 & ~mask
    # exactly what open() gives a new file
    with open(tmp_path / "plain.json", "w") as fh:
        fh.write("{}")
    assert _mode(target) == _mode(tmp_path / "plain.json")


def test_a_replaced_file_keeps_its_permissions(tmp_path, umask):
    umask(0o022)
    target = tmp_path / "out.json"
    target.write_text("old")
    target.chmod(0o640)
    write_atomic(target, "new")
    assert target.read_text() == "new" and _mode(target) == 0o640


def test_missing_directory_names_the_path_and_leaves_nothing(tmp_path):
    target = tmp_path / "nope" / "s.json"
    with pytest.raises(InputError) as err:
        write_atomic(target, "{}", "--schedule-out")
    assert err.value.field == "--schedule-out"
    assert err.value.value == str(target)
    assert "does not exist" in err.value.why and ".s.json." not in str(err.value)
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "s.json"
    target.write_text("old")

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(uio.os, "replace", broken_replace)
    with pytest.raises(InputError, match="No space left on device") as err:
        write_atomic(target, "new")
    assert err.value.value == str(target)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


def test_writing_onto_a_directory_is_refused(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(InputError, match="it is a directory"):
        write_atomic(tmp_path / "d", "{}")
    assert [p.name for p in tmp_path.iterdir()] == ["d"]


def test_check_writable(tmp_path):
    assert check_writable(tmp_path / "ok.json") == tmp_path / "ok.json"
    assert not (tmp_path / "ok.json").exists()  # checking writes nothing
    (tmp_path / "file").write_text("x")
    cases = {
        tmp_path / "missing" / "a.json": "does not exist",
        tmp_path / "file" / "a.json": "is not a directory",
        tmp_path: "it is a directory",
        "": "must be a file path",
    }
    for path, why in cases.items():
        with pytest.raises(InputError, match=why) as err:
            check_writable(path, "-o")
        assert err.value.field == "-o" and err.value.value == str(path)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_check_writable_read_only_directory(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(InputError, match="not writable"):
            check_writable(locked / "a.json")
    finally:
        locked.chmod(0o700)


def test_written_instance_reads_back(tmp_path):
    inst = uniform_instance(3, 10, 8, 1, 2, 1)
    uio.write_instance(tmp_path / "i.json", inst)
    assert read_instance(tmp_path / "i.json") == inst
