from __future__ import annotations

import codecs
import contextlib
import json
import os
import stat
import threading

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


# -- anything but a regular file is refused before it is opened ----------------------

GUARD_SECONDS = 10.0  # a call still running after this has hung (opening a FIFO blocks)


def _returns_promptly(call):
    """Run ``call`` in a thread; fail (instead of hanging the suite) when it does not return in time."""
    outcome: dict[str, object] = {}

    def run() -> None:
        try:
            outcome["value"] = call()
        except BaseException as exc:  # handed to the test thread
            outcome["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(GUARD_SECONDS)
    if thread.is_alive():
        pytest.fail(f"the call did not return within {GUARD_SECONDS:g} s")
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome.get("value")


@pytest.fixture
def fifo(tmp_path):
    """A FIFO nobody writes to; on teardown, a writer end is opened once so that a
    reader stuck in open() (a regression) is released."""
    path = tmp_path / "fifo.json"
    os.mkfifo(path)
    yield path
    with contextlib.suppress(OSError):  # ENXIO: no reader waiting, nothing to release
        os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))


@pytest.mark.parametrize("read", [read_instance, read_schedule])
def test_a_fifo_is_refused_without_opening_it(fifo, read):
    with pytest.raises(InputError) as err:
        _returns_promptly(lambda: read(fifo))
    assert err.value.field in ("instance file", "schedule file") and err.value.value == str(fifo)
    assert "cannot be read: it is a FIFO, not a regular file" in str(err.value)


def test_check_regular_file(tmp_path, fifo):
    good = tmp_path / "good.json"
    good.write_text("{}", encoding="utf-8")
    link = tmp_path / "link.json"
    link.symlink_to(good)
    assert uio.check_regular_file(good, "sweep config") == good
    assert uio.check_regular_file(str(link), "sweep config") == link  # a link to a regular file is one
    for path, why in [
        (fifo, "it is a FIFO"),
        (tmp_path, "it is a directory"),
        (tmp_path / "gone.json", "No such file or directory"),
        (tmp_path / "good.json" / "x", "Not a directory"),
        (str(tmp_path / "nul\x00.json"), "cannot be read"),
    ]:
        with pytest.raises(InputError, match="cannot be read") as err:
            uio.check_regular_file(path, "sweep config")
        assert err.value.field == "sweep config" and why in str(err.value)
    if os.path.exists("/dev/null"):
        with pytest.raises(InputError, match="it is a character device"):
            uio.check_regular_file("/dev/null", "results file")


@pytest.mark.parametrize(
    "argv",
    [
        ["show", "{fifo}"],
        ["verify", "{fifo}", "{schedule}"],
        ["verify", "{instance}", "{fifo}"],
        ["solve", "{fifo}"],
        ["solve", "{instance}", "--method", "milp", "--warm-start", "{fifo}"],
        ["discretize", "{fifo}", "-o", "{out}"],
    ],
    ids=["show", "verify-instance", "verify-schedule", "solve", "solve-warm-start", "discretize"],
)
def test_every_command_refuses_a_fifo_promptly(tmp_path, fifo, capsys, argv):
    from uavmilp import cli

    instance = tmp_path / "tiny.json"
    instance.write_text(json.dumps(GOOD), encoding="utf-8")
    schedule = tmp_path / "schedule.json"
    schedule.write_text(json.dumps({"format": "uavmilp-schedule/1", "actions": [["idle"] * 7]}), encoding="utf-8")
    out = tmp_path / "out.json"
    args = [a.format(fifo=fifo, instance=instance, schedule=schedule, out=out) for a in argv]
    assert _returns_promptly(lambda: cli.main(args)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(fifo) in err[0] and "not a regular file" in err[0], err
    assert not out.exists()
