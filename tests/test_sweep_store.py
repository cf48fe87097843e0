"""The results file: read and resumed by column name, whole rows only, file-system errors as refusals."""

from __future__ import annotations

import csv
import errno
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from uavmilp import InputError
from uavmilp.cli import main
from uavmilp.provenance import code_state
from uavmilp.sweep import load_config, read_results_file, run_sweep

ROOT = Path(__file__).resolve().parent.parent

V02 = [
    "run_id",
    "sweep",
    "instance",
    "instance_hash",
    "family",
    "param",
    "value",
    "subareas",
    "mode",
    "horizon",
    "method",
    "params",
    "seed",
    "status",
    "uavs",
    "additional_uavs",
    "paper_uavs",
    "paper_additional_uavs",
    "bound",
    "bound_source",
    "continuous_bound",
    "certified",
    "gap_abs",
    "gap_pct",
    "time_s",
    "verified",
    "message",
    "version",
    "code_state",
]
"""The header uavmilp 0.2 wrote (the committed results have it)."""

SMALL = """
name = "small"
output = "out.csv"
methods = ["sm", "cle"]

[[instances]]
family = "line"
n = [2, 3]
horizon = 16
"""
SMALL_TASKS = 4

# 39 runs: more rows than one 4 KiB page holds (a tmpfs of one page for the results fills up mid-sweep).
MANY = """
name = "many"
output = "{output}"
methods = ["sm", "cle", "spares"]
seeds = [0, 1, 2, 3, 4, 5]

[[instances]]
family = "random"
n = [2, 3]
horizon = 20
battery = 12

[[instances]]
family = "line"
n = 2
horizon = 16
"""


def sweep_of(tmp_path: Path, text: str = SMALL):
    (tmp_path / "sweep.toml").write_text(text)
    return load_config(tmp_path / "sweep.toml")


def table(path: Path) -> list[list[str]]:
    with path.open(newline="") as fh:
        return list(csv.reader(fh))


def as_version(path: Path, header: list[str], keep: int) -> None:
    """Rewrite a results file with another version's header (missing cells dropped, new ones empty), ``keep`` rows."""
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))[:keep]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=header, lineterminator="\n", extrasaction="ignore", restval="")
        w.writeheader()
        w.writerows(rows)


def test_a_file_written_by_0_2_resumes_under_its_own_header(tmp_path, capsys):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    as_version(sweep.output, V02, keep=SMALL_TASKS - 1)
    capsys.readouterr()
    assert run_sweep(sweep, progress=False) == 1
    t = table(sweep.output)
    assert t[0] == V02 and len(t) == SMALL_TASKS + 1 and {len(r) for r in t} == {len(V02)}
    assert "no column termination" in capsys.readouterr().err
    assert run_sweep(sweep, progress=False) == 0


@pytest.mark.parametrize("name", ["benchmarks/results/bench.csv", *sorted(
    str(p.relative_to(ROOT)) for p in (ROOT / "benchmarks" / "paper" / "results").glob("*.csv"))])  # fmt: skip
def test_the_committed_results_are_read(tmp_path, name):
    copy = tmp_path / "r.csv"
    shutil.copy(ROOT / name, copy)
    stored = read_results_file(copy)
    assert stored is not None and list(stored.header) == V02 and stored.malformed == 0
    assert len(stored.rows) == len(table(ROOT / name)) - 1 and all(r["termination"] == "" for r in stored.rows)
    assert copy.read_bytes() == (ROOT / name).read_bytes()


def test_unknown_columns_are_read_and_left_empty(tmp_path):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    gone = ("termination", "gap_abs", "message")
    header = ["note", *(c for c in table(sweep.output)[0] if c not in gone), "from_the_future"]
    as_version(sweep.output, header, keep=2)
    assert run_sweep(sweep, progress=False) == SMALL_TASKS - 2
    stored = read_results_file(sweep.output)
    assert stored.header == tuple(header) and len(stored.rows) == SMALL_TASKS and stored.malformed == 0
    assert {r["note"] + r["from_the_future"] + r["termination"] + r["message"] for r in stored.rows} == {""}
    assert run_sweep(sweep, progress=False) == 0


