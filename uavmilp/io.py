"""Reading and writing files. Parsing lives beside each data type; this module
only moves text in and out, and writes atomically so that an interrupted run
leaves either the old file or the whole new one, never half of it.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from .errors import InputError
from .instance import INSTANCE_FORMAT, SlottedInstance, instance_from_dict
from .physical import PHYSICAL_FORMAT, PhysicalInstance, physical_from_dict
from .schedule import Schedule, schedule_from_dict


def parse_json(text: str, what: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(what, text[:40], f"is not valid JSON ({exc.msg} at line {exc.lineno})") from None


def read_text(path: str | os.PathLike[str], what: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(what, str(path), f"cannot be read ({exc.strerror})") from None


def parse_instance(text: str) -> SlottedInstance | PhysicalInstance:
    """A slotted or a physical instance, told apart by its ``format``."""
    data = parse_json(text, "instance")
    fmt = data.get("format") if isinstance(data, dict) else None
    if fmt == PHYSICAL_FORMAT:
        return physical_from_dict(data)
    if fmt == INSTANCE_FORMAT or not isinstance(data, dict):
        return instance_from_dict(data)
    raise InputError("format", fmt, f'must be "{INSTANCE_FORMAT}" or "{PHYSICAL_FORMAT}"')


def read_instance(path: str | os.PathLike[str]) -> SlottedInstance | PhysicalInstance:
    return parse_instance(read_text(path, "instance file"))


def read_schedule(path: str | os.PathLike[str]) -> Schedule:
    return schedule_from_dict(parse_json(read_text(path, "schedule file"), "schedule"))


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


def write_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and an atomic rename."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent if str(target.parent) else ".", prefix=f".{target.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_instance(path: str | os.PathLike[str], instance: SlottedInstance) -> None:
    write_atomic(path, dumps(instance.to_dict()))


def write_schedule(path: str | os.PathLike[str], schedule: Schedule) -> None:
    write_atomic(path, dumps(schedule.to_dict()))
