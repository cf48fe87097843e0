"""The results file: reading it by column name, setting a torn last row aside,
appending whole rows, the lock, and starting over.

A results file is a CSV that only grows. Each finished run is appended as one
complete line by one ``write`` loop and flushed to disk (fsync); a write that
fails part-way is rolled back (``ftruncate`` to the size before it), so a row
is in the file whole or not at all. Rows are read by column name: a file of
another version (extra columns, or columns this version added) is read, and
new rows are appended under the file's own header so it stays one table.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import fcntl
import io
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..io import check_regular_file
from .rows import columns

REQUIRED = ("run_id", "status", "code_state")
"""The columns a resume reads: a file without one of them is not resumed."""


def note(text: str) -> None:
    """One line on stderr, for people (a warning, or what a sweep did)."""
    print(f"uavmilp: {text}", file=sys.stderr, flush=True)


def regular_file(path: str | os.PathLike[str], what: str) -> None:
    """Refuse a path that exists but is not a regular file, before anything opens it
    (uavmilp.io.check_regular_file). A missing path passes: the sweep creates it,
    or what opens it says so.

    Raises
    ------
    InputError
        Naming ``what``, the path and its kind.
    """
    if os.path.exists(path):
        check_regular_file(path, what)


def results_path(output: str | os.PathLike[str]) -> Path:
    """The file a sweep really writes: ``output`` with every symlink resolved.

    The lock sits beside this file, so two sweeps that name it through
    different links still exclude each other.
    """
    return Path(os.path.realpath(output))


def os_error(path: Path | str, doing: str, exc: OSError) -> InputError:
    """An OSError of the results file as the usual refusal: the file and the OS's reason."""
    return InputError("output", str(path), f"{doing} ({exc.strerror or exc})")


def make_parent(path: Path) -> None:
    """Create the results file's directory (an OSError is an InputError)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise os_error(path.parent, "the results directory cannot be created", exc) from None


# -- reading ------------------------------------------------------------------------


def _line(row: dict[str, Any], header: Iterable[str] | None = None) -> str:
    """One CSV record, on one line, with the cells of ``header`` (default: `columns`)."""
    buf = io.StringIO()
    # No newline inside a record: a partial last line must be the only damage a kill can do.
    cells = ["" if row.get(c) is None else row.get(c) for c in (columns() if header is None else header)]
    cells = [re.sub(r"\s*[\r\n]+\s*", " / ", c) if isinstance(c, str) else c for c in cells]
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


@dataclass(frozen=True)
class Stored:
    """What a results file holds.

    Attributes
    ----------
    header
        Its columns, in its order.
    rows
        Its whole rows, by column name: every column of ``header`` and of this
        version (missing cells empty).
    malformed
        Lines without one cell per column (glued by a torn write of an older
        version); they count as no row.
    """

    header: tuple[str, ...]
    rows: tuple[dict[str, str], ...]
    malformed: int = 0


def read_results_file(path: Path) -> Stored | None:
    """The rows in the results file (None: no file, or no header yet).

    A torn last line (a kill or a full disk mid-write) is set aside first, into
    ``<file>.torn-<UTC time>``, with a warning; a file without the columns a
    resume needs (`REQUIRED`) is refused before anything in it is touched.

    Raises
    ------
    InputError
        The file is not a regular file, cannot be read, or is no results file.
    """
    regular_file(path, "output")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise os_error(path, "cannot be read", exc) from None
    cut = raw.rfind(b"\n") + 1
    header = _header(path, raw[:cut], raw[cut:])
    if cut < len(raw):
        _set_aside(path, cut, raw[cut:])
    if header is None:
        return None
    return _parse(raw[:cut].decode("utf-8", errors="replace"), header)


def _refuse(path: Path, why: str) -> InputError:
    return InputError(
        "output", str(path), f"{why}; start over with fresh=True (uavmilp sweep --fresh), which moves it aside"
    )


def _header(path: Path, complete: bytes, torn: bytes) -> tuple[str, ...] | None:
    """The file's header, checked (None when there is no whole line yet)."""
    if not complete:
        if torn and not _line({c: c for c in columns()}).encode().startswith(torn):
            raise _refuse(path, "is not a uavmilp results file (no header line)")
        return None  # empty, or a header cut short by a kill
    try:
        first = complete[: complete.index(b"\n")].decode("utf-8")
        header = tuple(next(csv.reader([first])))
    except (UnicodeDecodeError, csv.Error, StopIteration):
        raise _refuse(path, "is not a uavmilp results file (its first line is no CSV header)") from None
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        why = f"has no column {missing[0]!r} (a results file of uavmilp before 0.2, or not a results file)"
        raise _refuse(path, why)
    return header


def _parse(text: str, header: tuple[str, ...]) -> Stored:
    names = list(dict.fromkeys([*header, *columns()]))
    rows, malformed = [], 0
    reader = csv.reader(io.StringIO(text))
    next(reader)
    for cells in reader:
        if not cells:
            continue
        if len(cells) != len(header):
            malformed += 1
            continue
        row = dict.fromkeys(names, "")
        row.update(zip(header, cells))
        rows.append(row)
    return Stored(header, tuple(rows), malformed)


