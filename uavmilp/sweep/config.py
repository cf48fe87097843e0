"""Sweep configs: TOML loading and checking, and the instances a config names.

The config is checked in full, instance files and generated instances
included (every instance is built and discretized), before any run: a flaw is
an `InputError` naming its key.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..instance import SlottedInstance
from ..physical import PhysicalInstance
from .identity import Task, family_of, instance_hash, run_id
from .store import regular_file

_TOP = {"name", "output", "methods", "seeds", "milp", "instances"}
_MODES = ("horizon", "periodic")


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep config: its name, the results file and the distinct runs."""

    name: str
    output: Path
    tasks: tuple[Task, ...]


# -- checking values ------------------------------------------------------------


def _integer(key: str, v: Any, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(key, v, "must be an integer")
    if v < minimum:
        raise InputError(key, v, f"must be >= {minimum}")
    return v


def _number(key: str, v: Any, *, positive: bool) -> int | float:
    """A finite int or float (no bool), returned as written (the row's ``value`` shows it so)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(key, v, "must be a finite number")
    if positive and v <= 0:
        raise InputError(key, v, "must be > 0")
    if v < 0:
        raise InputError(key, v, "must be >= 0")
    return v


def _choice(choices: tuple[str, ...]) -> Callable[[str, Any], str]:
    def check(key: str, v: Any) -> str:
        if v not in choices or not isinstance(v, str):
            raise InputError(key, v, f"must be one of {', '.join(map(repr, choices))}")
        return v

    return check


def _string(key: str, v: Any) -> str:
    if not isinstance(v, str) or not v:
        raise InputError(key, v, "must be a non-empty string")
    return v


def _int_from(minimum: int) -> Callable[[str, Any], int]:
    return lambda key, v: _integer(key, v, minimum)


def _positive(key: str, v: Any) -> int | float:
    return _number(key, v, positive=True)


def _non_negative(key: str, v: Any) -> int | float:
    return _number(key, v, positive=False)


# Each instance-spec key and how its values are checked.
_SPEC_KEYS: dict[str, Callable[[str, Any], Any]] = {
    "file": _string,
    "rows": _int_from(1),
    "cols": _int_from(1),
    "size": _int_from(1),
    "n": _int_from(1),
    "horizon": _int_from(2),
    "charge_slots": _int_from(0),
    "side": _positive,
    "battery": _positive,
    "cover": _positive,
    "step": _positive,
    "move_base": _non_negative,
    "move_per_unit": _non_negative,
    "battery_wh": _positive,
    "charge_min": _non_negative,
    "slot_min": _positive,
    "duration_min": _positive,
    "mode": _choice(_MODES),
}
_SLOTTED_COMMON = {"horizon", "mode", "battery", "cover", "move_base", "charge_slots"}
_FAMILY_KEYS = {
    "uniform-grid": _SLOTTED_COMMON | {"rows", "cols"},
    "grid": _SLOTTED_COMMON | {"rows", "cols", "move_per_unit", "step"},
    "line": _SLOTTED_COMMON | {"n", "move_per_unit", "step"},
    "random": _SLOTTED_COMMON | {"n", "side", "move_per_unit", "step"},
    "table2": {"rows", "cols", "size", "battery_wh", "charge_min", "slot_min", "duration_min", "mode"},
}
_FILE_KEYS = {"file", "mode", "duration_min"}


def _allowed_keys(spec: Any, where: str) -> tuple[set[str], str]:
    """The keys this spec may have, and what to call one it may not."""
    if not isinstance(spec, dict) or ("file" in spec) == ("family" in spec):
        raise InputError(where, spec, 'needs exactly one of "file" and "family"')
    if "family" not in spec:
        return _FILE_KEYS, "unknown key for a file instance"
    fam = spec["family"]
    if not isinstance(fam, str) or fam not in _FAMILY_KEYS:
        raise InputError(f"{where}.family", fam, f"must be one of {', '.join(_FAMILY_KEYS)}")
    if "size" in spec and ("rows" in spec or "cols" in spec):
        raise InputError(f"{where}.size", spec["size"], "give size (a square grid) or rows and cols, not both")
    return _FAMILY_KEYS[fam], f"a parameter the {fam} family does not take"


def _check_spec(spec: Any, i: int) -> dict[str, Any]:
    """The spec with every value checked and normalised; lists stay lists."""
    where = f"instances[{i}]"
    allowed, what = _allowed_keys(spec, where)
    out: dict[str, Any] = {}
    for key, values in spec.items():
        if key == "family":
            out[key] = values
            continue
        if key not in allowed:
            raise InputError(f"{where}.{key}", values, what)
        if isinstance(values, list):
            if not values:
                raise InputError(f"{where}.{key}", values, "an empty list expands into no instance")
            out[key] = [_SPEC_KEYS[key](f"{where}.{key}", v) for v in values]
        else:
            out[key] = _SPEC_KEYS[key](f"{where}.{key}", values)
    return out


def _check_milp(milp: Any) -> dict[str, Any]:
    """The [milp] table: MilpParams fields, checked by MilpParams itself."""
    from ..milp import FORMULATIONS, MilpParams

    if not isinstance(milp, dict):
        raise InputError("milp", milp, "must be a table of MILP options")
    fields = {f.name: f for f in dataclasses.fields(MilpParams)}
    for key in sorted(milp):
        if key not in fields:
            raise InputError(f"milp.{key}", milp[key], f"unknown MILP option (known: {', '.join(fields)})")
    try:
        MilpParams(**milp)
    except InputError as exc:
        raise InputError(f"milp.{exc.field}", exc.value, exc.why) from None
    if milp.get("formulation", "aggregated") not in FORMULATIONS:
        raise InputError("milp.formulation", milp["formulation"], f"must be one of {', '.join(FORMULATIONS)}")
    # 120 and 120.0 are one time limit: numbers of float fields count as floats in the run's identity
    floats = {name for name, f in fields.items() if str(f.type).startswith("float")}
    return {k: float(v) if k in floats else v for k, v in sorted(milp.items())}


def _expand(spec: dict[str, Any]) -> Iterator[tuple[dict[str, Any], str, Any]]:
    """Lists in an instance spec expand into one spec per value (cartesian)."""
    keys = [k for k, v in spec.items() if isinstance(v, list)]
    if not keys:
        yield spec, "", ""
        return
    for combo in itertools.product(*(spec[k] for k in keys)):
        out = dict(spec)
        out.update(zip(keys, combo))
        yield out, ",".join(keys), combo[0] if len(combo) == 1 else "/".join(map(str, combo))


# -- loading a config --------------------------------------------------------------


def _read_toml(p: Path) -> dict[str, Any]:
    regular_file(p, "config")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError("config", str(p), f"cannot be read ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError("config", str(p), f"is not valid TOML ({exc})") from None


def _check_top(data: dict[str, Any]) -> tuple[str, str, list[str], list[int], dict[str, Any], list[Any]]:
    """The top-level keys, checked: name, output, methods, seeds, milp options, instance specs."""
    from ..solving import methods as known_methods

    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "unknown key in the sweep config")
    for key in ("name", "output", "methods", "instances"):
        if key not in data:
            raise InputError(key, None, "required key is missing from the sweep config")
    methods, known = data["methods"], known_methods()
    if not isinstance(methods, list) or not methods or any(m not in known for m in methods):
        raise InputError("methods", methods, f"must be a non-empty list of {', '.join(known)}")
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds:
        raise InputError("seeds", seeds, "must be a non-empty list of integers")
    seeds = [_integer(f"seeds[{k}]", s, 0) for k, s in enumerate(seeds)]
    milp = _check_milp(data.get("milp", {}))
    instances = data["instances"]
    if not isinstance(instances, list) or not instances:
        raise InputError("instances", instances, "must be a non-empty list of [[instances]] tables")
    return _string("name", data["name"]), _string("output", data["output"]), methods, seeds, milp, instances


def load_config(path: str | os.PathLike[str]) -> Sweep:
    """Read and check a sweep config; build every instance it names.

    Parameters
    ----------
    path
        The TOML config. ``output`` and instance files are relative to it.

    Returns
    -------
    Sweep
        The distinct runs (one per instance content, method and parameters).

    Raises
    ------
    InputError
        Naming the key (``instances[0].rows``, ``milp.time_limit`` ...) of the
        first flaw: an unknown key, a value of the wrong type or range, an
        instance file that cannot be read, an instance that does not
        discretize; or the config itself when it is not a readable TOML file.
    """
    p = Path(path)
    name, output, methods, seeds, milp, instances = _check_top(_read_toml(p))
    base = p.parent
    tasks: dict[str, Task] = {}  # run_id -> the first task with it: an instance listed twice runs once
    for i, raw in enumerate(instances):
        for one, param, value in _expand(_check_spec(raw, i)):
            if "file" in one and not Path(one["file"]).is_absolute():
                one = dict(one, file=str(base / one["file"]))
            for seed in seeds if one.get("family") == "random" else seeds[:1]:
                inst, slot = _build(one, seed, i)
                digest = instance_hash(inst)
                family = one["family"] if "family" in one else family_of(inst.name)
                for method in methods:
                    params = dict(milp) if method == "milp" else {}
                    rid = run_id(digest, method, params)
                    if rid not in tasks:
                        tasks[rid] = Task(
                            rid, inst, digest, method, params, seed, name, family, param, value,
                            subareas=slot.subareas, mode=slot.mode, horizon=slot.horizon,
                        )  # fmt: skip
    out = Path(output)
    return Sweep(name, out if out.is_absolute() else (base / out), tuple(tasks.values()))


def _build(spec: dict[str, Any], seed: int, i: int) -> tuple[SlottedInstance | PhysicalInstance, SlottedInstance]:
    """`make_instance` and its slotted form, with errors named after the spec's key.

    A physical instance is discretized here, so one that does not discretize
    (a move longer than a slot) is a config error, as ``uavmilp solve`` refuses it.
    """
    from ..discretize import as_slotted

    try:
        inst = make_instance(spec, seed)
        return inst, as_slotted(inst)
    except InputError as exc:
        key = exc.field if exc.field in spec else ("file" if "file" in spec else "")
        where = f"instances[{i}].{key}" if key else f"instances[{i}]"
        # The error names a file's own field (or a derived one): keep it in the message.
        why = exc.why if key == exc.field else str(exc)
        raise InputError(where, spec.get(key, spec), why) from None


def make_instance(spec: dict[str, Any], seed: int) -> SlottedInstance | PhysicalInstance:
    """The instance a checked spec describes (a physical or a slotted one).

    Parameters
    ----------
    spec
        One expanded instance spec (no lists).
    seed
        Used by the random family only.

    Returns
    -------
    SlottedInstance or PhysicalInstance
        As the method gets it (physical instances are discretized by the method).
    """
    from ..generate import Energies, generate, table2
    from ..physical import physical_from_dict

    if "file" in spec:
        return _from_file(spec)
    fam = spec["family"]
    if fam == "table2":
        keys = {"rows", "cols", "battery_wh", "charge_min", "slot_min", "duration_min", "mode"}
        args = {k: v for k, v in spec.items() if k in keys}
        if "size" in spec:  # a square grid: rows = cols = size
            args.update(rows=spec["size"], cols=spec["size"])
        return physical_from_dict(table2(**args))
    en_keys = {"battery", "cover", "move_base", "move_per_unit", "step", "charge_slots"}
    en = Energies(**{k: spec[k] for k in en_keys if k in spec})
    kw = {k: spec[k] for k in ("rows", "cols", "n", "side", "horizon", "mode") if k in spec}
    return generate(fam, seed=seed, energies=en, **kw)


def _from_file(spec: dict[str, Any]) -> SlottedInstance | PhysicalInstance:
    from ..io import read_instance

    regular_file(Path(spec["file"]), "file")
    inst = read_instance(spec["file"])
    if isinstance(inst, PhysicalInstance):
        changes = {k: spec[k] for k in ("mode", "duration_min") if k in spec}
        return dataclasses.replace(inst, **changes) if changes else inst
    if "duration_min" in spec:
        raise InputError("duration_min", spec["duration_min"], "applies to physical instances only")
    return inst.with_changes(mode=spec["mode"]) if "mode" in spec else inst
