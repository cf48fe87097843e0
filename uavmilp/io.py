"""Reading and writing files. Parsing lives beside each data type; this module
only moves text in and out, and writes atomically so that an interrupted run
leaves either the old file or the whole new one, never half of it.

Reading is defensive (docs/limits.md): a file is read up to a size limit,
must be UTF-8, and must be JSON without repeated keys; every failure is an
`InputError` naming the file or the field.
"""

from __future__ import annotations

import codecs
import gc
import json
import os
import secrets
import stat
from pathlib import Path
from typing import Any

from .discretize import check_physical_size
from .errors import InputError
from .instance import INSTANCE_FORMAT, SlottedInstance, instance_from_dict
from .limits import DEFAULT_LIMITS, Limits, check_limits
from .physical import PHYSICAL_FORMAT, PhysicalInstance, physical_from_dict
from .schedule import Schedule, schedule_from_dict

_WIDE_BOMS = (
    (codecs.BOM_UTF32_LE, "UTF-32"),  # before UTF-16 LE: it starts with the same two bytes
    (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF16_LE, "UTF-16"),
    (codecs.BOM_UTF16_BE, "UTF-16"),
)


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """json ``object_pairs_hook``: a repeated key is bad input, not last-one-wins."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise InputError(
                key, value, f"is a duplicate key: a key may appear once per object (first value {out[key]!r:.40})"
            )
        out[key] = value
    return out


def parse_json(text: str, what: str) -> Any:
    """Parse JSON text strictly: repeated keys, too deep nesting and absurd
    integer literals are bad input.

    Parameters
    ----------
    text
        The JSON text.
    what
        What the text is ("instance", "schedule"), for the error.

    Returns
    -------
    Any
        The parsed value.

    Raises
    ------
    InputError
        Naming ``what`` (or the repeated key) when the text is not such JSON.
    """
    # JSON makes no reference cycles; without the cyclic collector, a file of
    # millions of small containers parses in 1 s instead of 7.
    collecting = gc.isenabled()
    gc.disable()
    try:
        return json.loads(text, object_pairs_hook=_unique_pairs)
    except InputError:
        raise
    except json.JSONDecodeError as exc:
        raise InputError(what, text[:40], f"is not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise InputError(what, text[:40], "is nested too deeply to be read") from None
    except ValueError as exc:  # an integer literal of more than sys.get_int_max_str_digits() digits
        raise InputError(what, text[:40], f"is not valid JSON ({exc})") from None
    finally:
        if collecting:
            gc.enable()


def check_path(path: Any, what: str) -> Path:
    """``path`` as a Path, when it is a file path (a str or an os.PathLike of str).

    Parameters
    ----------
    path
        The path.
    what
        What the file is ("instance file", "--schedule-out"), for the error.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        Naming ``what`` when ``path`` is anything else: None, a list, or an
        int (which open() would take as a file descriptor, say 0 for stdin).
    """
    if isinstance(path, os.PathLike):
        path = os.fspath(path)
    if not isinstance(path, str) or not path:
        raise InputError(what, path, "must be a file path (a non-empty str or os.PathLike)")
    return Path(path)


def check_regular_file(path: Any, what: str) -> Path:
    """Check, without opening it, that ``path`` is a regular file (or a link to one).

    Opening a FIFO blocks until something writes to it, and reading a device
    or a directory never yields a file: so anything but a regular file is
    refused before it is opened.

    Parameters
    ----------
    path
        The file.
    what
        What the file is ("instance file", "sweep config"), for the error.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        Naming ``what`` and the path, saying it "cannot be read" and why: it
        does not exist or cannot be stat'ed, or it is a FIFO, a socket, a
        device or a directory.
    """
    target = check_path(path, what)
    try:
        mode = os.stat(target).st_mode
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise InputError(what, str(path), f"cannot be read ({why})") from None
    if not stat.S_ISREG(mode):
        raise InputError(what, str(path), f"cannot be read: it is {_file_kind(mode)}, not a regular file")
    return target


def _file_kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a file"


def read_bytes(path: str | os.PathLike[str], what: str, limits: Limits = DEFAULT_LIMITS) -> bytes:
    """The bytes of a regular file, read up to ``limits.max_file_bytes`` (never more).

    Parameters
    ----------
    path
        The file.
    what
        What the file is ("instance file"), for the error.
    limits
        The policy limits (``max_file_bytes``).

    Returns
    -------
    bytes
        The file's content.

    Raises
    ------
    InputError
        When the file cannot be read, is not a regular file
        (`check_regular_file`), or is larger than the limit; field ``limits``
        when ``limits`` is no `Limits`.
    """
    cap = check_limits(limits).max_file_bytes
    target = check_regular_file(path, what)
    try:
        # O_NONBLOCK: should a FIFO replace the file between the check and here, opening it does not block
        fd = os.open(target, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise InputError(what, str(path), "cannot be read: it is no longer a regular file")
            data = fh.read(cap + 1)
    except OSError as exc:
        raise InputError(what, str(path), f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > cap:
        raise InputError(
            what, str(path), f"is larger than the limit of {cap:,} bytes (Limits.max_file_bytes); nothing was parsed"
        )
    return data


def decode_text(data: bytes, what: str, path: str | os.PathLike[str]) -> str:
    """UTF-8 text (a UTF-8 byte order mark is allowed and dropped).

    Parameters
    ----------
    data
        The bytes.
    what
        What the file is, for the error.
    path
        The file, for the error.

    Returns
    -------
    str
        The text.

    Raises
    ------
    InputError
        When the bytes are UTF-16/32 or not UTF-8 at all.
    """
    for bom, name in _WIDE_BOMS:
        if data.startswith(bom):
            raise InputError(what, str(path), f"is {name} text; save it as UTF-8")
    nul = data.find(b"\x00")
    if nul >= 0:  # valid UTF-8, but no JSON text has one: UTF-16 without a byte order mark, or binary
        raise InputError(what, str(path), f"contains a NUL byte at offset {nul}: not UTF-8 JSON text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            what, str(path), f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None


def read_text(path: str | os.PathLike[str], what: str, limits: Limits = DEFAULT_LIMITS) -> str:
    """A UTF-8 text file, read within ``limits.max_file_bytes``.

    Parameters
    ----------
    path
        The file.
    what
        What the file is ("instance file"), for the error.
    limits
        The policy limits.

    Returns
    -------
    str
        The text.

    Raises
    ------
    InputError
        When the file cannot be read, is too large, or is not UTF-8.
    """
    return decode_text(read_bytes(path, what, limits), what, path)


def parse_instance(text: str, limits: Limits = DEFAULT_LIMITS) -> SlottedInstance | PhysicalInstance:
    """A slotted or a physical instance, told apart by its ``format``.

    Parameters
    ----------
    text
        The JSON text.
    limits
        Policy limits of the size guard (docs/limits.md).

    Returns
    -------
    SlottedInstance or PhysicalInstance
        The validated instance, within ``limits``.

    Raises
    ------
    InputError
        Naming the flawed field, or the field to change when the instance
        exceeds ``limits``.
    """
    if not isinstance(text, str):
        raise InputError("instance", text, "must be JSON text (a str); read_instance reads a file")
    limits = check_limits(limits)
    data = parse_json(text, "instance")
    fmt = data.get("format") if isinstance(data, dict) else None
    if fmt == PHYSICAL_FORMAT:
        physical = physical_from_dict(data, limits)
        check_physical_size(physical, limits)
        return physical
    if fmt == INSTANCE_FORMAT or not isinstance(data, dict) or "format" not in data:
        return instance_from_dict(data, limits)  # which names the flaw (a missing format: "is required")
    raise InputError("format", fmt, f'must be "{INSTANCE_FORMAT}" or "{PHYSICAL_FORMAT}"')


def read_instance(path: str | os.PathLike[str], limits: Limits = DEFAULT_LIMITS) -> SlottedInstance | PhysicalInstance:
    """Read a slotted or physical instance file.

    Parameters
    ----------
    path
        The file.
    limits
        Policy limits: file size and the size guard (docs/limits.md).

    Returns
    -------
    SlottedInstance or PhysicalInstance
        The validated instance, within ``limits``.

    Raises
    ------
    InputError
        Naming the file or the flawed field.
    """
    return parse_instance(read_text(path, "instance file", limits), limits)


def read_schedule(path: str | os.PathLike[str], limits: Limits = DEFAULT_LIMITS) -> Schedule:
    """Read a schedule file.

    Parameters
    ----------
    path
        The file.
    limits
        Policy limits: file size, slots per row and cells (docs/limits.md).

    Returns
    -------
    Schedule
        The parsed schedule (not yet verified against any instance).

    Raises
    ------
    InputError
        Naming the file or the flawed field.
    """
    return schedule_from_dict(parse_json(read_text(path, "schedule file", limits), "schedule"), limits)


def dumps(data: Any) -> str:
    """Indented JSON with every list of plain values on one line (rows, matrices)."""
    return _dump(data, 0) + "\n"


def _dump(value: Any, level: int) -> str:
    pad, inner = "  " * level, "  " * (level + 1)
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(k)}: {_dump(v, level + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(value, list) and value and any(isinstance(v, (list, dict)) for v in value):
        return "[\n" + ",\n".join(inner + _dump(v, level + 1) for v in value) + f"\n{pad}]"
    return json.dumps(value)


def check_writable(path: str | os.PathLike[str], what: str = "output file") -> Path:
    """Check, before any work, that ``path`` can be written by `write_atomic`.

    The directory must exist, be a directory and be writable (the file is
    written next to it and renamed); ``path`` itself must not be a directory.

    Parameters
    ----------
    path
        The file to be written.
    what
        What it is, for the error (the CLI passes its option, "--schedule-out").

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        Naming ``what`` and the path, saying why it cannot be written.
    """
    target = check_path(path, what)
    parent = target.parent

    def fail(why: str) -> InputError:
        return InputError(what, str(path), f"cannot be written: {why}")

    try:
        if not parent.exists():
            raise fail(f"the directory {str(parent)!r} does not exist")
        if not parent.is_dir():
            raise fail(f"{str(parent)!r} is not a directory")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise fail(f"the directory {str(parent)!r} is not writable")
        if target.is_dir():
            raise fail("it is a directory")
    except OSError as exc:
        raise fail(exc.strerror or str(exc)) from None
    return target


def write_atomic(path: str | os.PathLike[str], text: str | bytes, what: str = "output file") -> None:
    """Write ``text`` (or bytes) to ``path`` via a temporary file and an atomic rename.

    The new file gets the permissions that ``open(path, "w")`` would give it:
    those of the file it replaces, else 0o666 less the umask (the kernel
    applies the umask when the temporary file is created). On any failure the
    temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path
        The file to write.
    text
        Its new content (a str is written as UTF-8).
    what
        What it is, for the error (the CLI passes its option, "--schedule-out").

    Raises
    ------
    InputError
        Naming ``what`` and ``path`` (never the temporary file) when it cannot
        be written.
    """
    target = check_writable(path, what)
    if not isinstance(text, (str, bytes)):
        raise InputError("text", text, "must be a str or bytes")
    try:
        old_mode = stat.S_IMODE(target.stat().st_mode) if target.is_file() else None
    except OSError:
        old_mode = None
    tmp: Path | None = None
    try:
        fd, tmp = _create_temp(target)
        with os.fdopen(fd, "wb") as fh:
            if old_mode is not None:
                os.fchmod(fh.fileno(), old_mode)
            fh.write(text.encode("utf-8") if isinstance(text, str) else text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise InputError(what, str(path), f"cannot be written ({exc.strerror or exc})") from None
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)


def _create_temp(target: Path) -> tuple[int, Path]:
    """A new file beside ``target``, created as open() creates files (mode 0o666 & ~umask).

    tempfile.mkstemp would create it with mode 0o600, whatever the umask.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {target}")


def write_instance(path: str | os.PathLike[str], instance: SlottedInstance, what: str = "output file") -> None:
    """Write a slotted instance file atomically (see `write_atomic`).

    Raises
    ------
    InputError
        Field ``instance`` when it is no `SlottedInstance` (a physical instance
        is written as its own file: discretize it to write the slotted one);
        ``what`` when the file cannot be written.
    """
    if not isinstance(instance, SlottedInstance):
        why = "is physical: write discretize(instance)" if isinstance(instance, PhysicalInstance) else ""
        raise InputError("instance", instance, why or "must be a SlottedInstance")
    write_atomic(path, dumps(instance.to_dict()), what)


def write_schedule(path: str | os.PathLike[str], schedule: Schedule, what: str = "output file") -> None:
    """Write a schedule file atomically (see `write_atomic`).

    Raises
    ------
    InputError
        Field ``schedule`` when it is no `Schedule`; ``what`` when the file
        cannot be written.
    """
    if not isinstance(schedule, Schedule):
        raise InputError("schedule", schedule, "must be a Schedule (schedule_from_dict reads a mapping)")
    write_atomic(path, dumps(schedule.to_dict()), what)
