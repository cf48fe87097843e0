"""What identifies a run: the canonical instance, its hash, the run id, the task.

A run is identified by what it computes: the content of its instance (not the
file it came from), its method and the method's parameters.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from dataclasses import dataclass
from typing import Any

from ..instance import SlottedInstance
from ..physical import PHYSICAL_FORMAT, PhysicalInstance


@dataclass(frozen=True)
class Task:
    """One run: an instance as the method gets it, the method and its parameters.

    ``instance`` is built when the config is loaded, so the run uses exactly the
    instance its ``run_id`` hashes (a file edited mid-sweep changes nothing).
    ``subareas``, ``mode`` and ``horizon`` are those of the slotted instance the
    method solves (a physical instance is discretized when the config is loaded).
    """

    run_id: str
    instance: SlottedInstance | PhysicalInstance = dataclasses.field(repr=False)
    instance_hash: str
    method: str
    params: dict[str, Any]
    seed: int
    sweep: str
    family: str
    param: str
    value: Any
    subareas: int
    mode: str
    horizon: int


def canonical_instance(instance: SlottedInstance | PhysicalInstance) -> dict[str, Any]:
    """The instance's content as a JSON mapping (integral floats written as ints).

    Parameters
    ----------
    instance
        A slotted instance (its file mapping) or a physical one (all its fields).

    Returns
    -------
    dict
        Equal for equal instances, whatever file or generator they came from.
    """
    if isinstance(instance, SlottedInstance):
        data = instance.to_dict()
    else:
        data = dict(dataclasses.asdict(instance), format=PHYSICAL_FORMAT)
    return _plain(data)  # type: ignore[no-any-return]


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v


def instance_hash(instance: SlottedInstance | PhysicalInstance) -> str:
    """16 hex digits of a SHA-256 over the canonical instance (JSON, sorted keys).

    Parameters
    ----------
    instance
        A slotted or physical instance.

    Returns
    -------
    str
        The same for the same content, under any file name.
    """
    text = json.dumps(canonical_instance(instance), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_id(digest: str, method: str, params: dict[str, Any]) -> str:
    """16 hex digits of a SHA-256 over the instance hash, the method and its parameters."""
    key = json.dumps({"instance": digest, "method": method, "params": params}, sort_keys=True)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def family_of(name: str) -> str:
    """The family of an instance read from a file: its name's leading words (grid-3x3-T36 -> grid)."""
    m = re.match(r"[a-z]+(?:-[a-z]+)*", name)
    return m.group(0) if m else "file"