def test_a_file_that_is_no_results_file_is_refused_untouched(tmp_path):
    sweep = sweep_of(tmp_path)
    for text in (b"hello, world", b"a,b\n1,2\n", b"\xff\xfe\n"):
        sweep.output.write_bytes(text)
        with pytest.raises(InputError) as err:
            run_sweep(sweep, progress=False)
        assert err.value.field == "output" and "--fresh" in str(err.value)
        assert sweep.output.read_bytes() == text and not list(tmp_path.glob("out.csv.torn-*"))


def test_a_torn_last_row_is_set_aside_with_a_warning(tmp_path, capsys):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    whole = sweep.output.read_bytes()
    sweep.output.write_bytes(whole + b"0123456789abcdef,small,line")  # a row cut short by a kill
    capsys.readouterr()
    assert run_sweep(sweep, progress=False) == 0
    (torn,) = tmp_path.glob("out.csv.torn-*")
    assert torn.read_bytes() == b"0123456789abcdef,small,line" and sweep.output.read_bytes() == whole
    err = capsys.readouterr().err
    assert "cut short" in err and str(torn) in err and "27 bytes" in err


def test_rows_glued_by_an_older_torn_write_are_made_again(tmp_path, capsys):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    lines = sweep.output.read_text().splitlines(keepends=True)
    glued = lines[1][:40] + lines[2]  # what 0.2 did after a short write: the next row on the torn one
    sweep.output.write_text(lines[0] + glued + "".join(lines[3:]))
    capsys.readouterr()
    assert read_results_file(sweep.output).malformed == 1
    assert run_sweep(sweep, progress=False) == 2
    assert "not one cell per column" in capsys.readouterr().err