def _side_name(path: Path, tag: str) -> Path:
    """``<name>.<tag>-<UTC time>`` beside ``path``, never an existing file."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = path.with_name(f"{path.name}.{tag}-{stamp}")
    k = 1
    while os.path.lexists(target):
        target = path.with_name(f"{path.name}.{tag}-{stamp}-{k}")
        k += 1
    return target


def _set_aside(path: Path, cut: int, torn: bytes) -> None:
    """Keep a torn last line's bytes in a side file, then cut them off the results."""
    side = _side_name(path, "torn")
    try:
        fd = os.open(side, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o644)
        try:
            _write_whole(fd, torn)
        finally:
            os.close(fd)
        os.truncate(path, cut)
    except OSError as exc:
        raise os_error(path, f"its torn last line cannot be set aside into {side}", exc) from None
    note(
        f"the last line of {path} was cut short (a kill or a full disk mid-write); "
        f"its {len(torn)} bytes are kept in {side}, and that run is made again"
    )


RETRIED = ("error", "interrupted")
"""Statuses a resume makes again: a failed run, and one stopped before its end."""


def done_ids(stored: Stored | None, state: str) -> set[str]:
    """Runs whose latest row was made by this code state and did not end in error (or an interrupt)."""
    if stored is None:
        return set()
    latest = {r["run_id"]: r for r in stored.rows if r["run_id"]}
    return {rid for rid, r in latest.items() if r["code_state"] == state and r["status"] not in RETRIED}


def move_aside(path: Path) -> Path | None:
    """``fresh``: rename the old results to ``<name>.old-<UTC time>`` (never deleted)."""
    if not os.path.lexists(path):
        return None
    target = _side_name(path, "old")
    try:
        os.replace(path, target)
    except OSError as exc:
        raise os_error(path, f"cannot be moved aside to {target}", exc) from None
    return target


# -- writing ------------------------------------------------------------------------


class _WriteFailed(Exception):
    def __init__(self, exc: OSError, rolled_back: bool) -> None:
        super().__init__(exc.strerror or str(exc))
        self.strerror = exc.strerror or str(exc)
        self.rolled_back = rolled_back


def _write_whole(fd: int, data: bytes) -> None:
    """Append ``data`` whole, or roll the file back to its size before (then raise)."""
    size = os.fstat(fd).st_size
    view = memoryview(data)
    try:
        while view:
            n = os.write(fd, view)  # a short write (a full disk) returns less: write the rest
            if n <= 0:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            view = view[n:]
        os.fsync(fd)
    except BaseException as exc:  # an OSError, or an interrupt between two writes
        if not view and not isinstance(exc, OSError):
            raise  # every byte is written: the row is whole, keep it
        rolled_back = True
        try:
            os.ftruncate(fd, size)
        except OSError:
            rolled_back = False
        if isinstance(exc, OSError):
            raise _WriteFailed(exc, rolled_back) from None
        raise


_HELD = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait while a row is written, and come right after it.

    Python runs signal handlers in the main thread between two bytecodes, so
    a handler that only notes the signal keeps the write whole; the signal is
    raised again, to the handler it was meant for, once the row is written.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    old = {s: signal.getsignal(s) for s in _HELD}
    for s, handler in old.items():
        if handler is not None:  # None: a handler not installed from Python; leave it
            signal.signal(s, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for s, handler in old.items():
            if handler is not None:
                signal.signal(s, handler)
        if caught:
            signal.raise_signal(caught[0])


class Appender:
    """Appends whole rows to the results file, with the cells of its header.

    Parameters
    ----------
    path
        The results file (symlinks resolved).
    header
        The file's header, or None for a new file (it gets `columns` and a
        header line).
    """

    def __init__(self, path: Path, header: tuple[str, ...] | None) -> None:
        self.path, self.header, self.written = path, header or columns(), 0
        try:
            self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise os_error(path, "cannot be opened for writing", exc) from None
        if header is None:
            self._write(_line({c: c for c in self.header}, self.header), "the header line")

    def write(self, row: dict[str, Any]) -> None:
        """Append one row (cells of columns the file lacks are left out)."""
        self._write(_line(row, self.header), f"the row of run {row.get('run_id')}")
        self.written += 1

    def _write(self, line: str, what: str) -> None:
        try:
            with _signals_held():
                _write_whole(self._fd, line.encode("utf-8"))
        except _WriteFailed as exc:
            undone = "was rolled back" if exc.rolled_back else "could not be rolled back (the next start sets it aside)"
            kept = f"every row before it is kept ({self.written} written by this sweep)"
            raise InputError("output", str(self.path), f"cannot be written ({exc.strerror}): {what} {undone}; {kept}; "
                             "run the sweep again to resume") from None  # fmt: skip

    def close(self) -> None:
        """Close the file (the rows are on disk already)."""
        os.close(self._fd)


@contextlib.contextmanager
def exclusive(path: Path) -> Iterator[None]:
    """Hold ``<path>.lock`` for this process alone.

    O_CLOEXEC and spawned workers: no child gets the descriptor, so the lock
    goes when the parent goes (even by SIGKILL) and never outlives it in a
    worker. The holder's pid is written in the file for the message.
    """
    lock = f"{path}.lock"
    regular_file(lock, "output")
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NONBLOCK, 0o644)
    except OSError as exc:
        raise os_error(lock, "the lock file cannot be opened", exc) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise InputError("output", str(path), f"another sweep{who} is writing these results now") from None
        with contextlib.suppress(OSError):  # the pid is for the message only
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock; the file stays (removing it would race another sweep)