def _full_disk_after(monkeypatch, good_writes: int) -> None:
    """os.write succeeds ``good_writes`` times, then writes half of one row and fails with ENOSPC."""
    real, calls = os.write, {"n": 0}

    def write(fd: int, data) -> int:
        calls["n"] += 1
        if calls["n"] <= good_writes:
            return real(fd, data)
        if calls["n"] == good_writes + 1:
            return real(fd, bytes(data[: len(data) // 2]))
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", write)


def test_a_full_disk_rolls_the_row_back_and_says_what_was_kept(tmp_path, monkeypatch, capsys):
    code_state()  # computed before os.write misbehaves
    sweep = sweep_of(tmp_path)
    _full_disk_after(monkeypatch, good_writes=3)  # the header and two rows
    with pytest.raises(InputError) as err:
        run_sweep(sweep, progress=False)
    text = str(err.value)
    assert err.value.field == "output" and "No space left on device" in text
    assert "rolled back" in text and "every row before it is kept (2 written by this sweep)" in text
    t = table(sweep.output)
    assert len(t) == 3 and sweep.output.read_bytes().endswith(b"\n") and {len(r) for r in t} == {len(t[0])}
    monkeypatch.undo()
    _full_disk_after(monkeypatch, good_writes=1)  # through the command line: one line, exit status 2
    capsys.readouterr()
    assert main(["sweep", str(tmp_path / "sweep.toml"), "--no-progress"]) == 2
    err_text = capsys.readouterr().err
    assert err_text.startswith("uavmilp: error: output: cannot be written (No space left on device)")
    assert err_text.count("\n") == 1 and len(table(sweep.output)) == 4
    monkeypatch.undo()
    assert run_sweep(sweep, progress=False) == 1
    assert len(table(sweep.output)) == SMALL_TASKS + 1 and not list(tmp_path.glob("out.csv.torn-*"))


def test_an_unwritable_results_file_is_a_refusal(tmp_path, monkeypatch, capsys):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    as_version(sweep.output, table(sweep.output)[0], keep=1)
    real_open = os.open

    def read_only(path, flags, *args):
        if str(path) == str(sweep.output) and flags & (os.O_WRONLY | os.O_RDWR):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", read_only)
    assert main(["sweep", str(tmp_path / "sweep.toml"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err == f"uavmilp: error: output: cannot be opened for writing (Permission denied) (got '{sweep.output}')\n"


def _can_unshare() -> bool:
    if not sys.platform.startswith("linux") or shutil.which("unshare") is None:
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", "mount -t tmpfs tmpfs /mnt"], capture_output=True)
    return probe.returncode == 0


def _in_namespace(script: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """``script`` (sh) in a private mount namespace: its mounts vanish with it, nothing is left mounted."""
    env = dict(os.environ, PY=sys.executable, T=str(tmp_path), PYTHONPATH=str(ROOT))
    return subprocess.run(["unshare", "-rm", "sh", "-c", script], cwd=ROOT, env=env, capture_output=True, timeout=300)


@pytest.mark.skipif(not _can_unshare(), reason="needs a private mount namespace to mount a tmpfs")
def test_a_real_full_tmpfs(tmp_path):
    (tmp_path / "disk").mkdir()
    (tmp_path / "sweep.toml").write_text(MANY.format(output=tmp_path / "disk" / "out.csv"))
    script = (
        'mount -t tmpfs -o size=8k tmpfs "$T/disk" || exit 97\n'
        '"$PY" -m uavmilp.cli sweep "$T/sweep.toml" --no-progress 2> "$T/err"; echo $? > "$T/rc"\n'
        'cp "$T/disk/out.csv" "$T/out.csv"\n'
    )
    done = _in_namespace(script, tmp_path)
    assert done.returncode == 0, done.stderr
    err = (tmp_path / "err").read_text()
    assert (tmp_path / "rc").read_text().strip() == "2", err
    assert "No space left on device" in err and err.count("\n") == 1
    data = (tmp_path / "out.csv").read_bytes()
    t = table(tmp_path / "out.csv")
    assert data.endswith(b"\n") and 2 < len(t) < 40 and {len(r) for r in t} == {len(t[0])}


@pytest.mark.skipif(not _can_unshare(), reason="needs a private mount namespace to mount read-only")
def test_read_only_file_and_directory_are_refusals(tmp_path):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    as_version(sweep.output, table(sweep.output)[0], keep=1)
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro.toml").write_text(SMALL.replace('"out.csv"', '"ro/out.csv"'))
    script = (
        'mount --bind "$T/out.csv" "$T/out.csv" && mount -o remount,ro,bind "$T/out.csv" || exit 97\n'
        'mount -t tmpfs -o ro tmpfs "$T/ro" || exit 97\n'
        '"$PY" -m uavmilp.cli sweep "$T/sweep.toml" --no-progress 2> "$T/err1"; echo $? > "$T/rc1"\n'
        '"$PY" -m uavmilp.cli sweep "$T/ro.toml" --no-progress 2> "$T/err2"; echo $? > "$T/rc2"\n'
    )
    done = _in_namespace(script, tmp_path)
    assert done.returncode == 0, done.stderr
    for k, what in ((1, "cannot be opened for writing (Read-only file system)"), (2, "Read-only file system")):
        err = (tmp_path / f"err{k}").read_text()
        assert (tmp_path / f"rc{k}").read_text().strip() == "2" and what in err and err.count("\n") == 1, err
    assert len(table(sweep.output)) == 2  # nothing written


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifos_are_refused_before_they_are_opened(tmp_path):
    sweep_of(tmp_path)
    os.mkfifo(tmp_path / "out.csv")
    os.mkfifo(tmp_path / "config.toml")
    py = [sys.executable, "-m", "uavmilp.cli", "sweep"]
    for cfg, field in ((tmp_path / "sweep.toml", "output"), (tmp_path / "config.toml", "config")):
        done = subprocess.run([*py, str(cfg)], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert (
            done.returncode == 2 and f"error: {field}: cannot be read: it is a FIFO, not a regular file" in done.stderr
        )


def test_error_and_interrupted_rows_are_made_again(tmp_path):
    sweep = sweep_of(tmp_path)
    run_sweep(sweep, progress=False)
    with sweep.output.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    rows[0]["status"], rows[1]["status"] = "error", "interrupted"  # the latter: a Status of the solve layer
    with sweep.output.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    assert run_sweep(sweep, progress=False) == 2
